obsfm_add_library(obsfm_pipeline
  SRCS priors_stage.cc
  DEPS obsfm_priors)

obsfm_add_test(pipeline priors_stage_test SRCS priors_stage_test.cc
  DEPS obsfm_pipeline)
