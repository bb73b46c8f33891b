obsfm_add_library(obsfm_matching
  SRCS descriptor_products.cc matcher.cc pair_matching.cc two_nearest.cc two_view.cc
  DEPS obsfm_openblas obsfm_feature obsfm_scene obsfm_geometry opencv_core opencv_calib3d)

obsfm_add_test(matching matcher_test SRCS matcher_test.cc
  DEPS obsfm_matching opencv_imgproc opencv_imgcodecs)
obsfm_add_test(matching two_nearest_test SRCS two_nearest_test.cc
  DEPS obsfm_matching)
# The baseline and AVX2 clones of the row scan.
obsfm_add_emulated_test(matching two_nearest_test Nehalem)
obsfm_add_emulated_test(matching two_nearest_test Haswell)
obsfm_add_test(matching descriptor_products_test
  SRCS descriptor_products_test.cc DEPS obsfm_matching obsfm_testing)
