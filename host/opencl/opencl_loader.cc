// Forwarding definitions of the OpenCL C functions CLHPP calls, to the ICD
// loader (libOpenCL.so.1) opened with dlopen on first use: a machine without
// it still runs obsfm (the OpenCL backend reports "unavailable"). One line
// a function of /usr/include/CL/cl.h (OpenCL headers 3.0) that obsfm links,
// its parameters and arguments; add one when the linker asks for it.
#include "host/opencl/opencl_loader.h"

#include <CL/cl_ext.h>
#include <dlfcn.h>

#include <cstdlib>
#include <string>

#include "host/opencl/opencl_config.h"

namespace obsfm::opencl {
namespace {

struct Library {
  void* handle = nullptr;
  std::string error;
};

const Library& Loader() {
  static const Library library = [] {
    Library l;
    // OBSFM_OPENCL_LOADER names another ICD loader (tests, odd installs).
    const char* name = std::getenv("OBSFM_OPENCL_LOADER");
    if (!name || !*name) name = "libOpenCL.so.1";
    l.handle = dlopen(name, RTLD_NOW | RTLD_LOCAL);
    if (!l.handle) {
      l.error = std::string("cannot load the OpenCL ICD loader ") + name +
                " (" + dlerror() + ")";
    }
    return l;
  }();
  return library;
}

template <typename F>
F* Resolve(const char* name) {
  const Library& l = Loader();
  return l.handle ? reinterpret_cast<F*>(dlsym(l.handle, name)) : nullptr;
}

}  // namespace

std::string OpenClLoaderError() { return Loader().error; }

}  // namespace obsfm::opencl

using obsfm::opencl::Resolve;

