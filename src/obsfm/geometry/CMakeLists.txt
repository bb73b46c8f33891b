obsfm_add_library(obsfm_geometry
  SRCS rotation.cc geodetic.cc camera_model.cc polygon.cc rolling_shutter.cc
  DEPS obsfm_util fmt::fmt Eigen3::Eigen Boost::headers obsfm_geographiclib)

obsfm_add_test(geometry rotation_test SRCS rotation_test.cc DEPS obsfm_geometry)
obsfm_add_test(geometry geodetic_test SRCS geodetic_test.cc DEPS obsfm_geometry)
obsfm_add_test(geometry camera_model_test SRCS camera_model_test.cc
  DEPS obsfm_geometry opencv_core opencv_calib3d)
obsfm_add_test(geometry polygon_test SRCS polygon_test.cc DEPS obsfm_testing)
obsfm_add_test(geometry rolling_shutter_test SRCS rolling_shutter_test.cc
  DEPS obsfm_geometry)
