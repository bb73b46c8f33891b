#include "obsfm/synthetic/scene_renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include "obsfm/synthetic/procedural_texture.h"

namespace obsfm {

void RenderOptions::Check() const {
  if (!(ambient >= 0 && ambient <= 1) || !(gain > 0) || !(noise_sigma >= 0)) {
    throw std::invalid_argument(
        "render ambient must lie in [0, 1], gain be > 0 and noise_sigma >= 0");
  }
  if (!(sun_direction.norm() > 0)) {
    throw std::invalid_argument("render sun_direction must not be zero");
  }
}
namespace {

constexpr double kNearZ = 0.5;  // metres

struct ScreenVertex {
  double x, y;   // buffer pixels
  double inv_z;  // 1 / camera z (affine in screen space)
};

// Rasterises one screen triangle into the inverse-depth and id buffers.
void RasteriseTriangle(const ScreenVertex& a, const ScreenVertex& b,
                       const ScreenVertex& c, int id, int width, int height,
                       std::vector<float>& inv_depth,
                       std::vector<int32_t>& ids) {
  const double area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
  if (std::abs(area) < 1e-12) return;
  const int x0 = std::max(
      0, static_cast<int>(std::floor(std::min({a.x, b.x, c.x}) - 0.5)));
  const int x1 = std::min(
      width - 1, static_cast<int>(std::ceil(std::max({a.x, b.x, c.x}) - 0.5)));
  const int y0 = std::max(
      0, static_cast<int>(std::floor(std::min({a.y, b.y, c.y}) - 0.5)));
  const int y1 = std::min(
      height - 1, static_cast<int>(std::ceil(std::max({a.y, b.y, c.y}) - 0.5)));
  if (x0 > x1 || y0 > y1) return;
  const double inv_area = 1.0 / area;
  for (int y = y0; y <= y1; ++y) {
    const double py = y + 0.5;
    for (int x = x0; x <= x1; ++x) {
      const double px = x + 0.5;
      // Barycentric weights; a small tolerance closes seams between
      // neighbouring triangles.
      const double wa =
          ((b.x - px) * (c.y - py) - (b.y - py) * (c.x - px)) * inv_area;
      const double wb =
          ((c.x - px) * (a.y - py) - (c.y - py) * (a.x - px)) * inv_area;
      const double wc = 1.0 - wa - wb;
      constexpr double kEps = -1e-7;
      if (wa < kEps || wb < kEps || wc < kEps) continue;
      const float w =
          static_cast<float>(wa * a.inv_z + wb * b.inv_z + wc * c.inv_z);
      const size_t i = static_cast<size_t>(y) * width + x;
      if (w > inv_depth[i]) {
        inv_depth[i] = w;
        ids[i] = id;
      }
    }
  }
}

inline uint8_t ToByte(float linear) {
  // sRGB-like transfer curve (gamma 2.2), rounded.
  const float v = std::pow(std::clamp(linear, 0.0f, 1.0f), 1.0f / 2.2f);
  return static_cast<uint8_t>(std::lround(v * 255.0f));
}

}  // namespace

PixelRays PixelRays::Compute(const CameraIntrinsics& camera) {
  PixelRays r;
  r.width = camera.width;
  r.height = camera.height;
  r.rays.resize(static_cast<size_t>(r.width) * r.height);
  r.min = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  r.max = -r.min;
  for (int y = 0; y < r.height; ++y) {
    for (int x = 0; x < r.width; ++x) {
      const Eigen::Vector3d ray =
          camera.PixelToRay(Eigen::Vector2d(x + 0.5, y + 0.5));
      const Eigen::Vector2d xy = ray.head<2>();
      r.rays[static_cast<size_t>(y) * r.width + x] = xy.cast<float>();
      r.min = r.min.cwiseMin(xy);
      r.max = r.max.cwiseMax(xy);
    }
  }
  return r;
}

RenderedImage SceneRenderer::Render(const CameraIntrinsics& camera,
                                    const PixelRays& rays,
                                    const CameraPose& pose,
                                    const RenderOptions& options,
                                    const ShutterMotion& shutter) const {
  options.Check();
  const double f = camera.focal_px;
  // Pinhole buffer over the rays' bounds, at the camera's resolution (wider
  // by what a rolling shutter's turn adds).
  const double turn =
      Eigen::Vector3d(shutter.motion[0], shutter.motion[1], shutter.motion[2])
          .norm() *
      shutter.readout_s;
  const Eigen::Vector2d margin = Eigen::Vector2d::Constant(1.0 / f + 2 * turn);
  const Eigen::Vector2d origin = rays.min - margin;
  const int bw = static_cast<int>(
                     std::ceil((rays.max.x() + margin.x() - origin.x()) * f)) +
                 2;
  const int bh = static_cast<int>(
                     std::ceil((rays.max.y() + margin.y() - origin.y()) * f)) +
                 2;
  std::vector<float> inv_depth(static_cast<size_t>(bw) * bh, 0.0f);
  std::vector<int32_t> ids(inv_depth.size(), -1);
  const Eigen::Matrix3d& R = pose.cam_from_world;
  const Eigen::Vector3d& C = pose.center;
  auto to_screen = [&](const Eigen::Vector3d& pc) {
    return ScreenVertex{(pc.x() / pc.z() - origin.x()) * f,
                        (pc.y() / pc.z() - origin.y()) * f, 1.0 / pc.z()};
  };

  const auto& tris = scene_.triangles();
  for (size_t t = 0; t < tris.size(); ++t) {
    const SceneTriangle& tri = tris[t];
    // Back faces are never visible: terrain from above, closed boxes.
    if (tri.normal.dot(C - tri.v[0]) <= 0) continue;
    Eigen::Vector3d pc[3];
    int in_front = 0;
    for (int k = 0; k < 3; ++k) {
      pc[k] = R * (tri.v[k] - C);
      in_front += pc[k].z() > kNearZ;
    }
    if (in_front == 0) continue;
    // Clip against the near plane (Sutherland-Hodgman, one plane).
    Eigen::Vector3d poly[4];
    int n = 0;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d& p = pc[k];
      const Eigen::Vector3d& q = pc[(k + 1) % 3];
      const bool p_in = p.z() > kNearZ, q_in = q.z() > kNearZ;
      if (p_in) poly[n++] = p;
      if (p_in != q_in) {
        const double s = (kNearZ - p.z()) / (q.z() - p.z());
        poly[n++] = p + s * (q - p);
      }
    }
    ScreenVertex sv[4];
    double min_x = 1e300, max_x = -1e300, min_y = 1e300, max_y = -1e300;
    for (int k = 0; k < n; ++k) {
      sv[k] = to_screen(poly[k]);
      min_x = std::min(min_x, sv[k].x);
      max_x = std::max(max_x, sv[k].x);
      min_y = std::min(min_y, sv[k].y);
      max_y = std::max(max_y, sv[k].y);
    }
    if (max_x < 0 || max_y < 0 || min_x > bw || min_y > bh) continue;
    for (int k = 1; k + 1 < n; ++k) {
      RasteriseTriangle(sv[0], sv[k], sv[k + 1], static_cast<int>(t), bw, bh,
                        inv_depth, ids);
    }
  }

