obsfm_add_library(obsfm_io
  SRCS database.cc database_frames.cc database_schema.cc colmap_model.cc
    colmap_rigs.cc
  DEPS obsfm_scene obsfm_util fmt::fmt Eigen3::Eigen SQLite::SQLite3)

obsfm_add_test(io database_test SRCS database_test.cc DEPS obsfm_io)
obsfm_add_test(io colmap_model_test SRCS colmap_model_test.cc
  DEPS obsfm_io obsfm_testing)
obsfm_add_test(io database_colmap4_test SRCS database_colmap4_test.cc
  DEPS obsfm_io)
