obsfm_add_library(obsfm_report
  SRCS pair_figures.cc html_page.cc run_report.cc eval_report.cc brief_report.cc
  DEPS obsfm_priors obsfm_graph obsfm_sfm obsfm_io opencv_core opencv_imgproc
       opencv_imgcodecs nlohmann_json::nlohmann_json)

obsfm_add_test(report run_report_test SRCS run_report_test.cc
  DEPS obsfm_report obsfm_testing)
