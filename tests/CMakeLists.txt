# Cross-module and end-to-end tests of the executables.
obsfm_add_test(tests cli_test SRCS cli_test.cc DEPS obsfm_util)
target_compile_definitions(tests_cli_test PRIVATE
  OBSFM_BINARY="$<TARGET_FILE:obsfm>"
  OBSFM_SIMULATOR="$<TARGET_FILE:obsfm_simulate_flight>")
add_dependencies(tests_cli_test obsfm obsfm_simulate_flight)

obsfm_add_test(tests extract_cli_test SRCS extract_cli_test.cc DEPS obsfm_io
  obsfm_sfm nlohmann_json::nlohmann_json)
target_compile_definitions(tests_extract_cli_test PRIVATE
  OBSFM_BINARY="$<TARGET_FILE:obsfm>")
add_dependencies(tests_extract_cli_test obsfm)

obsfm_add_test(tests run_e2e_test SRCS run_e2e_test.cc DEPS obsfm_priors obsfm_io
  nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs)
target_compile_definitions(tests_run_e2e_test PRIVATE
  OBSFM_BINARY="$<TARGET_FILE:obsfm>")
add_dependencies(tests_run_e2e_test obsfm)

obsfm_add_test(tests distorted_lens_e2e_test SRCS distorted_lens_e2e_test.cc
  DEPS obsfm_io obsfm_util nlohmann_json::nlohmann_json)
target_compile_definitions(tests_distorted_lens_e2e_test PRIVATE
  OBSFM_BINARY="$<TARGET_FILE:obsfm>"
  OBSFM_RENDER_BLOCK="$<TARGET_FILE:obsfm_render_block>")
add_dependencies(tests_distorted_lens_e2e_test obsfm obsfm_render_block)

obsfm_add_test(tests bad_inputs_test SRCS bad_inputs_test.cc DEPS obsfm_io
  obsfm_util exiv2lib opencv_core opencv_imgcodecs)
target_compile_definitions(tests_bad_inputs_test PRIVATE
  OBSFM_BINARY="$<TARGET_FILE:obsfm>")
add_dependencies(tests_bad_inputs_test obsfm)
