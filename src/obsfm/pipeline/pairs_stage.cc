#include "obsfm/pipeline/pairs_stage.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "obsfm/pipeline/priors_stage.h"
#include "obsfm/report/pair_figures.h"
#include "obsfm/util/error.h"
#include "obsfm/util/json_text.h"
#include "obsfm/util/text_file.h"
#include "obsfm/util/timer.h"

namespace fs = std::filesystem;

namespace obsfm {
namespace {

const std::pair<PairMethod, const char*> kMethodNames[] = {
    {PairMethod::kMstExpansion, "mst-expansion"},
    {PairMethod::kMst, "mst"},
    {PairMethod::kReducedTcn, "reduced-tcn"},
    {PairMethod::kFullTcn, "full-tcn"},
    {PairMethod::kKnn, "knn"},
    {PairMethod::kExhaustive, "exhaustive"}};

std::vector<ImagePair> EdgePairs(const std::vector<GraphEdge>& edges) {
  std::vector<ImagePair> pairs;
  pairs.reserve(edges.size());
  for (const auto& e : edges) pairs.emplace_back(e.i, e.j);
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

std::vector<FootprintInput> FootprintInputs(const PriorBlock& block) {
  std::vector<FootprintInput> inputs(block.images.size());
  for (size_t i = 0; i < inputs.size(); ++i) {
    const ImagePrior& image = block.images[i];
    FootprintInput& in = inputs[i];
    in.polygon = image.footprint.polygon;
    in.center = image.footprint.center;
    in.camera_center = image.pose.center;
    in.ground_z = block.ground_z;
    in.image_right = image.pose.WorldFromCam().col(0).head<2>();
    in.valid = image.footprint.valid;
  }
  return inputs;
}

// Priors that leave no pair are wrong (heights, attitude, ground
// elevation), not a block to report as done.
[[noreturn]] void ThrowNoPairs(const PriorBlock& block) {
  size_t invalid = 0;
  for (const ImagePrior& image : block.images) {
    if (!image.footprint.valid) ++invalid;
  }
  throw InputError(fmt::format(
      "the priors leave no overlapping pair among {} images ({} without a "
      "ground footprint: a camera at or below the ground elevation, or "
      "looking away from the ground); check the positions, attitude and "
      "ground elevation (--ground-elevation, the rig's ground_elevation)",
      block.images.size(), invalid));
}

}  // namespace

PairMethod ParsePairMethod(const std::string& name) {
  for (const auto& [method, text] : kMethodNames) {
    if (name == text) return method;
  }
  throw std::invalid_argument("unknown pair selection method \"" + name + "\"");
}

std::vector<std::string> PairMethodNames() {
  std::vector<std::string> names;
  for (const auto& [method, text] : kMethodNames) names.push_back(text);
  return names;
}

std::string PairMethodName(PairMethod method) {
  for (const auto& [m, text] : kMethodNames) {
    if (m == method) return text;
  }
  return "?";
}

void PairSelectionOptions::Check() const {
  intertest.Check();
  graph.Check();
  knn.Check();
  if (exhaustive_max_images < 2) {
    throw std::invalid_argument("exhaustive_max_images must be >= 2");
  }
}

PairSelection SelectPairs(const PriorBlock& block,
                          const PairSelectionOptions& options) {
  options.Check();
  Timer total;
  const uint32_t n = static_cast<uint32_t>(block.images.size());
  if (options.method == PairMethod::kExhaustive &&
      n > static_cast<uint32_t>(options.exhaustive_max_images)) {
    throw std::invalid_argument(fmt::format(
        "--method exhaustive is limited to {} images ({} given: {} pairs); "
        "use mst-expansion",
        options.exhaustive_max_images, n,
        static_cast<uint64_t>(n) * (n - 1) / 2));
  }
  PairSelection s;
  s.method = PairMethodName(options.method);
  s.sdc = options.intertest.use_sdc;

  Timer timer;
  const std::vector<FootprintInput> inputs = FootprintInputs(block);
  SrcInterTestResult candidates = SrcInterTest(inputs, options.intertest);
  s.intersection_tests = candidates.intersection_tests;
  s.neighbors_visited = candidates.neighbors_visited;
  s.images_capped = candidates.images_capped;
  if (s.images_capped > 0) {
    spdlog::warn(
        "{} image(s) overlap more than {} others: their searches stopped there",
        s.images_capped, options.intertest.max_neighbors);
  }
  s.time_intertest_s = timer.ElapsedSeconds();

  timer.Restart();
  s.full_tcn_pairs = candidates.pairs.size();
  if (options.method == PairMethod::kFullTcn || n <= kFigureMaxImages) {
    s.full_tcn = WeightEdges(candidates.pairs, options.graph.weight_ratio);
  }
  s.reduced_tcn = WeightEdges(candidates.pairs, options.graph.weight_ratio,
                              /*soc_only=*/true);
  // The forest of the Reduced-TCN has its components (far fewer edges).
  std::vector<GraphEdge> reduced_forest =
      MaximumSpanningForest(n, s.reduced_tcn);
  const Components reduced_parts = ConnectedComponents(n, reduced_forest);
  s.reduced_tcn_components = reduced_parts.sizes.size();
  std::vector<GraphEdge> bridging;
  if (options.keep_connected && s.reduced_tcn_components > 1) {
    double area_max = 0;
    for (const auto& p : candidates.pairs) {
      if (p.soc) area_max = std::max<double>(area_max, p.area);
    }
    std::vector<CandidatePair> between;
    for (const auto& p : candidates.pairs) {
      if (reduced_parts.label[p.i] != reduced_parts.label[p.j]) {
        between.push_back(p);
      }
    }
    bridging =
        WeightEdges(between, options.graph.weight_ratio, false, area_max);
  }
  std::vector<CandidatePair>().swap(candidates.pairs);
  s.bridging_edges = bridging.size();
  // Kruskal again over the forest (all of its edges stay) and the bridges.
  s.mst = bridging.empty() ? std::move(reduced_forest)
                           : MaximumSpanningForest(n, reduced_forest, bridging);
  std::vector<Eigen::Vector2d> positions(n);
  for (uint32_t i = 0; i < n; ++i)
    positions[i] = block.images[i].footprint.center;
  const std::vector<GraphEdge>* expansion_candidates = &s.reduced_tcn;
  std::vector<GraphEdge> with_bridges;
  if (!bridging.empty()) {
    with_bridges = s.reduced_tcn;
    with_bridges.insert(with_bridges.end(), bridging.begin(), bridging.end());
    expansion_candidates = &with_bridges;
  }
  s.mst_expansion =
      MstExpansion(positions, *expansion_candidates, s.mst, options.graph);
  s.components = ConnectedComponents(n, s.mst);
  s.time_graph_s = timer.ElapsedSeconds();

  switch (options.method) {
    case PairMethod::kMstExpansion:
      s.pairs = EdgePairs(s.mst_expansion);
      break;
    case PairMethod::kMst:
      s.pairs = EdgePairs(s.mst);
      break;
    case PairMethod::kReducedTcn:
      s.pairs = EdgePairs(s.reduced_tcn);
      break;
    case PairMethod::kFullTcn:
      s.pairs = EdgePairs(s.full_tcn);
      break;
    case PairMethod::kKnn: {
      std::vector<Eigen::Vector3d> gnss(n);
      for (uint32_t i = 0; i < n; ++i) gnss[i] = block.images[i].gnss_position;
      s.pairs = KnnPairs(gnss, options.knn);
      break;
    }
    case PairMethod::kExhaustive:
      s.pairs = ExhaustivePairs(n);
      break;
  }
  if (n >= 2 && s.pairs.empty()) ThrowNoPairs(block);
  s.time_total_s = total.ElapsedSeconds();
  return s;
}

std::string PairsToText(const PriorBlock& block,
                        const std::vector<ImagePair>& pairs) {
  std::string out;
  out.reserve(pairs.size() * 48);
  for (const auto& [i, j] : pairs) {
    out += block.images[i].name;
    out += ' ';
    out += block.images[j].name;
    out += '\n';
  }
  return out;
}

std::string PairsToJson(const PriorBlock& block, const PairSelection& s,
                        const PairSelectionOptions& options) {
  nlohmann::ordered_json j;
  const size_t n = block.images.size();
  j["images"] = n;
  j["intersection_tests"] = s.intersection_tests;
  j["method"] = s.method;
  j["pairs"] = s.pairs.size();
  j["by_method"] = {{"full_tcn", s.full_tcn_pairs},
                    {"reduced_tcn", s.reduced_tcn.size()},
                    {"mst", s.mst.size()},
                    {"mst_expansion", s.mst_expansion.size()}};
  j["components"] = s.components.sizes.size();
  j["time_s"] = s.time_total_s;
  j["component_sizes"] = s.components.sizes;
  std::vector<std::string> isolated;
  for (size_t i = 0; i < n && isolated.size() < 1000; ++i) {
    if (s.components.sizes[s.components.label[i]] == 1) {
      isolated.push_back(block.images[i].name);
    }
  }
  j["isolated_images"] = isolated;
  j["reduced_tcn_components"] = s.reduced_tcn_components;
  j["bridging_edges"] = s.bridging_edges;
  j["keep_connected"] = options.keep_connected;
  j["sdc"] = s.sdc;
  j["tests_per_image"] =
      n ? static_cast<double>(s.intersection_tests) / n : 0.0;
  j["neighbors_visited"] = s.neighbors_visited;
  j["images_capped"] = s.images_capped;
  j["invalid_footprints"] = block.NumInvalidFootprints();
  j["timings_s"] = {{"intersection_tests", s.time_intertest_s},
                    {"match_graph", s.time_graph_s}};
  j["parameters"] = {{"T_I", options.intertest.max_consecutive_misses},
                     {"R_o", options.intertest.overlap_ratio},
                     {"R_w", options.graph.weight_ratio},
                     {"R_e", options.graph.eigenvalue_ratio},
                     {"alpha_deg", options.graph.expansion_angle_deg},
                     {"T_e", options.graph.expansion_threshold},
                     {"knn_max_num_neighbors", options.knn.max_num_neighbors},
                     {"knn_max_distance_m", options.knn.max_distance}};
  return JsonText(j) + "\n";
}

void WritePairSelection(const PriorBlock& block, const PairSelection& s,
                        const PairSelectionOptions& options,
                        const std::string& out) {
  const fs::path dir(out);
  WriteFileAtomically((dir / "pairs.txt").string(),
                      PairsToText(block, s.pairs));
  WriteFileAtomically((dir / "pairs.json").string(),
                      PairsToJson(block, s, options));
  WriteFileAtomically((dir / "footprints.csv").string(),
                      FootprintsToCsv(block));
  if (block.images.size() > kFigureMaxImages) {
    spdlog::info("no figures for more than {} images", kFigureMaxImages);
    return;
  }
  WriteFootprintsSvg(block, (dir / "footprints.svg").string());
  const std::pair<const char*, const std::vector<GraphEdge>*> graphs[] = {
      {"full_tcn", &s.full_tcn},
      {"reduced_tcn", &s.reduced_tcn},
      {"mst", &s.mst},
      {"mst_expansion", &s.mst_expansion}};
  for (const auto& [name, edges] : graphs) {
    WriteGraphSvg(block, *edges,
                  fmt::format("{}: {} pairs", name, edges->size()),
                  (dir / fmt::format("graph_{}.svg", name)).string());
    WriteWeightMatrixPng(block.images.size(), *edges,
                         (dir / fmt::format("weights_{}.png", name)).string());
  }
  if (options.method == PairMethod::kKnn ||
      (options.method == PairMethod::kExhaustive && s.pairs.size() <= 200000)) {
    std::vector<GraphEdge> edges;
    for (const auto& [i, j] : s.pairs) edges.push_back({i, j, 1.0f});
    WriteGraphSvg(block, edges,
                  fmt::format("{}: {} pairs", s.method, edges.size()),
                  (dir / fmt::format("graph_{}.svg", s.method)).string());
  }
}

}  // namespace obsfm
