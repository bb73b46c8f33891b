// Pair-selection scaling benchmark: simulates a five-camera oblique block
// (the site3 rig) of about --images images, then times footprints,
// SRC-InterTest and the match graphs. Prints one JSON line.
//   obsfm_bench_pairs --images 1000000 [--no-sdc] [--threads N]
#include <fmt/format.h>
#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <nlohmann/json.hpp>

#include "obsfm/pipeline/pairs_stage.h"
#include "obsfm/synthetic/flight_simulator.h"
#include "obsfm/util/timer.h"

int main(int argc, char** argv) {
  using namespace obsfm;
  CLI::App app{"Pair selection scaling benchmark"};
  int images = 1000;
  bool no_sdc = false;
  int threads = 0;
  app.add_option("--images", images, "approximate number of images")
      ->required();
  app.add_flag("--no-sdc", no_sdc, "exhaustive intersection test");
  app.add_option("--threads", threads, "threads (0 = all cores)");
  CLI11_PARSE(app, argc, argv);

  FlightPlanOptions plan = PaperSitePreset("site3");
  plan.origin_lat_lon.reset();  // local coordinates: no geodetic conversion
  const int exposures = std::max(1, images / 5);
  // A square block: strips x exposures with the site3 spacings (76.8 m
  // across, 42.7 m along).
  plan.strips = std::max(
      1, static_cast<int>(std::round(std::sqrt(exposures * 42.66 / 76.78))));
  plan.exposures_per_strip = std::max(1, exposures / plan.strips);

  Timer timer;
  const SimulatedFlight flight = SimulateFlight(plan);
  const double simulate_s = timer.ElapsedSeconds();
  timer.Restart();
  PriorOptions prior_options;
  prior_options.num_threads = threads;
  const PriorBlock block =
      BuildPriorBlock(flight.observed, flight.rig, prior_options);
  const double footprints_s = timer.ElapsedSeconds();

  PairSelectionOptions options;
  options.intertest.use_sdc = !no_sdc;
  options.intertest.num_threads = threads;
  const PairSelection s = SelectPairs(block, options);

  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const double n = static_cast<double>(block.images.size());
  nlohmann::ordered_json j;
  j["images"] = block.images.size();
  j["sdc"] = !no_sdc;
  j["intersection_tests"] = s.intersection_tests;
  j["tests_per_image"] = s.intersection_tests / n;
  j["full_tcn"] = s.full_tcn_pairs;
  j["reduced_tcn"] = s.reduced_tcn.size();
  j["mst_expansion"] = s.mst_expansion.size();
  j["components"] = s.components.sizes.size();
  j["simulate_s"] = simulate_s;
  j["footprints_s"] = footprints_s;
  j["intertest_s"] = s.time_intertest_s;
  j["graph_s"] = s.time_graph_s;
  j["total_s"] = footprints_s + s.time_total_s;
  j["us_per_image"] = 1e6 * (footprints_s + s.time_total_s) / n;
  j["intertest_us_per_image"] = 1e6 * s.time_intertest_s / n;
  j["peak_rss_mb"] = usage.ru_maxrss / 1024.0;
  fmt::print("{}\n", j.dump());
  return 0;
}
