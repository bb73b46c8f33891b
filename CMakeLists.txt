cmake_minimum_required(VERSION 3.25)
project(obsfm VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(OBSFM_VULKAN "Build the Vulkan compute backend" ON)
option(OBSFM_OPENCL "Build the OpenCL compute backend" ON)
find_package(MPI COMPONENTS C QUIET)
option(OBSFM_MPI "Build the MPI cluster runtime (mpirun -np N obsfm run)"
       ${MPI_C_FOUND})
option(OBSFM_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(OBSFM_BUILD_TESTS "Build the unit and end-to-end tests" ON)
option(OBSFM_FUZZ "Build the libFuzzer targets of fuzz/ (Clang)" OFF)

if(OBSFM_SANITIZE)
  # Every UBSan finding fails the program (not a message and go on).
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
# The libFuzzer targets (fuzz/), also named by the checks of tests/.
set(OBSFM_FUZZ_TARGETS pos_reader rig gcp_reader pair_list exif_xmp database)
if(OBSFM_FUZZ)
  # The libraries instrumented for coverage; the targets link libFuzzer.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake
     /usr/share/cmake/geographiclib)
include(ObsfmDependencies)
include(ObsfmHelpers)

if(OBSFM_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(src/obsfm)
add_subdirectory(host)
add_subdirectory(tools)
if(OBSFM_FUZZ)
  add_subdirectory(fuzz)
endif()
if(OBSFM_BUILD_TESTS)
  add_subdirectory(tests)
  # What the sanitized check build (tools/setup.sh, OBSFM_CHECKS=1) needs:
  # the module unit tests and the fuzz targets.
  get_property(unit_tests GLOBAL PROPERTY OBSFM_UNIT_TESTS)
  add_custom_target(obsfm_checks)
  add_dependencies(obsfm_checks ${unit_tests})
  if(OBSFM_FUZZ)
    foreach(name IN LISTS OBSFM_FUZZ_TARGETS)
      add_dependencies(obsfm_checks ${name}_fuzz)
    endforeach()
  endif()
endif()
