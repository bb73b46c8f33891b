// Renders a synthetic oblique five-camera block with ground truth:
// images/, pos.csv (noisy), rig.json (nominal), truth.csv, truth_rig.json,
// gcp_list.txt; truth_motion.csv with a rolling shutter (--readout-ms).
//   obsfm_render_block --out /tmp/block --strips 3 --exposures 6
#include <fmt/format.h>

#include <CLI/CLI.hpp>

#include "obsfm/synthetic/synthetic_block.h"

int main(int argc, char** argv) {
  using namespace obsfm;
  CLI::App app{"Renders a synthetic oblique UAV block with ground truth"};
  SyntheticBlockOptions o;
  std::string out;
  app.add_option("--out", out, "output folder")->required();
  app.add_option("--width", o.image_width)->capture_default_str();
  app.add_option("--height", o.image_height)->capture_default_str();
  app.add_option("--strips", o.strips)->capture_default_str();
  app.add_option("--exposures", o.exposures_per_strip, "exposures per strip")
      ->capture_default_str();
  app.add_option("--flight-height", o.flight_height_m)->capture_default_str();
  app.add_option("--forward-overlap", o.forward_overlap)->capture_default_str();
  app.add_option("--side-overlap", o.side_overlap)->capture_default_str();
  app.add_option("--oblique-angle", o.oblique_angle_deg)->capture_default_str();
  app.add_flag("--nadir-only", o.nadir_only,
               "one nadir camera instead of the five-camera rig");
  app.add_option("--nadir-focal-mm", o.nadir_focal_mm)->capture_default_str();
  app.add_option("--sensor-width-mm", o.sensor_width_mm)->capture_default_str();
  app.add_option("--k1", o.nadir_k1, "nadir lens distortion")
      ->capture_default_str();
  app.add_option("--k2", o.nadir_k2)->capture_default_str();
  app.add_option("--k3", o.nadir_k3)->capture_default_str();
  app.add_option("--attitude-wobble", o.attitude_wobble_deg,
                 "true attitude noise sigma, degrees")
      ->capture_default_str();
  app.add_option("--position-jitter", o.position_jitter_m,
                 "true position noise sigma, metres (irregular flight)")
      ->capture_default_str();
  app.add_option("--rig-focal-error", o.rig_focal_error,
                 "the rig file's focal lengths off by this share")
      ->capture_default_str();
  app.add_flag("--rig-distortion", o.rig_distortion,
               "the rig file carries the true distortion (factory "
               "calibration)");
  app.add_option("--readout-ms", o.readout_ms,
                 "rolling shutter: the frame readout time (0: global shutter)")
      ->capture_default_str();
  app.add_option("--ground-speed", o.ground_speed_m_s,
                 "with a rolling shutter: the speed along the strips, m/s")
      ->capture_default_str();
  app.add_option("--turn-rate", o.turn_rate_deg_s,
                 "with a rolling shutter: the turn rate sigma, deg/s")
      ->capture_default_str();
  app.add_option("--noise", o.noise_sigma, "sensor noise, grey levels")
      ->capture_default_str();
  app.add_option("--lighting-jitter", o.lighting_jitter)->capture_default_str();
  app.add_option("--gcps", o.gcp_count)->capture_default_str();
  app.add_option("--relief", o.scene.relief_m)->capture_default_str();
  app.add_option("--building-probability", o.scene.building_probability)
      ->capture_default_str();
  app.add_option("--seed", o.seed)->capture_default_str();
  app.add_option("--threads", o.num_threads)->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    const SyntheticBlock b = RenderSyntheticBlock(o, out);
    fmt::print(
        "{} images, {} triangles ({} buildings), {} GCPs ({} observations), "
        "{:.1f} s\n",
        b.num_images, b.num_triangles, b.num_buildings, b.num_gcps,
        b.num_gcp_observations, b.time_s);
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
  return 0;
}
