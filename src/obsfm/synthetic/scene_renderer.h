#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>

#include "obsfm/geometry/camera_model.h"
#include "obsfm/geometry/rolling_shutter.h"
#include "obsfm/priors/camera_pose.h"
#include "obsfm/synthetic/urban_scene.h"

namespace obsfm {

// Per-image look: light and sensor.
struct RenderOptions {
  // Direction toward the sun (ENU, normalised on use).
  Eigen::Vector3d sun_direction{-0.45, -0.55, 0.70};
  float ambient = 0.45f;     // share of light that is not direct sun
  float gain = 1.0f;         // exposure: scales all radiance
  float noise_sigma = 0.0f;  // Gaussian sensor noise, 8-bit grey levels
  uint64_t noise_seed = 1;
  uint32_t texture_seed = 11;                // the scene's textures
  Eigen::Vector3f sky{0.72f, 0.79f, 0.88f};  // where no surface is hit

  void Check() const;  // throws std::invalid_argument
};

// The undistorted ray (x/z, y/z) of every pixel centre of a camera,
// computed once per camera and shared by all its images.
struct PixelRays {
  int width = 0, height = 0;
  std::vector<Eigen::Vector2f> rays;  // row-major
  Eigen::Vector2d min, max;           // bounds of the rays
  static PixelRays Compute(const CameraIntrinsics& camera);
};

// A rolling-shutter exposure: row y is seen from the pose at its time
// (rolling_shutter.h); readout_s 0 renders a global shutter.
struct ShutterMotion {
  double readout_s = 0.0;
  ImageMotion motion{};
};

struct RenderedImage {
  cv::Mat image;  // CV_8UC3, BGR
  cv::Mat depth;  // CV_32F, camera z of the visible surface, +inf for sky
};

// Renders an UrbanScene through the 8-parameter camera model exactly:
// visibility is rasterised in an undistorted pinhole buffer, then for each
// output pixel the ray through its centre (distortion removed) is
// intersected with the visible triangle's plane and the band-limited texture
// is evaluated at that exact surface point, so an image point and the
// projection of its surface point agree to floating-point precision.
class SceneRenderer {
 public:
  explicit SceneRenderer(const UrbanScene& scene) : scene_(scene) {}

  // With a rolling shutter each row's rays leave from the pose at the row's
  // time, and each pixel's colour is exact on the surface it hits; which
  // surface comes from the buffer of the middle row's pose, the rays turned
  // into it, so an occlusion edge is off by the parallax of the centre's
  // motion during the readout (decimetres, seen from a flight height: under
  // a pixel).
  RenderedImage Render(const CameraIntrinsics& camera, const PixelRays& rays,
                       const CameraPose& pose, const RenderOptions& options,
                       const ShutterMotion& shutter = {}) const;

  // The pixel at which `point` is seen, when it is in the image and not
  // hidden (the depth at that pixel matches within `tolerance` relative).
  static std::optional<Eigen::Vector2d> VisiblePixel(
      const CameraIntrinsics& camera, const CameraPose& pose,
      const cv::Mat& depth, const Eigen::Vector3d& point,
      double tolerance = 0.01, const ShutterMotion& shutter = {});

 private:
  const UrbanScene& scene_;
};

}  // namespace obsfm
