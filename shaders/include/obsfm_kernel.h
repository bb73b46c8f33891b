// Kernel signatures in both dialects (obsfm_dialect.h): a kernel is written
// once, as
//   #define my_kernel_BUFFERS(B) B(0, R, float, src) B(1, W, float, dst)
//   #if defined(OBSFM_OPENCL) || defined(OBSFM_ONLY_my_kernel)
//   (one kernel a GLSL compile, -DOBSFM_ONLY_<name>; all in OpenCL)
//   OBSFM_KERNEL(my_kernel) { body using src[i], dst[i], p.field }
//   #endif
// with its parameters `my_kernel_PARAMS` (scalar fields, sift_params.h)
// becoming a push-constant block in GLSL and a struct argument in OpenCL.
// 1D work: OBSFM_ITEM is the work-item index over a 2D grid of groups (the
// host splits large counts, as dispatch sizes are limited to 65535).
#ifndef OBSFM_KERNEL_H_
#define OBSFM_KERNEL_H_

#include "obsfm_dialect.h"

#define OBSFM_GROUP_SIZE 256

#if defined(OBSFM_GLSL)
#define OBSFM_ACCESS_R readonly
#define OBSFM_ACCESS_W writeonly
#define OBSFM_ACCESS_RW
#define OBSFM_BUFFER(b, access, type, name)                              \
  layout(std430, binding = b) OBSFM_ACCESS_##access buffer ObsfmBuf##b { \
    type name[];                                                         \
  };
#define OBSFM_KERNEL(name)                           \
  name##_BUFFERS(OBSFM_BUFFER) layout(push_constant) \
      uniform ObsfmParams{name##_PARAMS} p;          \
  layout(local_size_x = OBSFM_GROUP_SIZE) in;        \
  void main()
#define OBSFM_ITEM                                                 \
  int((gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x) * \
          uint(OBSFM_GROUP_SIZE) +                                 \
      gl_LocalInvocationID.x)
#define OBSFM_LOCAL_ID int(gl_LocalInvocationID.x)
#define OBSFM_GROUP_ID \
  int(gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x)
#define OBSFM_BARRIER() barrier()
#define OBSFM_SHARED_GLSL(decl) shared decl;
#define OBSFM_SHARED_CL(decl)
#elif defined(OBSFM_OPENCL)
#define OBSFM_ACCESS_R const
#define OBSFM_ACCESS_W
#define OBSFM_ACCESS_RW
#define OBSFM_BUFFER(b, access, type, name) \
  __global OBSFM_ACCESS_##access type *restrict name,
#define OBSFM_KERNEL(name)                                                    \
  typedef struct {                                                            \
    name##_PARAMS                                                             \
  } name##_params;                                                            \
  __kernel __attribute__((reqd_work_group_size(OBSFM_GROUP_SIZE, 1, 1))) void \
  name(name##_BUFFERS(OBSFM_BUFFER) const name##_params p)
#define OBSFM_ITEM                                                 \
  ((int)((get_group_id(1) * get_num_groups(0) + get_group_id(0)) * \
             OBSFM_GROUP_SIZE +                                    \
         get_local_id(0)))
#define OBSFM_LOCAL_ID ((int)get_local_id(0))
#define OBSFM_GROUP_ID \
  ((int)(get_group_id(1) * get_num_groups(0) + get_group_id(0)))
#define OBSFM_BARRIER() barrier(CLK_LOCAL_MEM_FENCE)
#define OBSFM_SHARED_GLSL(decl)
#define OBSFM_SHARED_CL(decl) __local decl;
#endif

#endif  // OBSFM_KERNEL_H_
