#include "obsfm/priors/gcp_positions.h"

#include <fmt/format.h>

#include <cmath>
#include <map>

#include "obsfm/geometry/geodetic.h"
#include "obsfm/util/error.h"
#include "obsfm/util/string_util.h"

namespace obsfm {
namespace {

[[noreturn]] void FailAt(const GcpFile& file, const GcpObservation& o,
                         const std::string& what) {
  throw InputError(file.path, o.line,
                   fmt::format("{} {} {} in {} {}", ShortNumber(o.geo.x()),
                               ShortNumber(o.geo.y()), ShortNumber(o.geo.z()),
                               EchoText(file.crs, 60), what));
}

// A position that no CRS conversion can make: latitude and longitude
// swapped give NaN or |latitude| > 90, feet read as metres or a column
// pasted over give heights where no ground lies.
void CheckOnTheEarth(const GcpFile& file, const GcpObservation& o,
                     const Eigen::Vector3d& wgs) {
  if (!wgs.allFinite() || std::abs(wgs.x()) > 90 || std::abs(wgs.y()) > 180) {
    FailAt(file, o, "is no position on the Earth (x and y swapped?)");
  }
  // Ground heights lie within a few km of the datum (in feet, ten).
  constexpr double kMinHeight = -1000, kMaxHeight = 30000;
  if (wgs.z() < kMinHeight || wgs.z() > kMaxHeight) {
    FailAt(file, o,
           fmt::format("has a height of {} m: no ground lies there (heights "
                       "are metres above the datum)",
                       ShortNumber(wgs.z())));
  }
}

// Far from the images' GNSS frame, in 3D: another CRS than the file says
// (residuals of thousands of kilometres).
void CheckNearTheImages(const GcpFile& file, const GcpObservation& o,
                        const Eigen::Vector3d& enu) {
  constexpr double kMaxDistanceKm = 50;
  const double km = enu.norm() / 1e3;
  if (km <= kMaxDistanceKm) return;
  FailAt(file, o,
         fmt::format("lies {:.0f} km from the images' GNSS positions (more "
                     "than {:.0f} km: another CRS, or x and y swapped?)",
                     km, kMaxDistanceKm));
}

// Two control points in one place are a mistake in the file (a row copied,
// a column pasted over), and an adjustment would pull their images
// together: refused, naming both lines.
void CheckGcpsApart(const GcpFile& file,
                    const std::vector<Eigen::Vector3d>& enu) {
  constexpr double kSameM = 0.001;
  std::map<std::string, size_t> first;  // GCP name -> its first observation
  for (size_t i = 0; i < file.observations.size(); ++i) {
    first.try_emplace(file.observations[i].gcp, i);
  }
  for (auto a = first.begin(); a != first.end(); ++a) {
    for (auto b = std::next(a); b != first.end(); ++b) {
      if ((enu[a->second] - enu[b->second]).norm() > kSameM) continue;
      const GcpObservation& oa = file.observations[a->second];
      const GcpObservation& ob = file.observations[b->second];
      const GcpObservation& later = oa.line < ob.line ? ob : oa;
      const GcpObservation& earlier = oa.line < ob.line ? oa : ob;
      throw InputError(
          file.path, later.line,
          fmt::format("GCP '{}' is given the position of GCP '{}' (line {}): "
                      "two points cannot lie in one place",
                      EchoText(later.gcp, 40), EchoText(earlier.gcp, 40),
                      earlier.line));
    }
  }
}

}  // namespace

std::vector<Eigen::Vector3d> GcpPositionsInFrame(
    const GcpFile& file, const std::optional<Eigen::Vector2d>& gnss_origin,
    Eigen::Vector2d* origin) {
  std::vector<Eigen::Vector3d> geo;
  for (const GcpObservation& o : file.observations) geo.push_back(o.geo);
  const std::vector<Eigen::Vector3d> wgs =
      CrsToWgs84(file.crs, geo, file.path + ":1");
  for (size_t i = 0; i < wgs.size(); ++i) {
    CheckOnTheEarth(file, file.observations[i], wgs[i]);
  }
  if (gnss_origin) {
    *origin = *gnss_origin;
  } else {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const Eigen::Vector3d& w : wgs) mean += w.head<2>();
    *origin = wgs.empty() ? mean : Eigen::Vector2d(mean / double(wgs.size()));
  }
  const LocalEnuFrame frame(origin->x(), origin->y(), 0.0);
  std::vector<Eigen::Vector3d> enu;
  for (size_t i = 0; i < wgs.size(); ++i) {
    enu.push_back(frame.ToEnu(wgs[i].x(), wgs[i].y(), wgs[i].z()));
    if (gnss_origin) CheckNearTheImages(file, file.observations[i], enu[i]);
  }
  CheckGcpsApart(file, enu);
  return enu;
}

}  // namespace obsfm
