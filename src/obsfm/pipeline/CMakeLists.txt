obsfm_add_library(obsfm_pipeline
  SRCS priors_stage.cc pairs_stage.cc extract_stage.cc colmap_frames.cc match_stage.cc map_stage.cc
       mapper_input.cc repair_stage.cc workspace.cc stage_steps.cc
       run_pipeline.cc cluster_setup.cc
  DEPS obsfm_cluster obsfm_priors obsfm_pairs obsfm_graph obsfm_report obsfm_feature obsfm_io obsfm_matching obsfm_sfm
       nlohmann_json::nlohmann_json)

obsfm_add_test(pipeline priors_stage_test SRCS priors_stage_test.cc
  DEPS obsfm_pipeline)
obsfm_add_test(pipeline pairs_stage_test SRCS pairs_stage_test.cc
  DEPS obsfm_pipeline obsfm_synthetic)
obsfm_add_test(pipeline extract_stage_test SRCS extract_stage_test.cc
  DEPS obsfm_pipeline)
obsfm_add_test(pipeline match_stage_test SRCS match_stage_test.cc
  DEPS obsfm_pipeline)
obsfm_add_test(pipeline repair_stage_test SRCS repair_stage_test.cc
  DEPS obsfm_pipeline)
obsfm_add_test(pipeline mapper_input_test SRCS mapper_input_test.cc
  DEPS obsfm_pipeline obsfm_testing)
obsfm_add_test(pipeline workspace_test SRCS workspace_test.cc
  DEPS obsfm_pipeline obsfm_testing)
obsfm_add_test(pipeline cluster_test SRCS cluster_test.cc
  DEPS obsfm_pipeline obsfm_testing)
