#include "obsfm/geometry/geodetic.h"

#include <GeographicLib/LocalCartesian.hpp>

namespace obsfm {

struct LocalEnuFrame::Impl {
  GeographicLib::LocalCartesian proj;
};

LocalEnuFrame::LocalEnuFrame(double lat0_deg, double lon0_deg, double h0)
    : impl_(std::make_unique<Impl>(
          Impl{GeographicLib::LocalCartesian(lat0_deg, lon0_deg, h0)})),
      lat0_(lat0_deg),
      lon0_(lon0_deg),
      h0_(h0) {}

LocalEnuFrame::~LocalEnuFrame() = default;
LocalEnuFrame::LocalEnuFrame(LocalEnuFrame&&) noexcept = default;
LocalEnuFrame& LocalEnuFrame::operator=(LocalEnuFrame&&) noexcept = default;

Eigen::Vector3d LocalEnuFrame::ToEnu(double lat_deg, double lon_deg,
                                     double h) const {
  Eigen::Vector3d enu;
  impl_->proj.Forward(lat_deg, lon_deg, h, enu.x(), enu.y(), enu.z());
  return enu;
}

Eigen::Vector3d LocalEnuFrame::ToGeodetic(const Eigen::Vector3d& enu) const {
  Eigen::Vector3d geo;
  impl_->proj.Reverse(enu.x(), enu.y(), enu.z(), geo.x(), geo.y(), geo.z());
  return geo;
}

}  // namespace obsfm
