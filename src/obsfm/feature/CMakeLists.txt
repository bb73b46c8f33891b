find_library(VLFEAT_LIBRARY vl REQUIRED)

obsfm_add_library(obsfm_feature
  SRCS sift.cc sift_plan.cc image_extraction.cc vlfeat_descriptors.cc vlfeat_scale_space.cc
  DEPS obsfm_compute obsfm_image obsfm_scene obsfm_util Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs ${VLFEAT_LIBRARY})
# VLFeat's values bit for bit: no fused multiply-add in the vectorised loops
# (no-trapping-math lets branches become selects, no-math-errno square roots
# vectors; neither changes a value).
set_source_files_properties(vlfeat_descriptors.cc vlfeat_scale_space.cc
  PROPERTIES COMPILE_OPTIONS
  "-ffp-contract=off;-fno-trapping-math;-fno-math-errno")

obsfm_add_test(feature sift_test SRCS sift_test.cc
  DEPS obsfm_feature obsfm_io opencv_imgcodecs opencv_calib3d opencv_features2d)

obsfm_add_test(feature sift_plan_test SRCS sift_plan_test.cc
  DEPS obsfm_feature)

obsfm_add_test(feature sift_numerics_test SRCS sift_numerics_test.cc
  DEPS obsfm_feature)

obsfm_add_test(feature vlfeat_dense_test SRCS vlfeat_dense_test.cc
  DEPS obsfm_feature)
# The baseline and AVX2 clones of the vectorised loops, bit for bit too.
obsfm_add_emulated_test(feature vlfeat_dense_test Nehalem)
obsfm_add_emulated_test(feature vlfeat_dense_test Haswell)
