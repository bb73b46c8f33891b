#include "obsfm/sfm/triangulation.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace obsfm {

void TriangulationOptions::Check() const {
  if (!(max_error_px > 0) || !(min_angle_deg >= 0) || !(min_angle_deg < 90)) {
    throw std::invalid_argument(
        "triangulation max_error_px must be > 0 and min_angle_deg in [0, 90)");
  }
  if (max_pair_samples < 1) {
    throw std::invalid_argument("triangulation max_pair_samples must be >= 1");
  }
}

std::optional<Eigen::Vector3d> TriangulateDlt(
    const std::vector<Rigid3d>& poses,
    const std::vector<Eigen::Vector2d>& points) {
  if (poses.size() < 2 || poses.size() != points.size()) return std::nullopt;
  Eigen::MatrixXd a(2 * poses.size(), 4);
  for (size_t i = 0; i < poses.size(); ++i) {
    Eigen::Matrix<double, 3, 4> p;
    p.leftCols<3>() = poses[i].rotation.toRotationMatrix();
    p.col(3) = poses[i].translation;
    a.row(2 * i) = points[i].x() * p.row(2) - p.row(0);
    a.row(2 * i + 1) = points[i].y() * p.row(2) - p.row(1);
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
  const Eigen::Vector4d x = svd.matrixV().col(3);
  if (std::abs(x[3]) < 1e-14) return std::nullopt;
  return Eigen::Vector3d(x.head<3>() / x[3]);
}

double TriangulationAngleDeg(const Eigen::Vector3d& x,
                             const Eigen::Vector3d& c1,
                             const Eigen::Vector3d& c2) {
  const double cosine = (x - c1).normalized().dot((x - c2).normalized());
  return std::acos(std::clamp(cosine, -1.0, 1.0)) * 180.0 / M_PI;
}

std::optional<TriangulatedTrack> TriangulateTrack(
    const Reconstruction& rec, const std::vector<TrackElement>& elements,
    const TriangulationOptions& options) {
  const size_t n = elements.size();
  if (n < 2) return std::nullopt;
  std::vector<Rigid3d> poses(n);
  std::vector<Eigen::Vector2d> rays(n);
  std::vector<Eigen::Vector3d> centers(n);
  for (size_t i = 0; i < n; ++i) {
    const SfmImage& image = rec.images.at(elements[i].image_id);
    poses[i] = image.cam_from_world;
    centers[i] = image.Center();
    rays[i] =
        rec.cameras.at(image.camera_id)
            .intrinsics.PixelToRay(image.points2D[elements[i].point2D_idx])
            .head<2>();
  }
  auto inliers_of = [&](const Eigen::Vector3d& x) {
    std::vector<size_t> kept;
    for (size_t i = 0; i < n; ++i) {
      if (rec.ReprojectionError(x, elements[i]) <= options.max_error_px) {
        kept.push_back(i);
      }
    }
    return kept;
  };
  auto max_angle = [&](const Eigen::Vector3d& x,
                       const std::vector<size_t>& kept) {
    double best = 0;
    for (size_t a = 0; a < kept.size(); ++a) {
      for (size_t b = a + 1; b < kept.size(); ++b) {
        best = std::max(
            best, TriangulationAngleDeg(x, centers[kept[a]], centers[kept[b]]));
      }
    }
    return best;
  };
  // Hypotheses from view pairs, widest baselines first.
  std::vector<std::pair<double, std::pair<size_t, size_t>>> candidates;
  for (size_t a = 0; a < n; ++a) {
    for (size_t b = a + 1; b < n; ++b) {
      candidates.push_back({-(centers[a] - centers[b]).norm(), {a, b}});
    }
  }
  std::sort(candidates.begin(), candidates.end());
  if (candidates.size() > static_cast<size_t>(options.max_pair_samples)) {
    candidates.resize(options.max_pair_samples);
  }
  std::vector<size_t> best;
  for (const auto& [key, ab] : candidates) {
    const auto x = TriangulateDlt({poses[ab.first], poses[ab.second]},
                                  {rays[ab.first], rays[ab.second]});
    if (!x) continue;
    if (TriangulationAngleDeg(*x, centers[ab.first], centers[ab.second]) <
        options.min_angle_deg) {
      continue;
    }
    std::vector<size_t> kept = inliers_of(*x);
    if (kept.size() > best.size()) best = std::move(kept);
    if (best.size() == n) break;
  }
  if (best.size() < 2) return std::nullopt;
  // Refit on the inliers, then keep the rays that still agree.
  std::vector<Rigid3d> p;
  std::vector<Eigen::Vector2d> r;
  for (const size_t i : best) {
    p.push_back(poses[i]);
    r.push_back(rays[i]);
  }
  const auto x = TriangulateDlt(p, r);
  if (!x) return std::nullopt;
  const std::vector<size_t> kept = inliers_of(*x);
  if (kept.size() < 2 || max_angle(*x, kept) < options.min_angle_deg) {
    return std::nullopt;
  }
  TriangulatedTrack out;
  out.xyz = *x;
  for (const size_t i : kept) out.inliers.push_back(elements[i]);
  return out;
}

int64_t TriangulateOrExtendTrack(Reconstruction* rec,
                                 const std::vector<TrackElement>& track,
                                 int64_t point_id, double max_error_px,
                                 size_t min_track_length,
                                 const TriangulationOptions& options) {
  if (track.size() < min_track_length) return -1;
  std::vector<TrackElement> free;
  for (const TrackElement& e : track) {
    const SfmImage& image = rec->images.at(e.image_id);
    if (image.registered && image.point3D_ids[e.point2D_idx] < 0) {
      free.push_back(e);
    }
  }
  if (free.empty()) return -1;
  if (point_id >= 0) {
    for (const TrackElement& e : free) {
      if (rec->ReprojectionError(rec->point(point_id).xyz, e) <= max_error_px) {
        rec->AddObservation(point_id, e);
      }
    }
    return -1;
  }
  if (free.size() < 2) return -1;
  const auto x = TriangulateTrack(*rec, free, options);
  if (!x) return -1;
  return rec->AddPoint(x->xyz, x->inliers);
}

}  // namespace obsfm
