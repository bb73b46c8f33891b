#include "obsfm/sfm/estimators/triangulation.h"

#include <Eigen/SVD>
#include <algorithm>
#include <array>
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

namespace {

using Matrix34d = Eigen::Matrix<double, 3, 4>;

Matrix34d ProjectionOf(const Rigid3d& cam_from_world) {
  Matrix34d p;
  p.leftCols<3>() = cam_from_world.rotation.toRotationMatrix();
  p.col(3) = cam_from_world.translation;
  return p;
}

// The two rows one view adds to the DLT system A X = 0, from `row` on.
template <typename Matrix>
void SetDltRows(const Matrix34d& p, const Eigen::Vector2d& ray,
                Eigen::Index row, Matrix* a) {
  a->row(row) = ray.x() * p.row(2) - p.row(0);
  a->row(row + 1) = ray.y() * p.row(2) - p.row(1);
}

// The point of A's smallest singular vector; none at infinity. Fixed-size
// for two views: no heap allocation per hypothesis.
template <typename Matrix>
std::optional<Eigen::Vector3d> DltPoint(const Matrix& a) {
  const Eigen::JacobiSVD<Matrix> svd(a, Eigen::ComputeFullV);
  const Eigen::Vector4d x = svd.matrixV().col(3);
  if (std::abs(x[3]) < 1e-14) return std::nullopt;
  return Eigen::Vector3d(x.head<3>() / x[3]);
}

}  // namespace

std::optional<Eigen::Vector3d> TriangulateDlt(
    const std::vector<Rigid3d>& poses,
    const std::vector<Eigen::Vector2d>& points) {
  if (poses.size() < 2 || poses.size() != points.size()) return std::nullopt;
  Eigen::Matrix<double, Eigen::Dynamic, 4> a(2 * poses.size(), 4);
  for (size_t i = 0; i < poses.size(); ++i) {
    SetDltRows(ProjectionOf(poses[i]), points[i], 2 * i, &a);
  }
  return DltPoint(a);
}

double TriangulationAngleDeg(const Eigen::Vector3d& x,
                             const Eigen::Vector3d& c1,
                             const Eigen::Vector3d& c2) {
  const double cosine = (x - c1).normalized().dot((x - c2).normalized());
  return std::acos(std::clamp(cosine, -1.0, 1.0)) * 180.0 / M_PI;
}

namespace {

// One element of a track with what triangulating it needs, looked up once:
// the reconstruction's maps cost more than the arithmetic.
struct View {
  Matrix34d projection;  // cam_from_world
  Eigen::Vector3d center;
  Eigen::Vector2d ray;  // undistorted, normalised
  Eigen::Vector2d pixel;
  const CameraIntrinsics* intrinsics;
};

std::vector<View> ViewsOf(const Reconstruction& rec,
                          const std::vector<TrackElement>& elements) {
  std::vector<View> views(elements.size());
  for (size_t i = 0; i < elements.size(); ++i) {
    const SfmImage& image = rec.images.at(elements[i].image_id);
    View& v = views[i];
    v.pixel = image.points2D.at(elements[i].point2D_idx);
    // A rolling-shutter image's ray leaves from its pose when the row was
    // read.
    const Rigid3d pose = rec.CamFromWorldAtRow(image, v.pixel.y());
    v.projection = ProjectionOf(pose);
    v.center = -(pose.rotation.conjugate() * pose.translation);
    v.intrinsics = &rec.cameras.at(image.camera_id).intrinsics;
    v.ray = v.intrinsics->PixelToRay(v.pixel).head<2>();
  }
  return views;
}

// As Reconstruction::ReprojectionError, on a looked-up view.
double ReprojectionError(const View& v, const Eigen::Vector3d& xyz) {
  return v.intrinsics->PixelError(v.projection * xyz.homogeneous(), v.pixel);
}

// The DLT point of the views `ids` (two: a hypothesis; more: the refit).
template <int Rows, typename Ids>
std::optional<Eigen::Vector3d> DltPointOf(const std::vector<View>& views,
                                          const Ids& ids) {
  Eigen::Matrix<double, Rows, 4> a(2 * ids.size(), 4);
  for (size_t k = 0; k < ids.size(); ++k) {
    SetDltRows(views[ids[k]].projection, views[ids[k]].ray, 2 * k, &a);
  }
  return DltPoint(a);
}

// The view pairs tried as hypotheses: the max_pairs widest baselines,
// widest first. A partial sort: a track of 100 views has 4950 pairs, and
// sorting them all was a tenth of the global mapper's time.
std::vector<std::pair<size_t, size_t>> WidestPairs(
    const std::vector<View>& views, size_t max_pairs) {
  std::vector<std::pair<double, std::pair<size_t, size_t>>> candidates;
  const size_t n = views.size();
  candidates.reserve(n * (n - 1) / 2);
  for (size_t a = 0; a < n; ++a) {
    for (size_t b = a + 1; b < n; ++b) {
      candidates.push_back(
          {-(views[a].center - views[b].center).squaredNorm(), {a, b}});
    }
  }
  const size_t k = std::min(max_pairs, candidates.size());
  std::partial_sort(candidates.begin(), candidates.begin() + k,
                    candidates.end());
  std::vector<std::pair<size_t, size_t>> pairs(k);
  for (size_t i = 0; i < k; ++i) pairs[i] = candidates[i].second;
  return pairs;
}

}  // namespace

std::optional<TriangulatedTrack> TriangulateTrack(
    const Reconstruction& rec, const std::vector<TrackElement>& elements,
    const TriangulationOptions& options) {
  const size_t n = elements.size();
  if (n < 2) return std::nullopt;
  const std::vector<View> views = ViewsOf(rec, elements);
  auto inliers_of = [&](const Eigen::Vector3d& x) {
    std::vector<size_t> kept;
    for (size_t i = 0; i < n; ++i) {
      if (ReprojectionError(views[i], x) <= options.max_error_px) {
        kept.push_back(i);
      }
    }
    return kept;
  };
  std::vector<size_t> best;
  for (const auto& [a, b] :
       WidestPairs(views, static_cast<size_t>(options.max_pair_samples))) {
    const auto x = DltPointOf<4>(views, std::array<size_t, 2>{a, b});
    if (!x) continue;
    if (TriangulationAngleDeg(*x, views[a].center, views[b].center) <
        options.min_angle_deg) {
      continue;
    }
    std::vector<size_t> kept = inliers_of(*x);
    if (kept.size() > best.size()) best = std::move(kept);
    if (best.size() == n) break;
  }
  if (best.size() < 2) return std::nullopt;
  // Refit on the inliers, then keep the rays that still agree.
  const auto x = DltPointOf<Eigen::Dynamic>(views, best);
  if (!x) return std::nullopt;
  SfmPoint point;
  point.xyz = *x;
  for (const size_t i : inliers_of(*x)) point.track.push_back(elements[i]);
  if (point.track.size() < 2 ||
      !rec.HasTriangulationAngle(point, options.min_angle_deg)) {
    return std::nullopt;
  }
  return TriangulatedTrack{point.xyz, std::move(point.track)};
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
