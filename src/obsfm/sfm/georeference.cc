#include "obsfm/sfm/georeference.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace obsfm {

Sim3d EstimateSim3(const std::vector<Eigen::Vector3d>& src,
                   const std::vector<Eigen::Vector3d>& dst) {
  if (src.size() != dst.size() || src.size() < 3) {
    throw std::invalid_argument("EstimateSim3 needs >= 3 point pairs");
  }
  Eigen::Matrix3Xd a(3, src.size()), b(3, dst.size());
  for (size_t i = 0; i < src.size(); ++i) {
    a.col(i) = src[i];
    b.col(i) = dst[i];
  }
  const Eigen::Matrix4d t = Eigen::umeyama(a, b, true);
  Sim3d sim;
  const Eigen::Matrix3d sr = t.topLeftCorner<3, 3>();
  sim.scale = std::cbrt(sr.determinant());
  sim.rotation = Eigen::Quaterniond(sr / sim.scale).normalized();
  sim.translation = t.topRightCorner<3, 1>();
  return sim;
}

void GeoreferenceOptions::Check() const {
  if (!(max_error_m >= 0) || ransac_trials < 1 || min_inliers < 3) {
    throw std::invalid_argument(
        "georeference max_error_m must be >= 0, ransac_trials >= 1 and "
        "min_inliers >= 3 (a similarity needs three centres)");
  }
}

namespace {

// A centre further than this from its prior is an outlier of the fit.
double MaxPriorError(const GeoreferenceOptions& options,
                     const SfmImage& image) {
  return options.max_error_m > 0 ? options.max_error_m
                                 : 3.0 * image.prior_sigma.norm();
}

void SortFurthestFirst(std::vector<std::pair<std::string, double>>* outliers) {
  std::sort(outliers->begin(), outliers->end(),
            [](const auto& a, const auto& b) { return a.second > b.second; });
}

}  // namespace

GeoreferenceResult FitToPriors(const GeoreferenceOptions& options,
                               const Reconstruction& rec) {
  GeoreferenceResult r;
  double s2 = 0;
  for (const int64_t id : rec.RegisteredImageIds()) {
    const SfmImage& image = rec.images.at(id);
    if (!image.prior_center) continue;
    ++r.images_with_priors;
    const double error = (image.Center() - *image.prior_center).norm();
    if (error > MaxPriorError(options, image)) {
      r.outliers.push_back({image.name, error});
      continue;
    }
    ++r.inliers;
    s2 += error * error;
  }
  r.ok = r.inliers >= static_cast<size_t>(std::max(3, options.min_inliers));
  r.rmse_m = r.inliers ? std::sqrt(s2 / r.inliers) : 0;
  SortFurthestFirst(&r.outliers);
  return r;
}

GeoreferenceResult GeoreferenceToPriors(const GeoreferenceOptions& options,
                                        Reconstruction* rec) {
  options.Check();
  GeoreferenceResult result;
  std::vector<Eigen::Vector3d> centers, priors;
  std::vector<double> max_error;
  std::vector<std::string> names;
  for (const int64_t id : rec->RegisteredImageIds()) {
    const SfmImage& image = rec->images.at(id);
    if (!image.prior_center) continue;
    names.push_back(image.name);
    centers.push_back(image.Center());
    priors.push_back(*image.prior_center);
    max_error.push_back(MaxPriorError(options, image));
  }
  result.images_with_priors = centers.size();
  const size_t n = centers.size();
  if (n < static_cast<size_t>(std::max(3, options.min_inliers))) return result;
  auto inliers_of = [&](const Sim3d& sim) {
    std::vector<size_t> in;
    for (size_t i = 0; i < n; ++i) {
      if ((sim * centers[i] - priors[i]).norm() <= max_error[i]) {
        in.push_back(i);
      }
    }
    return in;
  };
  std::mt19937 rng(options.seed);
  std::uniform_int_distribution<size_t> pick(0, n - 1);
  std::vector<size_t> best;
  for (int trial = 0; trial < options.ransac_trials; ++trial) {
    const size_t i = pick(rng), j = pick(rng), k = pick(rng);
    if (i == j || j == k || i == k) continue;
    const Eigen::Vector3d u = centers[j] - centers[i];
    const Eigen::Vector3d v = centers[k] - centers[i];
    if (u.cross(v).norm() < 1e-9 * u.squaredNorm()) continue;  // collinear
    const Sim3d sim = EstimateSim3({centers[i], centers[j], centers[k]},
                                   {priors[i], priors[j], priors[k]});
    std::vector<size_t> in = inliers_of(sim);
    if (in.size() > best.size()) best = std::move(in);
    if (best.size() == n) break;
  }
  if (best.size() < static_cast<size_t>(std::max(3, options.min_inliers))) {
    return result;
  }
  // Refit on the inliers until the set is stable.
  Sim3d sim;
  for (int round = 0; round < 5; ++round) {
    std::vector<Eigen::Vector3d> a, b;
    for (const size_t i : best) {
      a.push_back(centers[i]);
      b.push_back(priors[i]);
    }
    sim = EstimateSim3(a, b);
    std::vector<size_t> in = inliers_of(sim);
    if (in == best || in.size() < 3) break;
    best = std::move(in);
  }
  double sum2 = 0;
  for (const size_t i : best)
    sum2 += (sim * centers[i] - priors[i]).squaredNorm();
  result.ok = true;
  result.world_from_model = sim;
  result.inliers = best.size();
  result.rmse_m = std::sqrt(sum2 / best.size());
  std::vector<bool> inlier(n, false);
  for (const size_t i : best) inlier[i] = true;
  for (size_t i = 0; i < n; ++i) {
    if (!inlier[i]) {
      result.outliers.push_back(
          {names[i], (sim * centers[i] - priors[i]).norm()});
    }
  }
  SortFurthestFirst(&result.outliers);
  rec->Transform(sim);
  return result;
}

}  // namespace obsfm