  RenderedImage out;
  out.image.create(camera.height, camera.width, CV_8UC3);
  out.depth.create(camera.height, camera.width, CV_32F);
  const Eigen::Vector3d sun = options.sun_direction.normalized();
  const uint32_t seed = options.texture_seed;
  std::mt19937_64 rng(options.noise_seed);
  std::normal_distribution<float> noise(0.0f, 1.0f);
  const bool rolling = shutter.readout_s > 0;
  for (int y = 0; y < camera.height; ++y) {
    auto* row = out.image.ptr<cv::Vec3b>(y);
    auto* depth_row = out.depth.ptr<float>(y);
    // The row's pose, and the turn from it into the buffer's.
    Eigen::Matrix3d R_row = R;
    Eigen::Vector3d T_row = -(R * C);
    if (rolling) {
      CamFromWorldAtTime(R, -(R * C), shutter.motion,
                         RowTime(y + 0.5, camera.height, shutter.readout_s),
                         &R_row, &T_row);
    }
    const Eigen::Matrix3d world_from_cam = R_row.transpose();
    const Eigen::Vector3d C_row =
        rolling ? Eigen::Vector3d(-(world_from_cam * T_row)) : C;
    const Eigen::Matrix3d buffer_from_row = R * world_from_cam;
    for (int x = 0; x < camera.width; ++x) {
      const Eigen::Vector2f& ray =
          rays.rays[static_cast<size_t>(y) * camera.width + x];
      const Eigen::Vector3d ray_row(ray.x(), ray.y(), 1.0);
      Eigen::Vector2d look(ray.x(), ray.y());
      if (rolling) {
        const Eigen::Vector3d b = buffer_from_row * ray_row;
        look = b.z() > 0 ? Eigen::Vector2d(b.head<2>() / b.z())
                         : Eigen::Vector2d::Constant(-1e9);
      }
      const int bx = static_cast<int>((look.x() - origin.x()) * f);
      const int by = static_cast<int>((look.y() - origin.y()) * f);
      const int id = (bx >= 0 && by >= 0 && bx < bw && by < bh)
                         ? ids[static_cast<size_t>(by) * bw + bx]
                         : -1;
      Eigen::Vector3f radiance = options.sky;
      float z = std::numeric_limits<float>::infinity();
      if (id >= 0) {
        const SceneTriangle& tri = tris[id];
        const Eigen::Vector3d d = world_from_cam * ray_row;
        const double denom = tri.normal.dot(d);
        const double t = std::abs(denom) > 1e-12
                             ? tri.normal.dot(tri.v[0] - C_row) / denom
                             : -1.0;
        if (t > 0) {
          z = static_cast<float>(t);  // d has camera z = 1
          const Eigen::Vector3d p = C_row + t * d;
          const double cos_incidence =
              std::max(0.2, std::abs(denom) / d.norm());
          const double footprint = t * d.norm() / f / cos_incidence;
          Eigen::Vector3f albedo = Eigen::Vector3f::Zero();
          switch (tri.kind) {
            case SurfaceKind::kGround:
              albedo = GroundAlbedo(p.x(), p.y(), footprint, seed);
              break;
            case SurfaceKind::kWall:
              albedo = FacadeAlbedo((p - tri.wall_origin).dot(tri.wall_axis),
                                    p.z(), footprint, tri.building, seed);
              break;
            case SurfaceKind::kRoof:
              albedo = RoofAlbedo(p.x(), p.y(), footprint, tri.building, seed);
              break;
          }
          const float direct =
              static_cast<float>(std::max(0.0, tri.normal.dot(sun)));
          radiance =
              albedo * (options.ambient + (1 - options.ambient) * direct);
        }
      }
      depth_row[x] = z;
      radiance *= options.gain;
      cv::Vec3b& px = row[x];
      for (int ch = 0; ch < 3; ++ch) {
        float v = radiance[2 - ch];  // BGR
        if (options.noise_sigma > 0) {
          // Noise in grey levels of the encoded image.
          const float encoded =
              std::pow(std::clamp(v, 0.0f, 1.0f), 1.0f / 2.2f) * 255.0f +
              options.noise_sigma * noise(rng);
          px[ch] =
              static_cast<uint8_t>(std::clamp(std::lround(encoded), 0l, 255l));
        } else {
          px[ch] = ToByte(v);
        }
      }
    }
  }
  return out;
}

