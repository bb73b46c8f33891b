#include "obsfm/scene/reconstruction.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

namespace obsfm {

size_t SfmImage::NumPoints3D() const {
  return std::count_if(point3D_ids.begin(), point3D_ids.end(),
                       [](int64_t id) { return id >= 0; });
}

int64_t Reconstruction::AddPoint(const Eigen::Vector3d& xyz,
                                 const std::vector<TrackElement>& track) {
  const int64_t id = next_point_id_++;
  SfmPoint& point = points_[id];
  point.xyz = xyz;
  for (const TrackElement& e : track) AddObservation(id, e);
  return id;
}

void Reconstruction::AddObservation(int64_t point_id,
                                    const TrackElement& element) {
  SfmImage& image = images.at(element.image_id);
  int64_t& slot = image.point3D_ids.at(element.point2D_idx);
  if (slot == point_id) return;
  if (slot >= 0) DeleteObservation(slot, element);
  slot = point_id;
  points_.at(point_id).track.push_back(element);
}

void Reconstruction::DeleteObservation(int64_t point_id,
                                       const TrackElement& element) {
  SfmPoint& point = points_.at(point_id);
  auto it = std::find(point.track.begin(), point.track.end(), element);
  if (it == point.track.end()) return;
  point.track.erase(it);
  images.at(element.image_id).point3D_ids.at(element.point2D_idx) = -1;
  if (point.track.size() < 2) DeletePoint(point_id);
}

void Reconstruction::DeletePoint(int64_t point_id) {
  auto it = points_.find(point_id);
  if (it == points_.end()) return;
  for (const TrackElement& e : it->second.track) {
    images.at(e.image_id).point3D_ids.at(e.point2D_idx) = -1;
  }
  points_.erase(it);
}

std::vector<int64_t> Reconstruction::RegisteredImageIds() const {
  std::vector<int64_t> ids;
  for (const auto& [id, image] : images) {
    if (image.registered) ids.push_back(id);
  }
  return ids;
}

size_t Reconstruction::NumRegistered() const {
  return RegisteredImageIds().size();
}

size_t Reconstruction::NumObservations() const {
  size_t n = 0;
  for (const auto& [id, p] : points_) n += p.track.size();
  return n;
}

Rigid3d Reconstruction::CamFromWorldAtRow(const SfmImage& image,
                                          double row) const {
  const SfmCamera& camera = cameras.at(image.camera_id);
  if (!camera.RollingShutter()) return image.cam_from_world;
  const double t = RowTime(row, camera.intrinsics.height, camera.readout_s);
  Eigen::Matrix3d rotation;
  Eigen::Vector3d translation;
  CamFromWorldAtTime(image.cam_from_world.rotation.toRotationMatrix(),
                     image.cam_from_world.translation, image.motion, t,
                     &rotation, &translation);
  return {Eigen::Quaterniond(rotation), translation};
}

double Reconstruction::ReprojectionError(const Eigen::Vector3d& xyz,
                                         const TrackElement& e) const {
  const SfmImage& image = images.at(e.image_id);
  const SfmCamera& camera = cameras.at(image.camera_id);
  const Eigen::Vector2d& observed = image.points2D.at(e.point2D_idx);
  const Eigen::Vector3d x0 = image.cam_from_world * xyz;
  if (!camera.RollingShutter()) {
    return camera.intrinsics.PixelError(x0, observed);
  }
  // From the observed row, one step: as the adjustment's residual.
  const auto params = camera.intrinsics.Params();
  Eigen::Vector2d pixel;
  if (!ProjectRollingShutter(params.data(), x0.data(), image.motion.data(),
                             camera.readout_s, camera.intrinsics.height,
                             observed.y(), 1, pixel.data())) {
    return std::numeric_limits<double>::infinity();
  }
  return (pixel - observed).norm();
}

bool Reconstruction::HasTriangulationAngle(const SfmPoint& point,
                                           double min_angle_deg) const {
  const double max_cos = std::cos(min_angle_deg * M_PI / 180.0);
  std::vector<Eigen::Vector3d> rays;
  rays.reserve(point.track.size());
  for (const TrackElement& e : point.track) {
    const Eigen::Vector3d ray =
        (point.xyz - images.at(e.image_id).Center()).normalized();
    for (const Eigen::Vector3d& other : rays) {
      if (ray.dot(other) <= max_cos) return true;
    }
    rays.push_back(ray);
  }
  return false;
}

double Reconstruction::UpdateErrors() {
  double sum2 = 0;
  size_t n = 0;
  for (auto& [id, p] : points_) {
    double sum = 0;
    for (const TrackElement& e : p.track) {
      const double r = ReprojectionError(p.xyz, e);
      sum += r;
      sum2 += r * r;
      ++n;
    }
    p.error = p.track.empty() ? 0 : sum / p.track.size();
  }
  return n ? std::sqrt(sum2 / n) : 0.0;
}

size_t Reconstruction::FilterPoints(double max_error_px, double min_angle_deg) {
  std::vector<int64_t> ids;
  ids.reserve(points_.size());
  for (const auto& [id, p] : points_) ids.push_back(id);
  return FilterPoints(ids, max_error_px, min_angle_deg);
}

size_t Reconstruction::FilterPoints(const std::vector<int64_t>& point_ids,
                                    double max_error_px, double min_angle_deg) {
  size_t removed = 0;
  for (const int64_t id : point_ids) {
    auto it = points_.find(id);
    if (it == points_.end()) continue;
    std::vector<TrackElement> bad;
    for (const TrackElement& e : it->second.track) {
      if (ReprojectionError(it->second.xyz, e) > max_error_px) bad.push_back(e);
    }
    for (const TrackElement& e : bad) {
      auto point = points_.find(id);
      if (point == points_.end()) break;
      // The last two observations go together with the point.
      removed += point->second.track.size() == 2 ? 2 : 1;
      DeleteObservation(id, e);
    }
    it = points_.find(id);
    if (it != points_.end() &&
        !HasTriangulationAngle(it->second, min_angle_deg)) {
      removed += it->second.track.size();
      DeletePoint(id);
    }
  }
  return removed;
}

void Reconstruction::EstimateCamFromRig() {
  cam_from_rig.clear();
  if (cameras.empty()) return;
  const int64_t reference = cameras.begin()->first;
  std::map<int64_t, std::map<int64_t, const SfmImage*>> exposures;
  for (const auto& [id, image] : images) {
    if (image.registered && image.exposure >= 0) {
      exposures[image.exposure][image.camera_id] = &image;
    }
  }
  std::map<int64_t, std::vector<Rigid3d>> samples;
  for (const auto& [exposure, by_camera] : exposures) {
    auto ref = by_camera.find(reference);
    if (ref == by_camera.end()) continue;
    const Rigid3d world_from_ref = ref->second->cam_from_world.Inverse();
    for (const auto& [camera_id, image] : by_camera) {
      const Rigid3d& c = image->cam_from_world;
      samples[camera_id].push_back(
          {c.rotation * world_from_ref.rotation,
           c.rotation * world_from_ref.translation + c.translation});
    }
  }
  for (const auto& [camera_id, list] : samples) {
    // Mean rotation: the principal eigenvector of the summed outer products
    // of the quaternions (signs aligned to the first).
    Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
    for (const Rigid3d& r : list) {
      Eigen::Vector4d q = r.rotation.coeffs();
      if (q.dot(list[0].rotation.coeffs()) < 0) q = -q;
      m += q * q.transpose();
      t += r.translation;
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eigen(m);
    const Eigen::Vector4d q = eigen.eigenvectors().col(3);
    Rigid3d mean;
    mean.rotation = Eigen::Quaterniond(q[3], q[0], q[1], q[2]).normalized();
    mean.translation = t / static_cast<double>(list.size());
    cam_from_rig[camera_id] = mean;
  }
}

void Reconstruction::Transform(const Sim3d& sim) {
  for (auto& [id, p] : points_) p.xyz = sim * p.xyz;
  for (auto& [id, image] : images) {
    if (!image.registered) continue;
    // cam_from_new = cam_from_world * sim^-1.
    const Eigen::Vector3d center = sim * image.Center();
    image.cam_from_world.rotation =
        (image.cam_from_world.rotation * sim.rotation.conjugate()).normalized();
    image.cam_from_world.translation =
        -(image.cam_from_world.rotation * center);
    // The camera-frame linear velocity scales with the model.
    for (int k = 3; k < kMotionParams; ++k) image.motion[k] *= sim.scale;
  }
  // The rig frame scales with the model.
  for (auto& [id, pose] : cam_from_rig) pose.translation *= sim.scale;
}

}  // namespace obsfm
