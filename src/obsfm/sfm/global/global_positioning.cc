#include "obsfm/sfm/global/global_positioning.h"

#include <ceres/ceres.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include "obsfm/sfm/estimators/triangulation.h"
#include "obsfm/util/threading.h"
#include "obsfm/util/timer.h"

namespace obsfm {
namespace {

constexpr size_t kMinPriors = 3;

// With the centres seeded by GNSS: the unit ray v against the unit vector
// from the centre to the point, |v - (X - c) / |X - c|| (2 sin of half the
// angle: the angle for small ones, 2 for a point behind the camera).
struct UnitRayCost {
  UnitRayCost(const Eigen::Vector3d& ray, double scale)
      : ray(ray), scale(scale) {}

  template <typename T>
  bool operator()(const T* center, const T* point, T* residual) const {
    T w[3] = {point[0] - center[0], point[1] - center[1], point[2] - center[2]};
    const T norm =
        ceres::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2] + T(1e-12));
    for (int k = 0; k < 3; ++k) {
      residual[k] = T(scale) * (T(ray[k]) - w[k] / norm);
    }
    return true;
  }

  Eigen::Vector3d ray;
  double scale;
};

struct CenterPriorCost {
  CenterPriorCost(const Eigen::Vector3d& prior, const Eigen::Vector3d& sigma)
      : prior(prior), inverse_sigma(sigma.cwiseInverse()) {}

  template <typename T>
  bool operator()(const T* center, T* residual) const {
    for (int k = 0; k < 3; ++k) {
      residual[k] = T(inverse_sigma[k]) * (center[k] - T(prior[k]));
    }
    return true;
  }

  Eigen::Vector3d prior, inverse_sigma;
};

struct Observation {
  size_t image;         // index into the images
  size_t point;         // index into the selected tracks
  Eigen::Vector3d ray;  // unit, world frame
};

std::vector<int32_t> SelectTracks(const Tracks& tracks,
                                  const std::map<int64_t, size_t>& index,
                                  int min_length, int max_per_image) {
  std::vector<int> length(tracks.tracks.size(), 0);
  for (size_t t = 0; t < tracks.tracks.size(); ++t) {
    for (const TrackElement& e : tracks.tracks[t]) {
      length[t] += index.count(e.image_id) ? 1 : 0;
    }
  }
  std::vector<bool> chosen(tracks.tracks.size(), false);
  for (const auto& [id, i] : index) {
    auto it = tracks.feature_track.find(id);
    if (it == tracks.feature_track.end()) continue;
    std::vector<std::pair<int, int32_t>> ranked;
    for (const int32_t t : it->second) {
      if (t >= 0 && length[t] >= min_length) ranked.push_back({length[t], t});
    }
    std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) {
      return a.first != b.first ? a.first > b.first : a.second < b.second;
    });
    ranked.erase(std::unique(ranked.begin(), ranked.end()), ranked.end());
    for (size_t k = 0;
         k < ranked.size() && k < static_cast<size_t>(max_per_image); ++k) {
      chosen[ranked[k].second] = true;
    }
  }
  std::vector<int32_t> selected;
  for (size_t t = 0; t < chosen.size(); ++t) {
    if (chosen[t]) selected.push_back(static_cast<int32_t>(t));
  }
  return selected;
}

double RmsAngleDeg(const std::vector<Observation>& observations,
                   const std::vector<Eigen::Vector3d>& centers,
                   const std::vector<Eigen::Vector3d>& points,
                   double max_angle_deg) {
  double s2 = 0;
  size_t n = 0;
  for (const Observation& o : observations) {
    const Eigen::Vector3d w = points[o.point] - centers[o.image];
    const double c = std::clamp(o.ray.dot(w.normalized()), -1.0, 1.0);
    const double angle = std::acos(c) * 180 / M_PI;
    if (!(angle <= max_angle_deg)) continue;
    s2 += angle * angle;
    ++n;
  }
  return n ? std::sqrt(s2 / n) : 0.0;
}

}  // namespace

void GlobalPositioningOptions::Check() const {
  if (!(ray_sigma_px > 0) || !(loss_scale > 0) || !(prior_loss_scale > 0)) {
    throw std::invalid_argument(
        "global positioning: ray_sigma_px and the loss scales must be > 0");
  }
  if (min_track_length < 2 || max_tracks_per_image < 1 ||
      !(seed_max_error_px > 0) || max_num_iterations < 1) {
    throw std::invalid_argument(
        "global positioning: min_track_length >= 2, max_tracks_per_image >= "
        "1 and max_num_iterations >= 1 needed");
  }
}

