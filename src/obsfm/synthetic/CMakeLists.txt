obsfm_add_library(obsfm_synthetic
  SRCS flight_simulator.cc procedural_texture.cc urban_scene.cc
       scene_renderer.cc synthetic_block.cc
  DEPS obsfm_priors obsfm_geometry obsfm_util opencv_core opencv_imgcodecs)

obsfm_add_test(synthetic scene_renderer_test SRCS scene_renderer_test.cc
  DEPS obsfm_synthetic obsfm_feature obsfm_matching opencv_imgproc)

obsfm_add_test(synthetic flight_simulator_test SRCS flight_simulator_test.cc
  DEPS obsfm_synthetic)
