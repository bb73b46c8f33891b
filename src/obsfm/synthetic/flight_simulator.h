#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>

#include "obsfm/priors/pos_reader.h"
#include "obsfm/priors/rig.h"

namespace obsfm {

// A lawnmower (serpentine) block flown at constant height over flat ground.
struct FlightPlanOptions {
  Rig rig;                       // cameras and mounts; ground set from below
  double flight_height = 100.0;  // above ground, metres
  double forward_overlap = 0.8;  // of the reference camera's footprint
  double side_overlap = 0.6;
  // The camera whose level-flight footprint sets the spacings (index).
  int reference_camera = 0;
  int strips = 5;
  int exposures_per_strip = 20;
  double strip_heading = 90.0;    // degrees clockwise from north, first strip
  double ground_elevation = 0.0;  // in the output frame (altitude or z)
  // Geodetic output (lat/lon/alt) around this origin; local x/y/z if unset.
  std::optional<Eigen::Vector2d> origin_lat_lon;
  // True platform attitude: heading of the strip plus N(0, wobble) on yaw,
  // pitch and roll, degrees.
  double attitude_wobble_deg = 0.0;
  // True positions off the plan by N(0, jitter) on each axis, metres (an
  // irregular flight; drawn only when > 0).
  double position_jitter_m = 0.0;
  // Measurement noise of the written POS file.
  double sigma_xy = 0.0;            // GNSS horizontal, metres
  double sigma_z = 0.0;             // GNSS vertical, metres
  double sigma_attitude_deg = 0.0;  // IMU, on each angle
  // Capture times (POS column `time`): flown at this ground speed (m/s),
  // with turn_time_s between strips; 0: no times written.
  double ground_speed_m_s = 0.0;
  double turn_time_s = 20.0;
  std::string name_prefix = "s";
  uint64_t seed = 1;

  void Check() const;  // throws std::invalid_argument
};

struct SimulatedFlight {
  Rig rig;           // with ground_elevation
  PosData truth;     // exact positions and platform attitude
  PosData observed;  // with GNSS and IMU noise (what a flight log gives)
  double forward_spacing = 0.0;  // metres between exposures
  double side_spacing = 0.0;     // metres between strips
  int NumImages() const { return static_cast<int>(truth.records.size()); }
};

// Images are named PREFIX<strip>_<exposure>_<camera id>.jpg; rig cameras get
// the image_pattern "*_<id>.jpg" and the POS file a camera column.
SimulatedFlight SimulateFlight(const FlightPlanOptions& options);

// The paper's three test sites (Table 1): "site1", "site2", "site3".
// Throws std::invalid_argument for another name.
FlightPlanOptions PaperSitePreset(const std::string& name);

}  // namespace obsfm
