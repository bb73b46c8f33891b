#include "obsfm/sfm/georeferencing/georeference.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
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

PointSpread SpreadOf(const std::vector<Eigen::Vector3d>& points) {
  PointSpread s;
  if (points.empty()) return s;
  for (const Eigen::Vector3d& p : points) s.centroid += p;
  s.centroid /= static_cast<double>(points.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : points) {
    scatter += (p - s.centroid) * (p - s.centroid).transpose();
  }
  scatter /= static_cast<double>(points.size());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(scatter);
  for (int k = 0; k < 3; ++k) {
    s.rms[k] = std::sqrt(std::max(0.0, eigen.eigenvalues()[2 - k]));
  }
  s.axis = eigen.eigenvectors().col(2);
  return s;
}

PriorSpread PriorSpreadOf(const std::vector<const SfmImage*>& images) {
  PriorSpread p;
  std::vector<Eigen::Vector3d> centers;
  double sigma2 = 0;
  for (const SfmImage* image : images) {
    if (!image->prior_center) continue;
    centers.push_back(*image->prior_center);
    sigma2 += image->prior_sigma.squaredNorm() / 3;
  }
  p.images = centers.size();
  p.spread = SpreadOf(centers);
  p.sigma_m = p.images ? std::sqrt(sigma2 / p.images) : 0;
  if (centers.empty()) return p;
  Eigen::Vector3d median;
  for (int k = 0; k < 3; ++k) {
    std::vector<double> values;
    for (const Eigen::Vector3d& c : centers) values.push_back(c[k]);
    std::nth_element(values.begin(), values.begin() + values.size() / 2,
                     values.end());
    median[k] = values[values.size() / 2];
  }
  std::vector<double> distances;
  for (const Eigen::Vector3d& c : centers) {
    distances.push_back((c - median).norm());
  }
  std::nth_element(distances.begin(), distances.begin() + distances.size() / 2,
                   distances.end());
  p.median_distance_m = distances[distances.size() / 2];
  return p;
}

std::string WhyPriorsFixNoScale(const std::vector<const SfmImage*>& images,
                                double min_spread_sigmas) {
  const PriorSpread p = PriorSpreadOf(images);
  if (p.images < 3) {
    return fmt::format("{} GNSS priors (3 needed)", p.images);
  }
  if (p.median_distance_m >= min_spread_sigmas * p.sigma_m) return "";
  return fmt::format(
      "the GNSS priors of the {} images lie {:.2f} m (the median) from their "
      "median, under {:g} x their sigma ({:.2f} m): they fix no scale",
      p.images, p.median_distance_m, min_spread_sigmas, p.sigma_m);
}

namespace {

// The angle about `axis` of the turn T closest to the rotation `c`
// (maximising trace(c^T T), T = cos I + (1 - cos) a a^T + sin [a]x).
double BestTwist(const Eigen::Matrix3d& c, const Eigen::Vector3d& a) {
  const double along_sin = a.x() * (c(2, 1) - c(1, 2)) +
                           a.y() * (c(0, 2) - c(2, 0)) +
                           a.z() * (c(1, 0) - c(0, 1));
  const double along_cos = c.trace() - a.dot(c * a);
  return std::atan2(along_sin, along_cos);
}

// The median of angles (radians), unwrapped around their circular mean.
double MedianAngle(std::vector<double> angles) {
  double sx = 0, sy = 0;
  for (const double t : angles) {
    sx += std::cos(t);
    sy += std::sin(t);
  }
  const double mean = std::atan2(sy, sx);
  for (double& t : angles) t = mean + std::remainder(t - mean, 2 * M_PI);
  std::nth_element(angles.begin(), angles.begin() + angles.size() / 2,
                   angles.end());
  return angles[angles.size() / 2];
}

// The angle about `axis` that turns the cameras' mean viewing direction
// (after `target_from_model`) closest to down (-z); 0 when it runs along
// the axis.
double TwistTowardsDown(const Eigen::Quaterniond& target_from_model,
                        const Eigen::Vector3d& axis,
                        const std::vector<Eigen::Quaterniond>& cam_from_model) {
  Eigen::Vector3d view = Eigen::Vector3d::Zero();
  for (const Eigen::Quaterniond& q : cam_from_model) {
    view += q.conjugate() * Eigen::Vector3d::UnitZ();
  }
  view = target_from_model * view;
  const Eigen::Vector3d down(0, 0, -1);
  const Eigen::Vector3d v = view - view.dot(axis) * axis;
  const Eigen::Vector3d g = down - down.dot(axis) * axis;
  if (v.norm() < 1e-6 * view.norm() || g.norm() < 1e-6) return 0;
  return std::atan2(axis.dot(v.cross(g)), v.dot(g));
}

}  // namespace

