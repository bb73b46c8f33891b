// One global bundle adjustment of a mapped model, as the mapper runs it, with
// Ceres' time split into setup, evaluation and linear solver: the profile of
// the mapper's most expensive step at any block size.
//   obsfm_bench_bundle_adjustment --model DIR [--solver dense|sparse|iterative]
//       [--threads N] [--iterations N] [--point-noise M] [--intrinsics]
// DIR is a COLMAP text model (obsfm map's sparse/). The points are displaced
// by Gaussian noise of --point-noise (model units) so that the adjustment
// has work to do; every registered image is variable, the first two fix the
// gauge.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <random>

#include "obsfm/io/colmap_model.h"
#include "obsfm/sfm/bundle_adjustment/bundle_adjustment.h"

namespace {

using namespace obsfm;

void DisplacePoints(double sigma, Reconstruction* rec) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<int64_t> ids;
  for (const auto& [id, point] : rec->points()) ids.push_back(id);
  std::sort(ids.begin(), ids.end());  // the same displacement every run
  for (const int64_t id : ids) {
    Eigen::Vector3d& xyz = rec->mutable_point(id).xyz;
    for (int k = 0; k < 3; ++k) xyz[k] += noise(rng);
  }
}

void UseSolver(const std::string& solver, BundleAdjustmentOptions* options) {
  if (solver == "dense") {
    options->max_images_dense = 1 << 30;
  } else if (solver == "sparse") {
    options->max_images_dense = 0;
    options->max_images_sparse = 1 << 30;
  } else if (solver == "iterative") {
    options->max_images_dense = 0;
    options->max_images_sparse = 0;
    options->max_mean_track_length_sparse = 0;
  } else if (solver != "auto") {
    throw std::invalid_argument("unknown solver " + solver);
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("one global bundle adjustment of a COLMAP text model");
  std::string model, solver = "auto";
  double point_noise = 0.01;
  bool intrinsics = false;
  BundleAdjustmentOptions options;
  options.max_num_iterations = 5;
  app.add_option("--model", model, "COLMAP text model folder")->required();
  app.add_option("--solver", solver, "auto, dense, sparse or iterative")
      ->capture_default_str();
  app.add_option("--threads", options.num_threads, "0: all cores")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--iterations", options.max_num_iterations)
      ->capture_default_str();
  app.add_option("--point-noise", point_noise, "model units")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--intrinsics", intrinsics, "refine focal length and k1 k2");
  CLI11_PARSE(app, argc, argv);
  try {
    UseSolver(solver, &options);
    Reconstruction rec = ReadColmapTextModel(model);
    DisplacePoints(point_noise, &rec);
    BundleAdjustmentConfig config;
    const std::vector<int64_t> ids = rec.RegisteredImageIds();
    if (ids.size() < 2) throw std::runtime_error("fewer than 2 images");
    config.variable_images.insert(ids.begin(), ids.end());
    config.gauge_image1 = ids[0];
    config.gauge_image2 = ids[1];
    config.refine_intrinsics = intrinsics;
    const BundleAdjustmentSummary s = BundleAdjust(options, config, &rec);
    fmt::print("{}\n{}\n", s.BriefReport(), s.times.Report());
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
  return 0;
}
