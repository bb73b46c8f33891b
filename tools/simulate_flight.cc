// Writes a simulated lawnmower flight: pos.csv (noisy POS), truth.csv (exact
// poses) and rig.json, from a paper preset or a custom plan.
//   obsfm_simulate_flight --preset site3 --out tools/data/site3
//   obsfm_simulate_flight --rig my_rig.json --height 120 --strips 10 ...
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <filesystem>

#include "obsfm/synthetic/flight_simulator.h"
#include "obsfm/util/error.h"
#include "obsfm/util/timer.h"

int main(int argc, char** argv) {
  using namespace obsfm;
  CLI::App app{
      "Simulates a lawnmower UAV flight: POS file, truth and rig file"};
  std::string preset, rig_path, out;
  std::optional<double> height, forward, side, heading, ground, sigma_xy,
      sigma_z, sigma_att, wobble;
  std::optional<int> strips, per_strip;
  std::optional<uint64_t> seed;
  std::vector<double> origin;
  bool local = false;
  app.add_option("--preset", preset, "site1, site2 or site3 (paper Table 1)")
      ->check(CLI::IsMember({"site1", "site2", "site3"}));
  app.add_option("--rig", rig_path, "rig file for a custom plan")
      ->check(CLI::ExistingFile);
  app.add_option("--out", out, "output folder")->required();
  app.add_option("--height", height, "flight height above ground, m");
  app.add_option("--forward-overlap", forward, "0..1");
  app.add_option("--side-overlap", side, "0..1");
  app.add_option("--strips", strips, "number of strips");
  app.add_option("--exposures-per-strip", per_strip, "exposures per strip");
  app.add_option("--heading", heading, "heading of the first strip, degrees");
  app.add_option("--ground-elevation", ground, "ground elevation, m");
  app.add_option("--sigma-xy", sigma_xy, "GNSS horizontal noise, m");
  app.add_option("--sigma-z", sigma_z, "GNSS vertical noise, m");
  app.add_option("--sigma-attitude", sigma_att, "IMU noise per angle, degrees");
  app.add_option("--wobble", wobble, "true attitude deviation, degrees");
  app.add_option("--seed", seed, "random seed");
  app.add_option("--origin", origin, "lat lon of the block centre")
      ->expected(2);
  app.add_flag("--local", local, "write x/y/z instead of lat/lon/alt");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  }
  try {
    FlightPlanOptions plan;
    if (!preset.empty()) plan = PaperSitePreset(preset);
    if (!rig_path.empty()) plan.rig = ReadRigFile(rig_path);
    if (plan.rig.cameras.empty()) {
      throw InputError("give --preset or --rig");
    }
    if (height) plan.flight_height = *height;
    if (forward) plan.forward_overlap = *forward;
    if (side) plan.side_overlap = *side;
    if (strips) plan.strips = *strips;
    if (per_strip) plan.exposures_per_strip = *per_strip;
    if (heading) plan.strip_heading = *heading;
    if (ground) plan.ground_elevation = *ground;
    if (sigma_xy) plan.sigma_xy = *sigma_xy;
    if (sigma_z) plan.sigma_z = *sigma_z;
    if (sigma_att) plan.sigma_attitude_deg = *sigma_att;
    if (wobble) plan.attitude_wobble_deg = *wobble;
    if (seed) plan.seed = *seed;
    if (origin.size() == 2)
      plan.origin_lat_lon = Eigen::Vector2d(origin[0], origin[1]);
    if (local) plan.origin_lat_lon.reset();

    Timer timer;
    const SimulatedFlight flight = SimulateFlight(plan);
    std::filesystem::create_directories(out);
    WritePosFile(flight.observed, out + "/pos.csv");
    WritePosFile(flight.truth, out + "/truth.csv");
    WriteRigFile(flight.rig, out + "/rig.json");
    fmt::print(
        "{} images ({} strips x {} exposures x {} cameras), spacing {:.2f} m "
        "forward, {:.2f} m side, written to {} in {:.2f} s\n",
        flight.NumImages(), plan.strips, plan.exposures_per_strip,
        flight.rig.cameras.size(), flight.forward_spacing, flight.side_spacing,
        out, timer.ElapsedSeconds());
  } catch (const InputError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
  return 0;
}
