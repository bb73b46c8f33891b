// Pose differences of two COLMAP text models over their common images,
// after the similarity that best aligns the second's camera centres to the
// first's (e.g. obsfm's model against COLMAP's on the same database):
//   obsfm_compare_models MODEL_A MODEL_B
#include <fmt/format.h>

#include "obsfm/io/colmap_model.h"
#include "obsfm/sfm/model_comparison.h"

int main(int argc, char** argv) {
  using namespace obsfm;
  if (argc != 3) {
    fmt::print(stderr, "usage: {} MODEL_A MODEL_B\n", argv[0]);
    return 2;
  }
  try {
    const Reconstruction a = ReadColmapTextModel(argv[1]);
    const Reconstruction b = ReadColmapTextModel(argv[2]);
    const PoseComparison c = ComparePoses(PoseSamplesOf(a), PoseSamplesOf(b));
    fmt::print(
        "{} common images ({} in A, {} in B); after the similarity: centre "
        "RMSE {:.4f} (max {:.4f}) in A's units, extent {:.2f}; rotation RMSE "
        "{:.4f} deg\n",
        c.common_images, a.images.size(), b.images.size(), c.position_rmse,
        c.position_max, c.reference_extent, c.rotation_rmse_deg);
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
  return 0;
}
