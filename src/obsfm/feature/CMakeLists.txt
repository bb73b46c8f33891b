find_library(VLFEAT_LIBRARY vl REQUIRED)

obsfm_add_library(obsfm_feature
  SRCS backend.cc sift.cc image_ops.cc
  DEPS obsfm_util Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs ${VLFEAT_LIBRARY})
# The numerics shared with the GLSL shaders and OpenCL kernels.
target_include_directories(obsfm_feature PUBLIC ${PROJECT_SOURCE_DIR}/shaders/include)

obsfm_add_test(feature sift_test SRCS sift_test.cc
  DEPS obsfm_feature obsfm_io opencv_imgcodecs opencv_calib3d opencv_features2d)