Sim3d TurnAboutLine(const Eigen::Vector3d& axis, double angle,
                    const Eigen::Vector3d& pivot) {
  Sim3d turn;
  turn.rotation = Eigen::AngleAxisd(angle, axis);
  turn.translation = pivot - turn.rotation * pivot;
  return turn;
}

double TwistTowardsRotations(
    const Eigen::Quaterniond& target_from_model, const Eigen::Vector3d& axis,
    const std::vector<Eigen::Quaterniond>& cam_from_model,
    const std::vector<Eigen::Quaterniond>& cam_from_target) {
  if (cam_from_model.empty() ||
      cam_from_model.size() != cam_from_target.size()) {
    throw std::invalid_argument(
        "TwistTowardsRotations needs one target rotation per camera");
  }
  std::vector<double> angles;
  for (size_t i = 0; i < cam_from_model.size(); ++i) {
    // The turn wanted after the similarity: target_from_model as this
    // camera gives it, times the similarity's inverse.
    const Eigen::Quaterniond wanted = cam_from_target[i].conjugate() *
                                      cam_from_model[i] *
                                      target_from_model.conjugate();
    angles.push_back(BestTwist(wanted.toRotationMatrix(), axis));
  }
  return MedianAngle(std::move(angles));
}

void GeoreferenceOptions::Check() const {
  if (!(max_error_m >= 0) || ransac_trials < 1 || min_inliers < 3) {
    throw std::invalid_argument(
        "georeference max_error_m must be >= 0, ransac_trials >= 1 and "
        "min_inliers >= 3 (a similarity needs three centres)");
  }
  if (!(min_spread_sigmas >= 0) || !(min_cross_spread_sigmas >= 0)) {
    throw std::invalid_argument(
        "georeference min_spread_sigmas and min_cross_spread_sigmas must be "
        ">= 0");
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

void ResolveRollAboutPriorLine(const GeoreferenceOptions& options,
                               Reconstruction* rec,
                               GeoreferenceResult* result) {
  // The images within their inlier bound: a wrong GNSS position off the
  // line must not hide it.
  std::vector<const SfmImage*> near;
  std::vector<Eigen::Vector3d> centers;
  std::vector<Eigen::Quaterniond> model, prior;
  for (const int64_t id : rec->RegisteredImageIds()) {
    const SfmImage& image = rec->images.at(id);
    if (!image.prior_center || (image.Center() - *image.prior_center).norm() >
                                   MaxPriorError(options, image)) {
      continue;
    }
    near.push_back(&image);
    centers.push_back(image.Center());
    if (image.prior_rotation) {
      model.push_back(image.cam_from_world.rotation);
      prior.push_back(*image.prior_rotation);
    }
  }
  const PriorSpread p = PriorSpreadOf(near);
  if (p.images < 3 ||
      !(p.spread.rms[1] < options.min_cross_spread_sigmas * p.sigma_m)) {
    return;
  }
  const Eigen::Vector3d& axis = p.spread.axis;
  const Eigen::Quaterniond same = Eigen::Quaterniond::Identity();
  double angle = 0;
  if (model.size() >= 3) {
    angle = TwistTowardsRotations(same, axis, model, prior);
    result->roll_from = fmt::format("attitude priors ({})", model.size());
  } else {
    for (const SfmImage* image : near) {
      model.push_back(image->cam_from_world.rotation);
    }
    angle = TwistTowardsDown(same, axis, model);
    result->roll_from = "cameras looking down";
  }
  rec->Transform(TurnAboutLine(axis, angle, SpreadOf(centers).centroid));
  result->roll_deg = angle * 180 / M_PI;
}

GeoreferenceResult GeoreferenceToPriors(const GeoreferenceOptions& options,
                                        Reconstruction* rec) {
  options.Check();
  GeoreferenceResult result;
  std::vector<Eigen::Vector3d> centers, priors;
  std::vector<double> max_error;
  std::vector<std::string> names;
  std::vector<const SfmImage*> images;
  for (const int64_t id : rec->RegisteredImageIds()) {
    const SfmImage& image = rec->images.at(id);
    if (!image.prior_center) continue;
    names.push_back(image.name);
    images.push_back(&image);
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
    // Priors at one spot give scale 0, and Umeyama's rotation NaN.
    if (!(sim.scale > 0) || !std::isfinite(sim.scale)) continue;
    std::vector<size_t> in = inliers_of(sim);
    if (in.size() > best.size()) best = std::move(in);
    if (best.size() == n) break;
  }
  if (best.size() < static_cast<size_t>(std::max(3, options.min_inliers))) {
    result.failure = WhyPriorsFixNoScale(images, options.min_spread_sigmas);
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
  std::vector<const SfmImage*> inlying;
  for (const size_t i : best) inlying.push_back(images[i]);
  result.failure = WhyPriorsFixNoScale(inlying, options.min_spread_sigmas);
  if (!result.failure.empty()) return result;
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
  ResolveRollAboutPriorLine(options, rec, &result);
  return result;
}

}  // namespace obsfm
