find_library(VLFEAT_LIBRARY vl REQUIRED)

obsfm_add_library(obsfm_feature
  SRCS sift.cc sift_plan.cc
  DEPS obsfm_compute obsfm_image obsfm_scene obsfm_util Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs ${VLFEAT_LIBRARY})

obsfm_add_test(feature sift_test SRCS sift_test.cc
  DEPS obsfm_feature obsfm_io opencv_imgcodecs opencv_calib3d opencv_features2d)

obsfm_add_test(feature sift_numerics_test SRCS sift_numerics_test.cc
  DEPS obsfm_feature)
