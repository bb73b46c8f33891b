# Structure from motion over tracks, in folders by job: estimators/ (poses
# of pairs and of one image, triangulation), bundle_adjustment/ (the
# reprojection cost, the adjuster, self-calibration), incremental/ and
# global/ (the two mappers), georeferencing/ (the tie of a model to its
# priors, GNSS and GCP adjustments);
# tracks and model comparison at the top.
obsfm_add_library(obsfm_sfm
  SRCS tracks.cc model_comparison.cc
       estimators/relative_pose.cc estimators/absolute_pose.cc
       estimators/triangulation.cc estimators/pair_poses.cc
       bundle_adjustment/reprojection_cost.cc
       bundle_adjustment/bundle_adjustment.cc
       bundle_adjustment/self_calibration.cc
       incremental/incremental_mapper.cc
       global/rotation_averaging.cc global/global_positioning.cc
       global/strained_images.cc global/global_mapper.cc
       georeferencing/georeference.cc georeferencing/ground_control.cc
       georeferencing/prior_frame.cc georeferencing/flight_track.cc
  DEPS obsfm_scene obsfm_geometry obsfm_util Ceres::ceres
       opencv_core opencv_calib3d)

obsfm_add_test(sfm tracks_test SRCS tracks_test.cc DEPS obsfm_sfm)
obsfm_add_test(sfm model_comparison_test SRCS model_comparison_test.cc
  DEPS obsfm_sfm)
obsfm_add_test(sfm triangulation_test SRCS estimators/triangulation_test.cc
  DEPS obsfm_sfm)
obsfm_add_test(sfm relative_pose_test SRCS estimators/relative_pose_test.cc
  DEPS obsfm_sfm)
obsfm_add_test(sfm reprojection_cost_test
  SRCS bundle_adjustment/reprojection_cost_test.cc DEPS obsfm_sfm)
obsfm_add_test(sfm self_calibration_test
  SRCS bundle_adjustment/self_calibration_test.cc DEPS obsfm_testing_sfm)
obsfm_add_test(sfm incremental_mapper_test
  SRCS incremental/incremental_mapper_test.cc DEPS obsfm_testing_sfm)
obsfm_add_test(sfm rotation_averaging_test
  SRCS global/rotation_averaging_test.cc DEPS obsfm_sfm)
obsfm_add_test(sfm strained_images_test SRCS global/strained_images_test.cc
  DEPS obsfm_testing_sfm)
obsfm_add_test(sfm global_mapper_test SRCS global/global_mapper_test.cc
  DEPS obsfm_testing_sfm)
obsfm_add_test(sfm georeference_test SRCS georeferencing/georeference_test.cc
  DEPS obsfm_sfm)
obsfm_add_test(sfm ground_control_test
  SRCS georeferencing/ground_control_test.cc DEPS obsfm_sfm)
obsfm_add_test(sfm rolling_shutter_adjustment_test
  SRCS bundle_adjustment/rolling_shutter_adjustment_test.cc DEPS obsfm_sfm)
obsfm_add_test(sfm prior_frame_test SRCS georeferencing/prior_frame_test.cc
  DEPS obsfm_sfm)
obsfm_add_test(sfm absolute_pose_test SRCS estimators/absolute_pose_test.cc
  DEPS obsfm_sfm)
obsfm_add_test(sfm flight_track_test SRCS georeferencing/flight_track_test.cc
  DEPS obsfm_sfm)
