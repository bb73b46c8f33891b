// Pose differences of two COLMAP text models over their common images,
// after the similarity that best aligns the second's camera centres to the
// first's (e.g. obsfm's model against COLMAP's on the same database):
//   obsfm_compare_models MODEL_A MODEL_B
#include <fmt/format.h>

#include <Eigen/Geometry>
#include <map>

#include "obsfm/sfm/colmap_model.h"
#include "obsfm/sfm/georeference.h"

int main(int argc, char** argv) {
  using namespace obsfm;
  if (argc != 3) {
    fmt::print(stderr, "usage: {} MODEL_A MODEL_B\n", argv[0]);
    return 2;
  }
  try {
    const Reconstruction a = ReadColmapTextModel(argv[1]);
    const Reconstruction b = ReadColmapTextModel(argv[2]);
    std::map<std::string, const SfmImage*> by_name;
    for (const auto& [id, image] : b.images) by_name[image.name] = &image;
    std::vector<const SfmImage*> ia, ib;
    for (const auto& [id, image] : a.images) {
      auto it = by_name.find(image.name);
      if (it != by_name.end()) {
        ia.push_back(&image);
        ib.push_back(it->second);
      }
    }
    if (ia.size() < 3) {
      fmt::print(stderr, "error: fewer than 3 common images\n");
      return 1;
    }
    std::vector<Eigen::Vector3d> ca, cb;
    for (size_t i = 0; i < ia.size(); ++i) {
      ca.push_back(ia[i]->Center());
      cb.push_back(ib[i]->Center());
    }
    const Sim3d sim = EstimateSim3(cb, ca);
    double c2 = 0, r2 = 0, cmax = 0;
    Eigen::Vector3d lo = ca[0], hi = ca[0];
    for (size_t i = 0; i < ia.size(); ++i) {
      const double d = (sim * cb[i] - ca[i]).norm();
      c2 += d * d;
      cmax = std::max(cmax, d);
      lo = lo.cwiseMin(ca[i]);
      hi = hi.cwiseMax(ca[i]);
      const Eigen::Quaterniond rb =
          ib[i]->cam_from_world.rotation * sim.rotation.conjugate();
      const double angle =
          Eigen::AngleAxisd(ia[i]->cam_from_world.rotation * rb.conjugate())
              .angle();
      r2 += std::pow(angle * 180 / M_PI, 2);
    }
    fmt::print(
        "{} common images ({} in A, {} in B); after the similarity: centre "
        "RMSE {:.4f} (max {:.4f}) in A's units, extent {:.2f}; rotation RMSE "
        "{:.4f} deg\n",
        ia.size(), a.images.size(), b.images.size(), std::sqrt(c2 / ia.size()),
        cmax, (hi - lo).maxCoeff(), std::sqrt(r2 / ia.size()));
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
  return 0;
}
