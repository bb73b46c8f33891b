# Cross-module and end-to-end tests of the executables.
obsfm_add_test(tests cli_test SRCS cli_test.cc DEPS obsfm_util)
target_compile_definitions(tests_cli_test PRIVATE
  OBSFM_BINARY="$<TARGET_FILE:obsfm>"
  OBSFM_SIMULATOR="$<TARGET_FILE:obsfm_simulate_flight>")
add_dependencies(tests_cli_test obsfm obsfm_simulate_flight)

obsfm_add_test(tests extract_cli_test SRCS extract_cli_test.cc DEPS obsfm_io
  obsfm_sfm nlohmann_json::nlohmann_json opencv_imgcodecs opencv_imgproc)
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

obsfm_add_test(tests rolling_shutter_e2e_test SRCS rolling_shutter_e2e_test.cc
  DEPS obsfm_util nlohmann_json::nlohmann_json)
target_compile_definitions(tests_rolling_shutter_e2e_test PRIVATE
  OBSFM_BINARY="$<TARGET_FILE:obsfm>"
  OBSFM_RENDER_BLOCK="$<TARGET_FILE:obsfm_render_block>")
add_dependencies(tests_rolling_shutter_e2e_test obsfm obsfm_render_block)

obsfm_add_test(tests low_overlap_e2e_test SRCS low_overlap_e2e_test.cc
  DEPS obsfm_util nlohmann_json::nlohmann_json)
target_compile_definitions(tests_low_overlap_e2e_test PRIVATE
  OBSFM_BINARY="$<TARGET_FILE:obsfm>"
  OBSFM_RENDER_BLOCK="$<TARGET_FILE:obsfm_render_block>")
add_dependencies(tests_low_overlap_e2e_test obsfm obsfm_render_block)

obsfm_add_test(tests colmap4_e2e_test SRCS colmap4_e2e_test.cc
  DEPS obsfm_io obsfm_util nlohmann_json::nlohmann_json)
target_compile_definitions(tests_colmap4_e2e_test PRIVATE
  OBSFM_BINARY="$<TARGET_FILE:obsfm>"
  OBSFM_RENDER_BLOCK="$<TARGET_FILE:obsfm_render_block>")
add_dependencies(tests_colmap4_e2e_test obsfm obsfm_render_block)

obsfm_add_test(tests bad_inputs_test SRCS bad_inputs_test.cc DEPS obsfm_io
  obsfm_util exiv2lib opencv_core opencv_imgcodecs)
target_compile_definitions(tests_bad_inputs_test PRIVATE
  OBSFM_BINARY="$<TARGET_FILE:obsfm>")
add_dependencies(tests_bad_inputs_test obsfm)

# The sanitized build's checks (tests/checks): each module's unit tests
# under ASan/UBSan, each fuzz target 60 s. Skipped without build-check/
# (OBSFM_CHECKS=1 tools/setup.sh makes it), failed then under
# OBSFM_FAIL_ON_SKIP=1. COST: CTest starts the longest first (`-j2`).
foreach(module util geometry image compute cluster io feature matching priors pairs
               graph sfm synthetic pipeline)
  add_test(NAME checks/sanitized_${module}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/checks/sanitized_unit_tests.sh
                   ${module})
  set_tests_properties(checks/sanitized_${module} PROPERTIES TIMEOUT 1200
                       SKIP_RETURN_CODE 77 COST 30)
endforeach()
set_tests_properties(checks/sanitized_sfm PROPERTIES COST 400)
foreach(target IN LISTS OBSFM_FUZZ_TARGETS)
  add_test(NAME checks/fuzz_${target}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/checks/fuzz.sh ${target} 60)
  set_tests_properties(checks/fuzz_${target} PROPERTIES TIMEOUT 300
                       SKIP_RETURN_CODE 77 COST 60)
endforeach()

obsfm_add_test(tests determinism_test SRCS determinism_test.cc
  DEPS obsfm_io obsfm_util nlohmann_json::nlohmann_json opencv_imgcodecs)
target_compile_definitions(tests_determinism_test PRIVATE
  OBSFM_BINARY="$<TARGET_FILE:obsfm>")
add_dependencies(tests_determinism_test obsfm)

obsfm_add_test(tests full_disk_test SRCS full_disk_test.cc DEPS obsfm_util)
target_compile_definitions(tests_full_disk_test PRIVATE
  OBSFM_BINARY="$<TARGET_FILE:obsfm>")
add_dependencies(tests_full_disk_test obsfm)

obsfm_add_test(tests run_kill_test SRCS run_kill_test.cc DEPS obsfm_util
  nlohmann_json::nlohmann_json)
target_compile_definitions(tests_run_kill_test PRIVATE
  OBSFM_BINARY="$<TARGET_FILE:obsfm>")
add_dependencies(tests_run_kill_test obsfm)

# Matching on lavapipe (about 100 s of the GPU backends' runs) takes it
# past the default 600 s on a busy 2-core machine.
set_tests_properties(tests/run_e2e_test PROPERTIES COST 600 TIMEOUT 1200)
set_tests_properties(tests/distorted_lens_e2e_test PROPERTIES COST 150)
set_tests_properties(tests/rolling_shutter_e2e_test PROPERTIES COST 40)
set_tests_properties(tests/low_overlap_e2e_test PROPERTIES COST 20)
set_tests_properties(tests/extract_cli_test PROPERTIES COST 150)
set_tests_properties(tests/run_kill_test PROPERTIES COST 50)

# mpirun with 1, 2 and 3 ranks (skipped, and failed under OBSFM_FAIL_ON_SKIP,
# without MPI).
obsfm_add_test(tests cluster_mpi_test SRCS cluster_mpi_test.cc DEPS
  obsfm_testing obsfm_util nlohmann_json::nlohmann_json)
target_compile_definitions(tests_cluster_mpi_test PRIVATE
  OBSFM_BINARY="$<TARGET_FILE:obsfm>"
  $<$<BOOL:${OBSFM_MPI}>:OBSFM_HAVE_MPI>)
add_dependencies(tests_cluster_mpi_test obsfm)
set_tests_properties(tests/cluster_mpi_test PROPERTIES COST 60)

# The library's includes held to the module map of docs/architecture.md.
add_test(NAME tools/module_map
         COMMAND ${PROJECT_SOURCE_DIR}/tools/check_module_map.sh)
