# libFuzzer targets for the parsers of user input (OBSFM_FUZZ=ON, Clang):
# build/fuzz/<name>_fuzz, seed corpus in fuzz/corpus/<name>/. CI runs each
# for 60 s (tests/checks, with the sanitized build of tools/setup.sh);
# tools/bench/fuzz.sh runs them longer.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "OBSFM_FUZZ needs Clang (CXX=clang++)")
endif()

set(fuzz_deps_pos_reader obsfm_priors)
set(fuzz_deps_rig obsfm_priors)
set(fuzz_deps_gcp_reader obsfm_priors)
set(fuzz_deps_pair_list obsfm_pipeline)
set(fuzz_deps_exif_xmp obsfm_priors)
set(fuzz_deps_database obsfm_io)
foreach(name IN LISTS OBSFM_FUZZ_TARGETS)
  add_executable(${name}_fuzz ${name}_fuzz.cc)
  target_include_directories(${name}_fuzz PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
  target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name}_fuzz PRIVATE ${fuzz_deps_${name}})
endforeach()
