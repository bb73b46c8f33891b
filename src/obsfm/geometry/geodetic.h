#pragma once

#include <Eigen/Core>
#include <memory>

namespace obsfm {

// A local east-north-up frame tangent to the WGS84 ellipsoid at an origin
// (GeographicLib::LocalCartesian). The origin height is 0, so near the origin
// z equals the height of the input (ellipsoidal or above sea level, whatever
// the input uses) up to the earth's curvature (0.08 m at 1 km).
class LocalEnuFrame {
 public:
  LocalEnuFrame(double lat0_deg, double lon0_deg, double h0 = 0.0);
  ~LocalEnuFrame();
  LocalEnuFrame(LocalEnuFrame&&) noexcept;
  LocalEnuFrame& operator=(LocalEnuFrame&&) noexcept;

  Eigen::Vector3d ToEnu(double lat_deg, double lon_deg, double h) const;
  // Returns (lat_deg, lon_deg, h).
  Eigen::Vector3d ToGeodetic(const Eigen::Vector3d& enu) const;

  double lat0() const { return lat0_; }
  double lon0() const { return lon0_; }
  double h0() const { return h0_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  double lat0_, lon0_, h0_;
};

}  // namespace obsfm
