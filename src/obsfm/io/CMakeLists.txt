obsfm_add_library(obsfm_io
  SRCS database.cc
  DEPS obsfm_scene obsfm_util Eigen3::Eigen SQLite::SQLite3)

obsfm_add_test(io database_test SRCS database_test.cc DEPS obsfm_io)
