obsfm_add_library(obsfm_image
  SRCS image_file.cc
  DEPS obsfm_util exiv2lib opencv_core opencv_imgcodecs)

obsfm_add_test(image image_file_test SRCS image_file_test.cc DEPS obsfm_image
  obsfm_testing)
