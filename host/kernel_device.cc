#include "host/kernel_device.h"

#include <algorithm>

#include "obsfm_kernel.h"  // OBSFM_GROUP_SIZE

namespace obsfm::gpu {

const char* KernelName(Kernel kernel) {
  static constexpr const char* kNames[kNumKernels] = {
      "sift_ingest",     "sift_crop",     "sift_blur",       "sift_dog",
      "sift_extrema",    "sift_refine",   "sift_gradient",   "sift_orientation",
      "sift_descriptor", "sift_finish",   "sift_downsample", "compact_count",
      "compact_scan",    "compact_write", "sift_probe",      "match_scan"};
  return kNames[static_cast<int>(kernel)];
}

GroupGrid GroupsFor(size_t items) {
  const size_t groups =
      std::max<size_t>(1, (items + OBSFM_GROUP_SIZE - 1) / OBSFM_GROUP_SIZE);
  GroupGrid grid;
  grid.x = static_cast<uint32_t>(std::min<size_t>(groups, 65535));
  grid.y = static_cast<uint32_t>((groups + grid.x - 1) / grid.x);
  return grid;
}

}  // namespace obsfm::gpu