std::optional<Eigen::Vector2d> SceneRenderer::VisiblePixel(
    const CameraIntrinsics& camera, const CameraPose& pose,
    const cv::Mat& depth, const Eigen::Vector3d& point, double tolerance,
    const ShutterMotion& shutter) {
  Eigen::Vector3d pc = pose.cam_from_world * (point - pose.center);
  if (pc.z() <= kNearZ) return std::nullopt;
  Eigen::Vector2d pixel = camera.ProjectToPixel(pc);
  if (shutter.readout_s > 0) {
    if (!ProjectRollingShutterPixel(camera, pc, shutter.motion,
                                    shutter.readout_s, &pixel)) {
      return std::nullopt;
    }
    // The point in the camera when its row was read.
    const Eigen::Vector3d at_zero = pc;
    MovingCameraPoint(at_zero.data(), shutter.motion.data(),
                      RowTime(pixel.y(), camera.height, shutter.readout_s),
                      pc.data());
  }
  const int x = static_cast<int>(std::floor(pixel.x()));
  const int y = static_cast<int>(std::floor(pixel.y()));
  if (x < 0 || y < 0 || x >= camera.width || y >= camera.height) {
    return std::nullopt;
  }
  // The ray through the projected pixel and the one through the pixel
  // centre differ by under half a pixel: compare depths loosely.
  const float z = depth.at<float>(y, x);
  if (!std::isfinite(z) || std::abs(z - pc.z()) > tolerance * pc.z()) {
    return std::nullopt;
  }
  // The projection must land inside the image after distortion too.
  if ((camera.PixelToRay(pixel).head<2>() - pc.head<2>() / pc.z()).norm() >
      1e-6) {
    return std::nullopt;
  }
  return pixel;
}

}  // namespace obsfm