namespace {

// The selected tracks cut to the elements one point explains within
// max_error_px from the current poses (a wrong match can join two points'
// tracks, and the longest tracks are the likeliest so joined).
void BuildObservations(const Reconstruction& rec, const Tracks& tracks,
                       const std::vector<int32_t>& candidates,
                       const std::map<int64_t, size_t>& index,
                       double max_error_px, size_t min_length,
                       std::vector<Observation>* observations,
                       std::vector<Eigen::Vector3d>* points) {
  observations->clear();
  points->clear();
  TriangulationOptions robust;
  robust.max_error_px = max_error_px;
  robust.min_angle_deg = 0.5;
  for (const int32_t t : candidates) {
    std::vector<TrackElement> elements;
    for (const TrackElement& e : tracks.tracks[t]) {
      if (index.count(e.image_id)) elements.push_back(e);
    }
    const auto x = TriangulateTrack(rec, elements, robust);
    if (!x || x->inliers.size() < min_length) continue;
    elements = x->inliers;
    const Eigen::Vector3d xyz = x->xyz;
    for (const TrackElement& e : elements) {
      const SfmImage& image = rec.images.at(e.image_id);
      const CameraIntrinsics& k = rec.cameras.at(image.camera_id).intrinsics;
      const Eigen::Vector3d ray =
          image.cam_from_world.rotation.conjugate() *
          k.PixelToRay(image.points2D.at(e.point2D_idx)).normalized();
      observations->push_back({index.at(e.image_id), points->size(), ray});
    }
    points->push_back(xyz);
  }
}

// One solve of the rays and the GNSS priors for centres and points.
int SolvePositions(const GlobalPositioningOptions& options,
                   const Reconstruction& rec, const std::vector<int64_t>& ids,
                   const std::vector<Observation>& observations,
                   std::vector<Eigen::Vector3d>* centers,
                   std::vector<Eigen::Vector3d>* points) {
  ceres::Problem problem;
  auto* ordering = new ceres::ParameterBlockOrdering;
  for (const Observation& o : observations) {
    const SfmImage& image = rec.images.at(ids[o.image]);
    const double weight = rec.cameras.at(image.camera_id).intrinsics.focal_px /
                          options.ray_sigma_px;
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<UnitRayCost, 3, 3, 3>(
            new UnitRayCost(o.ray, weight)),
        new ceres::HuberLoss(options.loss_scale), (*centers)[o.image].data(),
        (*points)[o.point].data());
  }
  for (Eigen::Vector3d& x : *points) {
    if (problem.HasParameterBlock(x.data())) {
      ordering->AddElementToGroup(x.data(), 0);
    }
  }
  for (size_t i = 0; i < ids.size(); ++i) {
    double* c = (*centers)[i].data();
    if (!problem.HasParameterBlock(c)) continue;
    ordering->AddElementToGroup(c, 1);
    const SfmImage& image = rec.images.at(ids[i]);
    if (image.prior_center) {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<CenterPriorCost, 3, 3>(
              new CenterPriorCost(*image.prior_center, image.prior_sigma)),
          new ceres::HuberLoss(options.prior_loss_scale), c);
    }
  }
  ceres::Solver::Options solver;
  // Points eliminated first, as in bundle adjustment.
  solver.linear_solver_ordering.reset(ordering);
  solver.linear_solver_type =
      ids.size() <= 1000 ? ceres::SPARSE_SCHUR : ceres::ITERATIVE_SCHUR;
  solver.preconditioner_type = ceres::SCHUR_JACOBI;
  solver.max_num_iterations = options.max_num_iterations;
  solver.num_threads = ResolveNumThreads(options.num_threads);
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  if (problem.NumResidualBlocks() > 0) ceres::Solve(solver, &problem, &summary);
  return static_cast<int>(summary.iterations.size());
}

}  // namespace

GlobalPositioningSummary EstimateGlobalPositions(
    const GlobalPositioningOptions& options, const Tracks& tracks,
    const std::vector<int64_t>& image_ids, Reconstruction* rec) {
  options.Check();
  Timer timer;
  GlobalPositioningSummary summary;
  std::map<int64_t, size_t> index;
  for (const int64_t id : image_ids) index.emplace(id, index.size());
  const size_t n = index.size();
  summary.images = n;
  std::vector<int64_t> ids(n);
  for (const auto& [id, i] : index) ids[i] = id;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const int64_t id : ids) {
    const auto& prior = rec->images.at(id).prior_center;
    if (!prior) continue;
    mean += *prior;
    ++summary.images_with_prior;
  }
  if (summary.images_with_prior < kMinPriors) {
    throw std::invalid_argument(fmt::format(
        "global positioning: {} of {} images have a GNSS prior ({} needed)",
        summary.images_with_prior, n, kMinPriors));
  }
  mean /= static_cast<double>(summary.images_with_prior);

  // The start: GNSS centres, an image without one at the mean of the
  // others'.
  std::vector<Eigen::Vector3d> centers(n);
  for (size_t i = 0; i < n; ++i) {
    const auto& prior = rec->images.at(ids[i]).prior_center;
    centers[i] = prior ? *prior : mean;
  }
  auto set_poses = [&] {
    for (size_t i = 0; i < n; ++i) {
      Rigid3d& pose = rec->images.at(ids[i]).cam_from_world;
      pose.translation = -(pose.rotation * centers[i]);
    }
  };
  set_poses();
  // The tracks cut from the start (metres off: a wrong match is hundreds
  // of pixels).
  std::vector<Observation> observations;
  std::vector<Eigen::Vector3d> points;
  BuildObservations(*rec, tracks,
                    SelectTracks(tracks, index, options.min_track_length,
                                 options.max_tracks_per_image),
                    index, options.seed_max_error_px,
                    static_cast<size_t>(options.min_track_length),
                    &observations, &points);
  const double max_angle_deg = 30;
  summary.initial_rms_deg =
      RmsAngleDeg(observations, centers, points, max_angle_deg);
  summary.iterations =
      SolvePositions(options, *rec, ids, observations, &centers, &points);
  summary.final_rms_deg =
      RmsAngleDeg(observations, centers, points, max_angle_deg);
  set_poses();
  summary.tracks = points.size();
  summary.observations = observations.size();
  summary.time_s = timer.ElapsedSeconds();
  return summary;
}

std::vector<int32_t> SelectLongTracks(const Tracks& tracks,
                                      const std::vector<int64_t>& image_ids,
                                      int min_length, int max_per_image) {
  std::map<int64_t, size_t> index;
  for (const int64_t id : image_ids) index.emplace(id, index.size());
  return SelectTracks(tracks, index, min_length, max_per_image);
}

}  // namespace obsfm
