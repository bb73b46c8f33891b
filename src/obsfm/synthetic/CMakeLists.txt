obsfm_add_library(obsfm_synthetic
  SRCS procedural_texture.cc urban_scene.cc scene_renderer.cc synthetic_block.cc
  DEPS obsfm_priors obsfm_geometry obsfm_util opencv_core opencv_imgcodecs)
