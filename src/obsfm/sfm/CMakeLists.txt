obsfm_add_library(obsfm_sfm
  SRCS tracks.cc triangulation.cc reprojection_cost.cc bundle_adjustment.cc
       self_calibration.cc relative_pose.cc
       incremental_mapper.cc georeference.cc
       rotation_averaging.cc global_positioning.cc global_mapper.cc
       absolute_pose.cc pair_poses.cc strained_images.cc
       ground_control.cc model_comparison.cc
  DEPS obsfm_scene obsfm_geometry obsfm_util Ceres::ceres
       opencv_core opencv_calib3d)

obsfm_add_test(sfm tracks_test SRCS tracks_test.cc DEPS obsfm_sfm)
obsfm_add_test(sfm triangulation_test SRCS triangulation_test.cc DEPS obsfm_sfm)
obsfm_add_test(sfm reprojection_cost_test SRCS reprojection_cost_test.cc
  DEPS obsfm_sfm)
obsfm_add_test(sfm incremental_mapper_test SRCS incremental_mapper_test.cc
  DEPS obsfm_testing_sfm)
obsfm_add_test(sfm self_calibration_test SRCS self_calibration_test.cc
  DEPS obsfm_testing_sfm)
obsfm_add_test(sfm relative_pose_test SRCS relative_pose_test.cc
  DEPS obsfm_sfm)
obsfm_add_test(sfm georeference_test SRCS georeference_test.cc DEPS obsfm_sfm)
obsfm_add_test(sfm ground_control_test SRCS ground_control_test.cc
  DEPS obsfm_sfm)
obsfm_add_test(sfm model_comparison_test SRCS model_comparison_test.cc
  DEPS obsfm_sfm)
obsfm_add_test(sfm rotation_averaging_test SRCS rotation_averaging_test.cc
  DEPS obsfm_sfm)
obsfm_add_test(sfm strained_images_test SRCS strained_images_test.cc
  DEPS obsfm_testing_sfm)
obsfm_add_test(sfm global_mapper_test SRCS global_mapper_test.cc
  DEPS obsfm_testing_sfm)
