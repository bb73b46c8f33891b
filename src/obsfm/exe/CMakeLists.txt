add_executable(obsfm obsfm.cc commands.cc flags.cc pairs_command.cc
  extract_command.cc match_command.cc map_command.cc run_command.cc
  demo_command.cc eval_command.cc devices_command.cc cluster_role.cc)
target_link_libraries(obsfm PRIVATE obsfm_pipeline obsfm_eval obsfm_synthetic obsfm_host CLI11::CLI11)
set_target_properties(obsfm PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
