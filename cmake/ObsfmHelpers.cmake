# obsfm_add_library(NAME SRCS ... DEPS ...): one static library per module.
function(obsfm_add_library name)
  cmake_parse_arguments(ARG "" "" "SRCS;DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SRCS})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(${name} PUBLIC ${ARG_DEPS})
endfunction()

# obsfm_add_test(MODULE NAME SRCS ... DEPS ...): a GoogleTest executable
# registered with CTest as MODULE/NAME (e.g. priors/pos_reader_test), with
# obsfm_gtest_main as its main.
function(obsfm_add_test module name)
  if(NOT OBSFM_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SRCS;DEPS" ${ARGN})
  set(target ${module}_${name})
  add_executable(${target} ${ARG_SRCS})
  target_link_libraries(${target} PRIVATE ${ARG_DEPS} GTest::gtest
                                          obsfm_gtest_main)
  target_compile_definitions(
    ${target} PRIVATE OBSFM_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
                      OBSFM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_test(NAME ${module}/${name} COMMAND ${target})
  # obsfm_gtest_main exits 77 when tests were skipped (a missing
  # dependency): CTest then reports the program as skipped, not passed.
  set_tests_properties(${module}/${name} PROPERTIES TIMEOUT 600
                       SKIP_RETURN_CODE 77)
  if(NOT module STREQUAL "tests" AND NOT module STREQUAL "host")
    set_property(GLOBAL APPEND PROPERTY OBSFM_UNIT_TESTS ${target})
  endif()
endfunction()

# obsfm_add_emulated_test(MODULE NAME CPU): the test program MODULE_NAME run
# again on an emulated CPU model (tools/run_on_cpu.sh: qemu-user), as
# MODULE/NAME_on_CPU, for the clones of run-time dispatched loops that this
# machine's CPU would not pick.
function(obsfm_add_emulated_test module name cpu)
  if(NOT OBSFM_BUILD_TESTS)
    return()
  endif()
  add_test(NAME ${module}/${name}_on_${cpu}
           COMMAND ${PROJECT_SOURCE_DIR}/tools/run_on_cpu.sh ${cpu}
                   $<TARGET_FILE:${module}_${name}>)
  set_tests_properties(${module}/${name}_on_${cpu} PROPERTIES TIMEOUT 600
                       SKIP_RETURN_CODE 77)
endfunction()

# gaussian_blur -> GaussianBlur (names of embedded symbols).
function(obsfm_camel_case out_var name)
  set(symbol "")
  string(REPLACE "_" ";" words "${name}")
  foreach(word IN LISTS words)
    string(SUBSTRING "${word}" 0 1 first)
    string(TOUPPER "${first}" first)
    string(SUBSTRING "${word}" 1 -1 rest)
    string(APPEND symbol "${first}${rest}")
  endforeach()
  set(${out_var} ${symbol} PARENT_SCOPE)
endfunction()

# One GLSL file holding several kernels -> one SPIR-V module a kernel,
# compiled with -DOBSFM_ONLY_<kernel> -> <kernel>_spv.h, k<Kernel>Spv.
# VARIANT v: also -DOBSFM_<V>, into <kernel>_<v>_spv.h, k<Kernel><V>Spv.
function(obsfm_embed_shader_kernels out_var)
  cmake_parse_arguments(ARG "" "OUT_DIR;INCLUDE_DIR;SHADER;VARIANT" "KERNELS"
                        ${ARGN})
  find_program(GLSLANG glslangValidator REQUIRED)
  find_program(SPIRV_VAL spirv-val REQUIRED)
  file(GLOB shared_headers CONFIGURE_DEPENDS ${ARG_INCLUDE_DIR}/*.h)
  set(headers)
  foreach(name IN LISTS ARG_KERNELS)
    set(defines -DOBSFM_ONLY_${name})
    set(out_name ${name})
    if(ARG_VARIANT)
      string(TOUPPER ${ARG_VARIANT} variant_macro)
      list(APPEND defines -DOBSFM_${variant_macro})
      set(out_name ${name}_${ARG_VARIANT})
    endif()
    obsfm_camel_case(symbol ${out_name})
    set(spv ${ARG_OUT_DIR}/${out_name}.spv)
    set(header ${ARG_OUT_DIR}/${out_name}_spv.h)
    add_custom_command(
      OUTPUT ${header}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${ARG_OUT_DIR}
      COMMAND ${GLSLANG} -V --target-env vulkan1.1 -I${ARG_INCLUDE_DIR}
              ${defines} ${ARG_SHADER} -o ${spv}
      COMMAND ${SPIRV_VAL} --target-env vulkan1.1 ${spv}
      COMMAND ${CMAKE_COMMAND} -DMODE=SPV -DINPUT=${spv} -DOUTPUT=${header}
              -DNAME=k${symbol}Spv -P ${PROJECT_SOURCE_DIR}/cmake/EmbedFile.cmake
      DEPENDS ${ARG_SHADER} ${PROJECT_SOURCE_DIR}/cmake/EmbedFile.cmake
              ${shared_headers}
      COMMENT "SPIR-V ${name} (${ARG_SHADER})"
      VERBATIM)
    list(APPEND headers ${header})
  endforeach()
  set(${out_var} ${headers} PARENT_SCOPE)
endfunction()

# OpenCL C sources -> headers <name>_cl.h with char k<Name>Cl[] in OUT_DIR,
# their #include "x.h" of INCLUDE_DIR inlined.
function(obsfm_embed_kernels out_var)
  cmake_parse_arguments(ARG "" "OUT_DIR;INCLUDE_DIR" "KERNELS" ${ARGN})
  file(GLOB shared_headers CONFIGURE_DEPENDS ${ARG_INCLUDE_DIR}/*.h)
  set(headers)
  foreach(kernel IN LISTS ARG_KERNELS)
    get_filename_component(name ${kernel} NAME_WE)
    obsfm_camel_case(symbol ${name})
    set(header ${ARG_OUT_DIR}/${name}_cl.h)
    add_custom_command(
      OUTPUT ${header}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${ARG_OUT_DIR}
      COMMAND ${CMAKE_COMMAND} -DMODE=TEXT -DINPUT=${kernel} -DOUTPUT=${header}
              -DNAME=k${symbol}Cl -DINCLUDE_DIR=${ARG_INCLUDE_DIR}
              -P ${PROJECT_SOURCE_DIR}/cmake/EmbedFile.cmake
      DEPENDS ${kernel} ${PROJECT_SOURCE_DIR}/cmake/EmbedFile.cmake
              ${shared_headers}
      COMMENT "OpenCL ${name}.cl"
      VERBATIM)
    list(APPEND headers ${header})
  endforeach()
  set(${out_var} ${headers} PARENT_SCOPE)
endfunction()
