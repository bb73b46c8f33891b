obsfm_add_library(obsfm_report
  SRCS pair_figures.cc
  DEPS obsfm_priors obsfm_graph opencv_core opencv_imgproc opencv_imgcodecs)
