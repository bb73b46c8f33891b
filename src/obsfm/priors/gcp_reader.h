#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace obsfm {

enum class GcpRole { kControl, kCheck };

// One observation line of OpenDroneMap's gcp_list.txt.
struct GcpObservation {
  Eigen::Vector3d geo = Eigen::Vector3d::Zero();    // in the file's CRS
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // original image pixels
  std::string image;
  std::string gcp;
  GcpRole role = GcpRole::kControl;
  int line = 0;
};

struct GcpFile {
  std::string path;
  std::string crs;  // as written on line 1
  std::vector<GcpObservation> observations;
};

// Reads gcp_list.txt: line 1 the CRS (WGS84 = EPSG:4326 with x = longitude,
// y = latitude; "WGS84 UTM 32N"; EPSG:NNNN; a PROJ string), then
// `geo_x geo_y geo_z im_x im_y image_name gcp_name [role]` a line, role
// `control` (default) or `check`. '#' starts a comment. Problems are
// InputErrors naming the file and line (also one GCP given two different
// coordinates, or two roles).
GcpFile ReadGcpFile(const std::string& path);

// Converts points of a CRS to WGS84 (latitude, longitude degrees; the
// height passed through, so it is in whatever vertical datum the file
// uses). Throws InputError naming `where` when PROJ does not know the CRS.
std::vector<Eigen::Vector3d> CrsToWgs84(const std::string& crs,
                                        const std::vector<Eigen::Vector3d>& xyz,
                                        const std::string& where);

// The inverse: WGS84 (latitude, longitude, height) to the CRS.
std::vector<Eigen::Vector3d> Wgs84ToCrs(const std::string& crs,
                                        const std::vector<Eigen::Vector3d>& llh,
                                        const std::string& where);

// The PROJ definition of a gcp_list.txt CRS line (ODM's forms included).
std::string ProjDefinitionOf(const std::string& crs_line);

}  // namespace obsfm
