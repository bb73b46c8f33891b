# The types several modules share: features, matches, two-view geometries,
# verified pairs, tracks and the reconstruction.
obsfm_add_library(obsfm_scene
  SRCS two_view_geometry.cc colmap_camera.cc reconstruction.cc
  DEPS obsfm_geometry Eigen3::Eigen)

obsfm_add_test(scene colmap_camera_test SRCS colmap_camera_test.cc
  DEPS obsfm_scene)
obsfm_add_test(scene reconstruction_test SRCS reconstruction_test.cc
  DEPS obsfm_scene obsfm_testing)
