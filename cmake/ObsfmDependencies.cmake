# Every third-party dependency is found here, in one place. All come from
# Debian 12 packages installed by tools/setup.sh.
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d)
find_package(exiv2 REQUIRED)
find_package(GeographicLib REQUIRED)
find_package(nanoflann REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(Ceres REQUIRED)
find_package(PROJ REQUIRED CONFIG)
# Also without the tests: the benchmarks link the test support library.
find_package(GTest REQUIRED)

add_library(obsfm_geographiclib INTERFACE)
target_link_libraries(obsfm_geographiclib INTERFACE ${GeographicLib_LIBRARIES})
target_include_directories(obsfm_geographiclib INTERFACE
                           ${GeographicLib_INCLUDE_DIRS})

if(OBSFM_VULKAN)
  find_package(Vulkan REQUIRED)
  find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)
  find_program(SPIRV_VAL spirv-val REQUIRED)
endif()
if(OBSFM_OPENCL)
  find_package(OpenCL REQUIRED)
endif()

# OpenBLAS: the float GEMM of the matcher's dot products on CPUs without
# AVX-512 VNNI. Debian's build picks its kernels by CPU at run time.
find_library(OPENBLAS_LIBRARY NAMES openblas REQUIRED)
find_path(OPENBLAS_INCLUDE_DIR cblas.h REQUIRED
          PATH_SUFFIXES ${CMAKE_LIBRARY_ARCHITECTURE}/openblas-pthread
                        ${CMAKE_LIBRARY_ARCHITECTURE}/openblas-openmp
                        ${CMAKE_LIBRARY_ARCHITECTURE}/openblas-serial openblas)
add_library(obsfm_openblas INTERFACE)
target_link_libraries(obsfm_openblas INTERFACE ${OPENBLAS_LIBRARY})
target_include_directories(obsfm_openblas INTERFACE ${OPENBLAS_INCLUDE_DIR})
