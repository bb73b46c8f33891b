# obsfm_add_library(NAME SRCS ... DEPS ...): one static library per module.
function(obsfm_add_library name)
  cmake_parse_arguments(ARG "" "" "SRCS;DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SRCS})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(${name} PUBLIC ${ARG_DEPS})
endfunction()

# obsfm_add_test(MODULE NAME SRCS ... DEPS ...): a GoogleTest executable
# registered with CTest as MODULE/NAME (e.g. priors/pos_reader_test).
function(obsfm_add_test module name)
  if(NOT OBSFM_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SRCS;DEPS" ${ARGN})
  set(target ${module}_${name})
  add_executable(${target} ${ARG_SRCS})
  target_link_libraries(${target} PRIVATE ${ARG_DEPS} GTest::gtest
                                          GTest::gtest_main)
  target_compile_definitions(
    ${target} PRIVATE OBSFM_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
                      OBSFM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_test(NAME ${module}/${name} COMMAND ${target})
  set_tests_properties(${module}/${name} PROPERTIES TIMEOUT 600)
endfunction()
