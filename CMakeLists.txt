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
option(OBSFM_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(OBSFM_BUILD_TESTS "Build the unit and end-to-end tests" ON)

if(OBSFM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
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
if(OBSFM_BUILD_TESTS)
  add_subdirectory(tests)
endif()
