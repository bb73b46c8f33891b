obsfm_add_library(obsfm_util
  SRCS error.cc string_util.cc text_file.cc logging.cc json_lines.cc
       threading.cc progress.cc graph_bridges.cc
  DEPS fmt::fmt spdlog::spdlog Threads::Threads obsfm_openblas)

obsfm_add_test(util string_util_test SRCS string_util_test.cc DEPS obsfm_util)
obsfm_add_test(util json_lines_test SRCS json_lines_test.cc DEPS obsfm_util)
obsfm_add_test(util progress_test SRCS progress_test.cc DEPS obsfm_util)
obsfm_add_test(util work_queue_test SRCS work_queue_test.cc DEPS obsfm_util)
obsfm_add_test(util graph_bridges_test SRCS graph_bridges_test.cc DEPS obsfm_util)
