# Backends, devices and the registry of their implementations; the native
# CPU image operations. host/ fills the registry; this module never sees it.
obsfm_add_library(obsfm_compute
  SRCS backend.cc device.cc registry.cc image_ops.cc
  DEPS obsfm_util fmt::fmt spdlog::spdlog opencv_core opencv_imgproc)
# The numerics shared with the GLSL shaders and OpenCL kernels.
target_include_directories(obsfm_compute PUBLIC ${PROJECT_SOURCE_DIR}/shaders/include)

obsfm_add_test(compute registry_test SRCS registry_test.cc DEPS obsfm_compute)
