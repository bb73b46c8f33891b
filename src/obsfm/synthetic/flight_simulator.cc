#include "obsfm/synthetic/flight_simulator.h"

#include <fmt/format.h>

#include <random>
#include <stdexcept>

#include "obsfm/geometry/geodetic.h"
#include "obsfm/priors/attitude.h"
#include "obsfm/priors/camera_pose.h"
#include "obsfm/priors/footprint.h"

namespace obsfm {
namespace {

RigCamera SonyCamera(const std::string& id, double focal_mm, double sensor_w,
                     double sensor_h, double pitch, double roll) {
  RigCamera c;
  c.id = id;
  c.intrinsics.width = 6000;
  c.intrinsics.height = 4000;
  c.focal_mm = focal_mm;
  c.sensor_mm = Eigen::Vector2d(sensor_w, sensor_h);
  c.intrinsics.focal_px = focal_mm / sensor_w * c.intrinsics.width;
  c.intrinsics.cx = c.intrinsics.width / 2.0;
  c.intrinsics.cy = c.intrinsics.height / 2.0;
  c.mount.pitch = pitch;
  c.mount.roll = roll;
  return c;
}

// Footprint envelope (across-track width, along-track length) of a camera on
// a level platform heading north at the flight height.
Eigen::Vector2d LevelFootprintSize(const RigCamera& camera, double height) {
  FootprintOptions options;
  const CameraPose pose =
      RigCameraPose(WorldFromPlatform(0, 0, 0), Eigen::Vector3d(0, 0, height),
                    camera.PlatformFromCamera(), Eigen::Vector3d::Zero());
  const Footprint footprint = ComputeFootprint(
      pose, BorderRays(camera.intrinsics, options.samples_per_edge),
      camera.intrinsics.HasDistortion(), 0.0, options);
  const Box2 box = footprint.polygon.Envelope();
  return {box.Width(), box.Height()};
}

}  // namespace

void FlightPlanOptions::Check() const {
  if (rig.cameras.empty())
    throw std::invalid_argument("the rig has no cameras");
  if (!(flight_height > 0))
    throw std::invalid_argument("flight_height must be > 0");
  if (!(forward_overlap >= 0 && forward_overlap < 1) ||
      !(side_overlap >= 0 && side_overlap < 1)) {
    throw std::invalid_argument("overlaps must lie in [0, 1)");
  }
  if (reference_camera < 0 ||
      reference_camera >= static_cast<int>(rig.cameras.size())) {
    throw std::invalid_argument("reference_camera is not a rig camera");
  }
  if (!(ground_speed_m_s >= 0) || !(turn_time_s >= 0)) {
    throw std::invalid_argument(
        "ground_speed_m_s and turn_time_s must be >= 0");
  }
  if (strips < 1 || exposures_per_strip < 1) {
    throw std::invalid_argument("strips and exposures_per_strip must be >= 1");
  }
  if (sigma_xy < 0 || sigma_z < 0 || sigma_attitude_deg < 0 ||
      attitude_wobble_deg < 0 || !(position_jitter_m >= 0)) {
    throw std::invalid_argument("noise sigmas must be >= 0");
  }
}

SimulatedFlight SimulateFlight(const FlightPlanOptions& options) {
  options.Check();
  SimulatedFlight flight;
  flight.rig = options.rig;
  flight.rig.ground_elevation = options.ground_elevation;
  for (RigCamera& camera : flight.rig.cameras) {
    camera.image_pattern = "*_" + camera.id + ".jpg";
  }

  const Eigen::Vector2d size = LevelFootprintSize(
      flight.rig.cameras[options.reference_camera], options.flight_height);
  flight.forward_spacing = (1.0 - options.forward_overlap) * size.y();
  flight.side_spacing = (1.0 - options.side_overlap) * size.x();

  const double h = options.strip_heading * M_PI / 180.0;
  const Eigen::Vector2d along(std::sin(h), std::cos(h));
  const Eigen::Vector2d right(std::cos(h), -std::sin(h));
  const Eigen::Vector2d start =
      -0.5 *
      (right * (options.strips - 1) * flight.side_spacing +
       along * (options.exposures_per_strip - 1) * flight.forward_spacing);

  std::optional<LocalEnuFrame> enu;
  if (options.origin_lat_lon) {
    enu.emplace(options.origin_lat_lon->x(), options.origin_lat_lon->y(), 0.0);
  }
  flight.truth.geodetic = flight.observed.geodetic = enu.has_value();
  flight.truth.source = "simulated truth";
  flight.observed.source = "simulated";

  std::mt19937_64 rng(options.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const size_t num_images = static_cast<size_t>(options.strips) *
                            options.exposures_per_strip *
                            flight.rig.cameras.size();
  flight.truth.records.reserve(num_images);
  flight.observed.records.reserve(num_images);

  for (int s = 0; s < options.strips; ++s) {
    const bool reverse = (s % 2) == 1;
    double heading = options.strip_heading + (reverse ? 180.0 : 0.0);
    if (heading >= 360.0) heading -= 360.0;
    for (int e = 0; e < options.exposures_per_strip; ++e) {
      const int step = reverse ? options.exposures_per_strip - 1 - e : e;
      const double time_s =
          options.ground_speed_m_s > 0
              ? s * ((options.exposures_per_strip - 1) *
                         flight.forward_spacing / options.ground_speed_m_s +
                     options.turn_time_s) +
                    e * flight.forward_spacing / options.ground_speed_m_s
              : 0.0;
      const Eigen::Vector2d xy = start + right * (s * flight.side_spacing) +
                                 along * (step * flight.forward_spacing);
      Eigen::Vector3d position(
          xy.x(), xy.y(), options.ground_elevation + options.flight_height);
      if (options.position_jitter_m > 0) {
        position += options.position_jitter_m *
                    Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
      }
      const Eigen::Vector3d attitude =
          Eigen::Vector3d(heading, 0.0, 0.0) +
          options.attitude_wobble_deg *
              Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
      const Eigen::Vector3d measured_position =
          position + Eigen::Vector3d(options.sigma_xy * normal(rng),
                                     options.sigma_xy * normal(rng),
                                     options.sigma_z * normal(rng));
      const Eigen::Vector3d measured_attitude =
          attitude + options.sigma_attitude_deg *
                         Eigen::Vector3d(normal(rng), normal(rng), normal(rng));

      auto to_output = [&](const Eigen::Vector3d& p) -> Eigen::Vector3d {
        return enu ? enu->ToGeodetic(p) : p;
      };
      const Eigen::Vector3d true_out = to_output(position);
      const Eigen::Vector3d measured_out = to_output(measured_position);
      for (const RigCamera& camera : flight.rig.cameras) {
        PosRecord record;
        record.image = fmt::format("{}{:03d}_{:05d}_{}.jpg",
                                   options.name_prefix, s, e, camera.id);
        record.camera = camera.id;
        record.attitude = AttitudeKind::kPlatformYpr;
        record.position = true_out;
        record.angles = attitude;
        if (options.ground_speed_m_s > 0) record.time_s = time_s;
        flight.truth.records.push_back(record);
        record.position = measured_out;
        record.angles = measured_attitude;
        if (options.sigma_xy > 0) record.sigma_xy = options.sigma_xy;
        if (options.sigma_z > 0) record.sigma_z = options.sigma_z;
        flight.observed.records.push_back(std::move(record));
      }
    }
  }
  return flight;
}

FlightPlanOptions PaperSitePreset(const std::string& name) {
  FlightPlanOptions o;
  // Consumer-grade UAV GNSS/IMU and a platform that is not perfectly level.
  o.attitude_wobble_deg = 2.0;
  o.sigma_xy = 1.0;
  o.sigma_z = 1.5;
  o.sigma_attitude_deg = 0.5;
  o.ground_elevation = 30.0;
  o.origin_lat_lon = Eigen::Vector2d(30.5280, 114.3570);
  o.strip_heading = 0.0;
  if (name == "site1") {
    // One Sony RX1R, mounted pitch 25, roll -15; 165 m; 85/45 %; 320 images.
    o.rig.cameras = {SonyCamera("front", 35.0, 35.8, 23.9, 25.0, -15.0)};
    o.flight_height = 165.0;
    o.forward_overlap = 0.85;
    o.side_overlap = 0.45;
    o.strips = 8;
    o.exposures_per_strip = 40;
    o.seed = 1;
  } else if (name == "site2") {
    // Two Sony RX1R: front 25/-15, back 0/-25; 120 m; 85/50 %; 390 images.
    o.rig.cameras = {SonyCamera("front", 35.0, 35.8, 23.9, 25.0, -15.0),
                     SonyCamera("back", 35.0, 35.8, 23.9, 0.0, -25.0)};
    o.flight_height = 120.0;
    o.forward_overlap = 0.85;
    o.side_overlap = 0.50;
    o.strips = 5;
    o.exposures_per_strip = 39;
    o.seed = 2;
  } else if (name == "site3") {
    // Five Sony NEX-7: nadir 16 mm, four obliques 35 mm at 45 deg; 175 m;
    // 75/70 % overlap of the nadir images; 750 images.
    o.rig.cameras = {SonyCamera("N", 16.0, 23.4, 15.6, 0.0, 0.0),
                     SonyCamera("F", 35.0, 23.4, 15.6, 45.0, 0.0),
                     SonyCamera("B", 35.0, 23.4, 15.6, -45.0, 0.0),
                     SonyCamera("L", 35.0, 23.4, 15.6, 0.0, -45.0),
                     SonyCamera("R", 35.0, 23.4, 15.6, 0.0, 45.0)};
    o.flight_height = 175.0;
    o.forward_overlap = 0.75;
    o.side_overlap = 0.70;
    o.strips = 10;
    o.exposures_per_strip = 15;
    o.seed = 3;
  } else {
    throw std::invalid_argument("unknown preset \"" + name +
                                "\" (site1, site2, site3)");
  }
  o.name_prefix = name + "_";
  return o;
}

}  // namespace obsfm