// Each function forwards to the loader's; a missing loader makes it fail
// as OpenCL fails: CL_INVALID_OPERATION, returned or through errcode_ret.
#define OBSFM_CL_STATUS(name, params, args)          \
  CL_API_ENTRY cl_int CL_API_CALL name params {      \
    static auto* f = Resolve<decltype(name)>(#name); \
    return f ? f args : CL_INVALID_OPERATION;        \
  }
#define OBSFM_CL_OBJECT(type, name, params, args)         \
  CL_API_ENTRY type CL_API_CALL name params {             \
    static auto* f = Resolve<decltype(name)>(#name);      \
    if (f) return f args;                                 \
    if (errcode_ret) *errcode_ret = CL_INVALID_OPERATION; \
    return nullptr;                                       \
  }

extern "C" {

OBSFM_CL_STATUS(
    clBuildProgram,
    (cl_program program, cl_uint num_devices, const cl_device_id* device_list,
     const char* options,
     void(CL_CALLBACK* pfn_notify)(cl_program program, void* user_data),
     void* user_data),
    (program, num_devices, device_list, options, pfn_notify, user_data))
OBSFM_CL_OBJECT(cl_mem, clCreateBuffer,
                (cl_context context, cl_mem_flags flags, size_t size,
                 void* host_ptr, cl_int* errcode_ret),
                (context, flags, size, host_ptr, errcode_ret))
OBSFM_CL_OBJECT(cl_command_queue, clCreateCommandQueue,
                (cl_context context, cl_device_id device,
                 cl_command_queue_properties properties, cl_int* errcode_ret),
                (context, device, properties, errcode_ret))
OBSFM_CL_OBJECT(cl_context, clCreateContext,
                (const cl_context_properties* properties, cl_uint num_devices,
                 const cl_device_id* devices,
                 void(CL_CALLBACK* pfn_notify)(const char* errinfo,
                                               const void* private_info,
                                               size_t cb, void* user_data),
                 void* user_data, cl_int* errcode_ret),
                (properties, num_devices, devices, pfn_notify, user_data,
                 errcode_ret))
OBSFM_CL_OBJECT(cl_kernel, clCreateKernel,
                (cl_program program, const char* kernel_name,
                 cl_int* errcode_ret),
                (program, kernel_name, errcode_ret))
OBSFM_CL_OBJECT(cl_program, clCreateProgramWithBinary,
                (cl_context context, cl_uint num_devices,
                 const cl_device_id* device_list, const size_t* lengths,
                 const unsigned char** binaries, cl_int* binary_status,
                 cl_int* errcode_ret),
                (context, num_devices, device_list, lengths, binaries,
                 binary_status, errcode_ret))
OBSFM_CL_OBJECT(cl_program, clCreateProgramWithSource,
                (cl_context context, cl_uint count, const char** strings,
                 const size_t* lengths, cl_int* errcode_ret),
                (context, count, strings, lengths, errcode_ret))
OBSFM_CL_STATUS(clEnqueueNDRangeKernel,
                (cl_command_queue command_queue, cl_kernel kernel,
                 cl_uint work_dim, const size_t* global_work_offset,
                 const size_t* global_work_size, const size_t* local_work_size,
                 cl_uint num_events_in_wait_list,
                 const cl_event* event_wait_list, cl_event* event),
                (command_queue, kernel, work_dim, global_work_offset,
                 global_work_size, local_work_size, num_events_in_wait_list,
                 event_wait_list, event))
OBSFM_CL_STATUS(clEnqueueReadBuffer,
                (cl_command_queue command_queue, cl_mem buffer,
                 cl_bool blocking_read, size_t offset, size_t size, void* ptr,
                 cl_uint num_events_in_wait_list,
                 const cl_event* event_wait_list, cl_event* event),
                (command_queue, buffer, blocking_read, offset, size, ptr,
                 num_events_in_wait_list, event_wait_list, event))
OBSFM_CL_STATUS(clEnqueueWriteBuffer,
                (cl_command_queue command_queue, cl_mem buffer,
                 cl_bool blocking_write, size_t offset, size_t size,
                 const void* ptr, cl_uint num_events_in_wait_list,
                 const cl_event* event_wait_list, cl_event* event),
                (command_queue, buffer, blocking_write, offset, size, ptr,
                 num_events_in_wait_list, event_wait_list, event))
OBSFM_CL_STATUS(clFinish, (cl_command_queue command_queue), (command_queue))
OBSFM_CL_STATUS(clGetDeviceIDs,
                (cl_platform_id platform, cl_device_type device_type,
                 cl_uint num_entries, cl_device_id* devices,
                 cl_uint* num_devices),
                (platform, device_type, num_entries, devices, num_devices))
OBSFM_CL_STATUS(clGetDeviceInfo,
                (cl_device_id device, cl_device_info param_name,
                 size_t param_value_size, void* param_value,
                 size_t* param_value_size_ret),
                (device, param_name, param_value_size, param_value,
                 param_value_size_ret))
OBSFM_CL_STATUS(clGetEventProfilingInfo,
                (cl_event event, cl_profiling_info param_name,
                 size_t param_value_size, void* param_value,
                 size_t* param_value_size_ret),
                (event, param_name, param_value_size, param_value,
                 param_value_size_ret))
OBSFM_CL_STATUS(clGetPlatformIDs,
                (cl_uint num_entries, cl_platform_id* platforms,
                 cl_uint* num_platforms),
                (num_entries, platforms, num_platforms))
OBSFM_CL_STATUS(clGetPlatformInfo,
                (cl_platform_id platform, cl_platform_info param_name,
                 size_t param_value_size, void* param_value,
                 size_t* param_value_size_ret),
                (platform, param_name, param_value_size, param_value,
                 param_value_size_ret))
OBSFM_CL_STATUS(clGetProgramBuildInfo,
                (cl_program program, cl_device_id device,
                 cl_program_build_info param_name, size_t param_value_size,
                 void* param_value, size_t* param_value_size_ret),
                (program, device, param_name, param_value_size, param_value,
                 param_value_size_ret))
OBSFM_CL_STATUS(clGetProgramInfo,
                (cl_program program, cl_program_info param_name,
                 size_t param_value_size, void* param_value,
                 size_t* param_value_size_ret),
                (program, param_name, param_value_size, param_value,
                 param_value_size_ret))
OBSFM_CL_STATUS(clReleaseCommandQueue, (cl_command_queue command_queue),
                (command_queue))
OBSFM_CL_STATUS(clReleaseContext, (cl_context context), (context))
OBSFM_CL_STATUS(clReleaseDevice, (cl_device_id device), (device))
OBSFM_CL_STATUS(clReleaseEvent, (cl_event event), (event))
OBSFM_CL_STATUS(clReleaseKernel, (cl_kernel kernel), (kernel))
OBSFM_CL_STATUS(clReleaseMemObject, (cl_mem memobj), (memobj))
OBSFM_CL_STATUS(clReleaseProgram, (cl_program program), (program))
OBSFM_CL_STATUS(clRetainContext, (cl_context context), (context))
OBSFM_CL_STATUS(clRetainDevice, (cl_device_id device), (device))
OBSFM_CL_STATUS(clRetainProgram, (cl_program program), (program))
OBSFM_CL_STATUS(clSetKernelArg,
                (cl_kernel kernel, cl_uint arg_index, size_t arg_size,
                 const void* arg_value),
                (kernel, arg_index, arg_size, arg_value))

}  // extern "C"
