add_executable(obsfm obsfm.cc commands.cc)
target_link_libraries(obsfm PRIVATE obsfm_pipeline obsfm_synthetic obsfm_host CLI11::CLI11)
set_target_properties(obsfm PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
