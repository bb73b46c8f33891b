// Forwarding definitions of the OpenCL C functions CLHPP calls, to the ICD
// loader (libOpenCL.so.1) opened with dlopen on first use: a machine without
// it still runs obsfm (the OpenCL backend reports "unavailable"). Generated
// from /usr/include/CL/cl.h (OpenCL headers 3.0) for the functions obsfm
// links; add a function here when the linker asks for it.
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

extern "C" {

CL_API_ENTRY cl_int CL_API_CALL clBuildProgram(
    cl_program program, cl_uint num_devices, const cl_device_id* device_list,
    const char* options,
    void(CL_CALLBACK* pfn_notify)(cl_program program, void* user_data),
    void* user_data) {
  static auto* f = Resolve<decltype(clBuildProgram)>("clBuildProgram");
  if (!f) return CL_INVALID_OPERATION;
  return f(program, num_devices, device_list, options, pfn_notify, user_data);
}

CL_API_ENTRY cl_mem CL_API_CALL clCreateBuffer(cl_context context,
                                               cl_mem_flags flags, size_t size,
                                               void* host_ptr,
                                               cl_int* errcode_ret) {
  static auto* f = Resolve<decltype(clCreateBuffer)>("clCreateBuffer");
  if (!f) {
    if (errcode_ret) *errcode_ret = CL_INVALID_OPERATION;
    return nullptr;
  }
  return f(context, flags, size, host_ptr, errcode_ret);
}

CL_API_ENTRY cl_command_queue CL_API_CALL clCreateCommandQueue(
    cl_context context, cl_device_id device,
    cl_command_queue_properties properties, cl_int* errcode_ret) {
  static auto* f =
      Resolve<decltype(clCreateCommandQueue)>("clCreateCommandQueue");
  if (!f) {
    if (errcode_ret) *errcode_ret = CL_INVALID_OPERATION;
    return nullptr;
  }
  return f(context, device, properties, errcode_ret);
}

CL_API_ENTRY cl_context CL_API_CALL clCreateContext(
    const cl_context_properties* properties, cl_uint num_devices,
    const cl_device_id* devices,
    void(CL_CALLBACK* pfn_notify)(const char* errinfo, const void* private_info,
                                  size_t cb, void* user_data),
    void* user_data, cl_int* errcode_ret) {
  static auto* f = Resolve<decltype(clCreateContext)>("clCreateContext");
  if (!f) {
    if (errcode_ret) *errcode_ret = CL_INVALID_OPERATION;
    return nullptr;
  }
  return f(properties, num_devices, devices, pfn_notify, user_data,
           errcode_ret);
}

CL_API_ENTRY cl_kernel CL_API_CALL clCreateKernel(cl_program program,
                                                  const char* kernel_name,
                                                  cl_int* errcode_ret) {
  static auto* f = Resolve<decltype(clCreateKernel)>("clCreateKernel");
  if (!f) {
    if (errcode_ret) *errcode_ret = CL_INVALID_OPERATION;
    return nullptr;
  }
  return f(program, kernel_name, errcode_ret);
}

CL_API_ENTRY cl_program CL_API_CALL clCreateProgramWithBinary(
    cl_context context, cl_uint num_devices, const cl_device_id* device_list,
    const size_t* lengths, const unsigned char** binaries,
    cl_int* binary_status, cl_int* errcode_ret) {
  static auto* f =
      Resolve<decltype(clCreateProgramWithBinary)>("clCreateProgramWithBinary");
  if (!f) {
    if (errcode_ret) *errcode_ret = CL_INVALID_OPERATION;
    return nullptr;
  }
  return f(context, num_devices, device_list, lengths, binaries, binary_status,
           errcode_ret);
}

CL_API_ENTRY cl_program CL_API_CALL clCreateProgramWithSource(
    cl_context context, cl_uint count, const char** strings,
    const size_t* lengths, cl_int* errcode_ret) {
  static auto* f =
      Resolve<decltype(clCreateProgramWithSource)>("clCreateProgramWithSource");
  if (!f) {
    if (errcode_ret) *errcode_ret = CL_INVALID_OPERATION;
    return nullptr;
  }
  return f(context, count, strings, lengths, errcode_ret);
}

CL_API_ENTRY cl_int CL_API_CALL clEnqueueNDRangeKernel(
    cl_command_queue command_queue, cl_kernel kernel, cl_uint work_dim,
    const size_t* global_work_offset, const size_t* global_work_size,
    const size_t* local_work_size, cl_uint num_events_in_wait_list,
    const cl_event* event_wait_list, cl_event* event) {
  static auto* f =
      Resolve<decltype(clEnqueueNDRangeKernel)>("clEnqueueNDRangeKernel");
  if (!f) return CL_INVALID_OPERATION;
  return f(command_queue, kernel, work_dim, global_work_offset,
           global_work_size, local_work_size, num_events_in_wait_list,
           event_wait_list, event);
}

CL_API_ENTRY cl_int CL_API_CALL clEnqueueReadBuffer(
    cl_command_queue command_queue, cl_mem buffer, cl_bool blocking_read,
    size_t offset, size_t size, void* ptr, cl_uint num_events_in_wait_list,
    const cl_event* event_wait_list, cl_event* event) {
  static auto* f =
      Resolve<decltype(clEnqueueReadBuffer)>("clEnqueueReadBuffer");
  if (!f) return CL_INVALID_OPERATION;
  return f(command_queue, buffer, blocking_read, offset, size, ptr,
           num_events_in_wait_list, event_wait_list, event);
}

CL_API_ENTRY cl_int CL_API_CALL
clEnqueueWriteBuffer(cl_command_queue command_queue, cl_mem buffer,
                     cl_bool blocking_write, size_t offset, size_t size,
                     const void* ptr, cl_uint num_events_in_wait_list,
                     const cl_event* event_wait_list, cl_event* event) {
  static auto* f =
      Resolve<decltype(clEnqueueWriteBuffer)>("clEnqueueWriteBuffer");
  if (!f) return CL_INVALID_OPERATION;
  return f(command_queue, buffer, blocking_write, offset, size, ptr,
           num_events_in_wait_list, event_wait_list, event);
}

CL_API_ENTRY cl_int CL_API_CALL clFinish(cl_command_queue command_queue) {
  static auto* f = Resolve<decltype(clFinish)>("clFinish");
  if (!f) return CL_INVALID_OPERATION;
  return f(command_queue);
}

CL_API_ENTRY cl_int CL_API_CALL clGetDeviceIDs(cl_platform_id platform,
                                               cl_device_type device_type,
                                               cl_uint num_entries,
                                               cl_device_id* devices,
                                               cl_uint* num_devices) {
  static auto* f = Resolve<decltype(clGetDeviceIDs)>("clGetDeviceIDs");
  if (!f) return CL_INVALID_OPERATION;
  return f(platform, device_type, num_entries, devices, num_devices);
}

CL_API_ENTRY cl_int CL_API_CALL clGetDeviceInfo(cl_device_id device,
                                                cl_device_info param_name,
                                                size_t param_value_size,
                                                void* param_value,
                                                size_t* param_value_size_ret) {
  static auto* f = Resolve<decltype(clGetDeviceInfo)>("clGetDeviceInfo");
  if (!f) return CL_INVALID_OPERATION;
  return f(device, param_name, param_value_size, param_value,
           param_value_size_ret);
}

CL_API_ENTRY cl_int CL_API_CALL clGetEventProfilingInfo(
    cl_event event, cl_profiling_info param_name, size_t param_value_size,
    void* param_value, size_t* param_value_size_ret) {
  static auto* f =
      Resolve<decltype(clGetEventProfilingInfo)>("clGetEventProfilingInfo");
  if (!f) return CL_INVALID_OPERATION;
  return f(event, param_name, param_value_size, param_value,
           param_value_size_ret);
}

CL_API_ENTRY cl_int CL_API_CALL clGetPlatformIDs(cl_uint num_entries,
                                                 cl_platform_id* platforms,
                                                 cl_uint* num_platforms) {
  static auto* f = Resolve<decltype(clGetPlatformIDs)>("clGetPlatformIDs");
  // No loader, no platform: what the ICD loader says when none is there.
  if (!f) return CL_PLATFORM_NOT_FOUND_KHR;
  return f(num_entries, platforms, num_platforms);
}

CL_API_ENTRY cl_int CL_API_CALL clGetPlatformInfo(
    cl_platform_id platform, cl_platform_info param_name,
    size_t param_value_size, void* param_value, size_t* param_value_size_ret) {
  static auto* f = Resolve<decltype(clGetPlatformInfo)>("clGetPlatformInfo");
  if (!f) return CL_INVALID_OPERATION;
  return f(platform, param_name, param_value_size, param_value,
           param_value_size_ret);
}

CL_API_ENTRY cl_int CL_API_CALL clGetProgramBuildInfo(
    cl_program program, cl_device_id device, cl_program_build_info param_name,
    size_t param_value_size, void* param_value, size_t* param_value_size_ret) {
  static auto* f =
      Resolve<decltype(clGetProgramBuildInfo)>("clGetProgramBuildInfo");
  if (!f) return CL_INVALID_OPERATION;
  return f(program, device, param_name, param_value_size, param_value,
           param_value_size_ret);
}

CL_API_ENTRY cl_int CL_API_CALL clGetProgramInfo(cl_program program,
                                                 cl_program_info param_name,
                                                 size_t param_value_size,
                                                 void* param_value,
                                                 size_t* param_value_size_ret) {
  static auto* f = Resolve<decltype(clGetProgramInfo)>("clGetProgramInfo");
  if (!f) return CL_INVALID_OPERATION;
  return f(program, param_name, param_value_size, param_value,
           param_value_size_ret);
}

CL_API_ENTRY cl_int CL_API_CALL
clReleaseCommandQueue(cl_command_queue command_queue) {
  static auto* f =
      Resolve<decltype(clReleaseCommandQueue)>("clReleaseCommandQueue");
  if (!f) return CL_INVALID_OPERATION;
  return f(command_queue);
}

CL_API_ENTRY cl_int CL_API_CALL clReleaseContext(cl_context context) {
  static auto* f = Resolve<decltype(clReleaseContext)>("clReleaseContext");
  if (!f) return CL_INVALID_OPERATION;
  return f(context);
}

CL_API_ENTRY cl_int CL_API_CALL clReleaseDevice(cl_device_id device) {
  static auto* f = Resolve<decltype(clReleaseDevice)>("clReleaseDevice");
  if (!f) return CL_INVALID_OPERATION;
  return f(device);
}

CL_API_ENTRY cl_int CL_API_CALL clReleaseEvent(cl_event event) {
  static auto* f = Resolve<decltype(clReleaseEvent)>("clReleaseEvent");
  if (!f) return CL_INVALID_OPERATION;
  return f(event);
}

CL_API_ENTRY cl_int CL_API_CALL clReleaseKernel(cl_kernel kernel) {
  static auto* f = Resolve<decltype(clReleaseKernel)>("clReleaseKernel");
  if (!f) return CL_INVALID_OPERATION;
  return f(kernel);
}

CL_API_ENTRY cl_int CL_API_CALL clReleaseMemObject(cl_mem memobj) {
  static auto* f = Resolve<decltype(clReleaseMemObject)>("clReleaseMemObject");
  if (!f) return CL_INVALID_OPERATION;
  return f(memobj);
}

CL_API_ENTRY cl_int CL_API_CALL clReleaseProgram(cl_program program) {
  static auto* f = Resolve<decltype(clReleaseProgram)>("clReleaseProgram");
  if (!f) return CL_INVALID_OPERATION;
  return f(program);
}

CL_API_ENTRY cl_int CL_API_CALL clRetainContext(cl_context context) {
  static auto* f = Resolve<decltype(clRetainContext)>("clRetainContext");
  if (!f) return CL_INVALID_OPERATION;
  return f(context);
}

CL_API_ENTRY cl_int CL_API_CALL clRetainDevice(cl_device_id device) {
  static auto* f = Resolve<decltype(clRetainDevice)>("clRetainDevice");
  if (!f) return CL_INVALID_OPERATION;
  return f(device);
}

CL_API_ENTRY cl_int CL_API_CALL clRetainProgram(cl_program program) {
  static auto* f = Resolve<decltype(clRetainProgram)>("clRetainProgram");
  if (!f) return CL_INVALID_OPERATION;
  return f(program);
}

CL_API_ENTRY cl_int CL_API_CALL clSetKernelArg(cl_kernel kernel,
                                               cl_uint arg_index,
                                               size_t arg_size,
                                               const void* arg_value) {
  static auto* f = Resolve<decltype(clSetKernelArg)>("clSetKernelArg");
  if (!f) return CL_INVALID_OPERATION;
  return f(kernel, arg_index, arg_size, arg_value);
}

}  // extern "C"
