#include "obsfm/priors/gcp_reader.h"

#include <proj.h>

#include <map>
#include <regex>
#include <sstream>

#include "obsfm/util/error.h"
#include "obsfm/util/string_util.h"
#include "obsfm/util/text_file.h"

namespace obsfm {

std::string ProjDefinitionOf(const std::string& line) {
  const std::string crs(Trim(line));
  static const std::regex utm(R"(WGS84\s+UTM\s+(\d{1,2})\s*([NnSs]))");
  std::smatch m;
  if (std::regex_match(crs, m, utm)) {
    return "+proj=utm +zone=" + m[1].str() +
           (m[2].str() == "S" || m[2].str() == "s" ? " +south" : "") +
           " +datum=WGS84 +units=m +no_defs";
  }
  if (crs == "WGS84" || crs == "wgs84") return "EPSG:4326";
  return crs;
}

GcpFile ReadGcpFile(const std::string& path) {
  const TextFile file = TextFile::Read(path);
  GcpFile out;
  out.path = path;
  size_t i = 0;
  for (; i < file.lines.size(); ++i) {
    const std::string line(Trim(file.lines[i]));
    if (line.empty() || line[0] == '#') continue;
    out.crs = line;
    break;
  }
  if (out.crs.empty()) throw InputError(path, 1, "no coordinate system line");
  std::map<std::string, const GcpObservation*> first;
  for (++i; i < file.lines.size(); ++i) {
    const int n = static_cast<int>(i) + 1;
    std::string line = file.lines[i];
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream in(line);
    std::vector<std::string> f;
    for (std::string w; in >> w;) f.push_back(w);
    if (f.empty()) continue;
    if (f.size() < 7) {
      throw InputError(path, n,
                       "expected geo_x geo_y geo_z im_x im_y image_name "
                       "gcp_name [role], found " +
                           std::to_string(f.size()) + " fields");
    }
    GcpObservation o;
    o.line = n;
    double v[5];
    for (int k = 0; k < 5; ++k) {
      const auto d = ParseFiniteDouble(f[k]);
      if (!d) throw InputError(path, n, "'" + f[k] + "' is not a number");
      v[k] = *d;
    }
    o.geo = {v[0], v[1], v[2]};
    o.pixel = {v[3], v[4]};
    o.image = f[5];
    o.gcp = f[6];
    if (f.size() >= 8) {
      if (f[7] == "control") {
        o.role = GcpRole::kControl;
      } else if (f[7] == "check") {
        o.role = GcpRole::kCheck;
      } else {
        throw InputError(
            path, n, "role '" + f[7] + "' is neither 'control' nor 'check'");
      }
    }
    out.observations.push_back(o);
  }
  for (const GcpObservation& o : out.observations) {
    auto [it, inserted] = first.try_emplace(o.gcp, &o);
    if (inserted) continue;
    const GcpObservation& a = *it->second;
    if ((a.geo - o.geo).norm() > 1e-6) {
      throw InputError(path, o.line,
                       "GCP '" + o.gcp +
                           "' has other coordinates than on line " +
                           std::to_string(a.line));
    }
    if (a.role != o.role) {
      throw InputError(path, o.line,
                       "GCP '" + o.gcp + "' has another role than on line " +
                           std::to_string(a.line));
    }
  }
  if (out.observations.empty())
    throw InputError(path, 2, "no GCP observations");
  return out;
}

namespace {

// Points between a CRS (x = easting or longitude) and WGS84 (latitude,
// longitude) with PROJ; heights pass through.
std::vector<Eigen::Vector3d> ProjTransform(
    const std::string& crs, const std::vector<Eigen::Vector3d>& in,
    PJ_DIRECTION direction, const std::string& where) {
  PJ_CONTEXT* ctx = proj_context_create();
  proj_log_level(ctx, PJ_LOG_NONE);
  PJ* raw = proj_create_crs_to_crs(ctx, ProjDefinitionOf(crs).c_str(),
                                   "EPSG:4326", nullptr);
  PJ* p = raw ? proj_normalize_for_visualization(ctx, raw) : nullptr;
  if (raw) proj_destroy(raw);
  if (!p) {
    proj_context_destroy(ctx);
    throw InputError(where + ": unknown coordinate system '" + crs + "'");
  }
  std::vector<Eigen::Vector3d> out;
  out.reserve(in.size());
  for (const Eigen::Vector3d& x : in) {
    // Normalised axis order: (longitude, latitude) on the WGS84 side.
    const PJ_COORD c =
        direction == PJ_FWD
            ? proj_trans(p, PJ_FWD, proj_coord(x.x(), x.y(), x.z(), 0))
            : proj_trans(p, PJ_INV, proj_coord(x.y(), x.x(), x.z(), 0));
    if (c.xyz.x == HUGE_VAL || std::isnan(c.xyz.x)) {
      proj_destroy(p);
      proj_context_destroy(ctx);
      throw InputError(where + ": coordinates outside the domain of '" + crs +
                       "'");
    }
    out.push_back(direction == PJ_FWD
                      ? Eigen::Vector3d(c.xyz.y, c.xyz.x, x.z())
                      : Eigen::Vector3d(c.xyz.x, c.xyz.y, x.z()));
  }
  proj_destroy(p);
  proj_context_destroy(ctx);
  return out;
}

}  // namespace

std::vector<Eigen::Vector3d> CrsToWgs84(const std::string& crs,
                                        const std::vector<Eigen::Vector3d>& xyz,
                                        const std::string& where) {
  return ProjTransform(crs, xyz, PJ_FWD, where);
}

std::vector<Eigen::Vector3d> Wgs84ToCrs(const std::string& crs,
                                        const std::vector<Eigen::Vector3d>& llh,
                                        const std::string& where) {
  return ProjTransform(crs, llh, PJ_INV, where);
}

}  // namespace obsfm
