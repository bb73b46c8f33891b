# The GPU runtime: Vulkan and OpenCL objects and the GPU implementations of
# library interfaces, registered with obsfm/compute's registry by
# host/register_backends.h; shaders/ and kernels/ embedded at build time.
set(generated ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(sources register_backends.cc kernel_device.cc
    gpu_sift/gpu_sift_extractor.cc gpu_sift/kernel_image_ops.cc
    gpu_match/gpu_feature_matcher.cc)
set(libraries obsfm_matching obsfm_feature obsfm_compute obsfm_util spdlog::spdlog)
set(sift_kernels sift_ingest sift_crop sift_blur sift_dog sift_extrema
    sift_refine sift_gradient sift_orientation sift_descriptor sift_finish
    sift_downsample
    compact_count compact_scan compact_write sift_probe)
set(definitions)
if(OBSFM_VULKAN)
  obsfm_embed_shader_kernels(sift_spv_headers OUT_DIR ${generated}
    INCLUDE_DIR ${PROJECT_SOURCE_DIR}/shaders/include
    SHADER ${PROJECT_SOURCE_DIR}/shaders/sift.comp KERNELS ${sift_kernels})
  obsfm_embed_shader_kernels(match_spv_headers OUT_DIR ${generated}
    INCLUDE_DIR ${PROJECT_SOURCE_DIR}/shaders/include
    SHADER ${PROJECT_SOURCE_DIR}/shaders/match.comp KERNELS match_scan)
  obsfm_embed_shader_kernels(match_dot4_spv_headers OUT_DIR ${generated}
    INCLUDE_DIR ${PROJECT_SOURCE_DIR}/shaders/include
    SHADER ${PROJECT_SOURCE_DIR}/shaders/match.comp KERNELS match_scan
    VARIANT dot4)
  list(APPEND sources vulkan/vulkan_error.cc vulkan/instance.cc vulkan/device.cc
       vulkan/buffer.cc vulkan/compute_pipeline.cc vulkan/command_buffer.cc
       vulkan/vulkan_kernel_device.cc vulkan/vulkan_loader.cc
       ${sift_spv_headers} ${match_spv_headers} ${match_dot4_spv_headers})
  # The loader is opened at run time (vulkan_loader.h): headers only here.
  list(APPEND libraries Vulkan::Headers ${CMAKE_DL_LIBS})
  list(APPEND definitions OBSFM_HAVE_VULKAN)
endif()
if(OBSFM_OPENCL)
  obsfm_embed_kernels(cl_headers OUT_DIR ${generated}
    INCLUDE_DIR ${PROJECT_SOURCE_DIR}/shaders/include
    KERNELS ${PROJECT_SOURCE_DIR}/kernels/sift.cl
            ${PROJECT_SOURCE_DIR}/kernels/match.cl)
  list(APPEND sources opencl/opencl_devices.cc opencl/opencl_loader.cc
       opencl/program_cache.cc opencl/opencl_kernel_device.cc ${cl_headers})
  # The ICD loader is opened at run time (opencl_loader.cc): headers only.
  list(APPEND libraries ${CMAKE_DL_LIBS})
  set(opencl_includes ${OpenCL_INCLUDE_DIRS})
  list(APPEND definitions OBSFM_HAVE_OPENCL)
endif()
# The cluster runtime: MPI when built (OBSFM_MPI), else a launch of several
# ranks is refused.
list(APPEND sources mpi/launcher.cc)
list(APPEND libraries obsfm_cluster)
if(OBSFM_MPI)
  find_package(MPI COMPONENTS C REQUIRED)
  list(APPEND sources mpi/mpi_session.cc)
  # The C API only (Open MPI's and MPICH's headers pull C++ bindings in).
  set_source_files_properties(mpi/mpi_session.cc PROPERTIES
    COMPILE_DEFINITIONS "OMPI_SKIP_MPICXX=1;MPICH_SKIP_MPICXX=1")
  list(APPEND libraries MPI::MPI_C)
  list(APPEND definitions OBSFM_HAVE_MPI)
else()
  list(APPEND sources mpi/no_mpi_session.cc)
endif()
add_library(obsfm_host STATIC ${sources})
target_include_directories(obsfm_host PUBLIC ${PROJECT_SOURCE_DIR}
                           PRIVATE ${generated} ${opencl_includes})
target_link_libraries(obsfm_host PUBLIC ${libraries})
target_compile_definitions(obsfm_host PUBLIC ${definitions})
if(OBSFM_VULKAN)
  target_compile_definitions(obsfm_host PRIVATE VK_NO_PROTOTYPES)
endif()

obsfm_add_test(host image_ops_test SRCS image_ops_test.cc DEPS obsfm_host
  opencv_imgcodecs opencv_imgproc)
obsfm_add_test(host gpu_sift_test SRCS gpu_sift_test.cc DEPS obsfm_host
  obsfm_matching opencv_imgcodecs opencv_imgproc)
obsfm_add_test(host gpu_match_test SRCS gpu_match_test.cc DEPS obsfm_host
  obsfm_matching obsfm_testing)
if(OBSFM_BUILD_TESTS)
  set_tests_properties(host/gpu_sift_test PROPERTIES COST 120)
  set_tests_properties(host/gpu_match_test PROPERTIES COST 160)
endif()
