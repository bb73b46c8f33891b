#include "obsfm/pipeline/pairs_stage.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <set>

#include "obsfm/pipeline/priors_stage.h"
#include "obsfm/synthetic/flight_simulator.h"
#include "obsfm/util/error.h"
#include "obsfm/util/text_file.h"

namespace obsfm {
namespace {

using EdgeSet = std::set<std::pair<uint32_t, uint32_t>>;

EdgeSet Edges(const std::vector<GraphEdge>& edges) {
  EdgeSet out;
  for (const auto& e : edges) out.emplace(e.i, e.j);
  return out;
}

PriorBlock Preset(const std::string& name) {
  PriorsInput input;
  input.pos_path =
      std::string(OBSFM_SOURCE_DIR) + "/tools/data/" + name + "/pos.csv";
  input.rig_path =
      std::string(OBSFM_SOURCE_DIR) + "/tools/data/" + name + "/rig.json";
  return LoadPriors(input);
}

// A ground elevation above every camera leaves no footprint and no pair:
// an error that says why, not a block of zero pairs reported as done.
TEST(SelectPairs, PriorsThatLeaveNoPairAreAnError) {
  PriorsInput input;
  input.pos_path = std::string(OBSFM_SOURCE_DIR) + "/tools/data/site1/pos.csv";
  input.rig_path = std::string(OBSFM_SOURCE_DIR) + "/tools/data/site1/rig.json";
  input.options.ground_elevation = 5000.0;
  const PriorBlock block = LoadPriors(input);
  try {
    SelectPairs(block, {});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fmt::format(
                  "no overlapping pair among {} images ({} without a ground "
                  "footprint",
                  block.images.size(), block.images.size())),
              std::string::npos)
        << e.what();
  }
}

class PaperPresets : public ::testing::TestWithParam<const char*> {};

// On the shipped presets: SDC finds every Reduced-TCN pair of the exhaustive
// test and no pair that does not intersect; what it misses of the Full-TCN
// are far slivers that SOC would drop (a property of the early stop). The
// match graph connects every image with about two pairs per image.
TEST_P(PaperPresets, SdcRecallAndGraphShape) {
  const PriorBlock block = Preset(GetParam());
  const size_t n = block.images.size();
  PairSelectionOptions options;
  const PairSelection sdc = SelectPairs(block, options);
  options.intertest.use_sdc = false;
  const PairSelection all = SelectPairs(block, options);

  EXPECT_EQ(Edges(sdc.reduced_tcn), Edges(all.reduced_tcn));
  const EdgeSet sdc_full = Edges(sdc.full_tcn), all_full = Edges(all.full_tcn);
  size_t found = 0;
  for (const auto& e : sdc_full) {
    EXPECT_TRUE(all_full.count(e));
    found += all_full.count(e);
  }
  const double recall = static_cast<double>(found) / all_full.size();
  std::printf(
      "%s: %zu images, tests %llu (SDC) vs %llu (exhaustive); full-tcn %zu "
      "(recall %.4f), reduced-tcn %zu, mst %zu, mst-expansion %zu\n",
      GetParam(), n, static_cast<unsigned long long>(sdc.intersection_tests),
      static_cast<unsigned long long>(all.intersection_tests), all_full.size(),
      recall, sdc.reduced_tcn.size(), sdc.mst.size(), sdc.mst_expansion.size());
  EXPECT_GE(recall, 0.90);
  EXPECT_LT(sdc.intersection_tests * 3, all.intersection_tests);

  EXPECT_LT(sdc.reduced_tcn.size(), 0.6 * all_full.size());
  EXPECT_EQ(sdc.mst.size(), n - 1);
  EXPECT_EQ(sdc.components.sizes.size(), 1u);
  EXPECT_GT(sdc.mst_expansion.size(), 1.4 * n);
  EXPECT_LT(sdc.mst_expansion.size(), 2.5 * n);
  // MST-Expansion holds the MST and only Reduced-TCN or bridging edges.
  const EdgeSet expansion = Edges(sdc.mst_expansion);
  for (const auto& e : Edges(sdc.mst)) EXPECT_TRUE(expansion.count(e));
  for (const auto& e : expansion) EXPECT_TRUE(all_full.count(e));
  EXPECT_EQ(sdc.pairs.size(), sdc.mst_expansion.size());
}

INSTANTIATE_TEST_SUITE_P(PairsStage, PaperPresets,
                         ::testing::Values("site1", "site2", "site3"));

// Random irregular flights with the five-camera rig: exposures scattered
// over 1.5 km, random headings, heights 120-220 m, attitude noise.
TEST(PairsStage, SdcRecallOnRandomIrregularFlights) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> pos(-750, 750), heading(0, 360),
      height(120, 220), tilt(-5, 5);
  const Rig rig = SimulateFlight(PaperSitePreset("site3")).rig;
  for (int trial = 0; trial < 3; ++trial) {
    PosData pos_data;
    for (int e = 0; e < 120; ++e) {
      const Eigen::Vector3d p(pos(rng), pos(rng), 30 + height(rng));
      const Eigen::Vector3d a(heading(rng), tilt(rng), tilt(rng));
      for (const RigCamera& camera : rig.cameras) {
        PosRecord r;
        r.image = fmt::format("e{}_{}.jpg", e, camera.id);
        r.position = p;
        r.attitude = AttitudeKind::kPlatformYpr;
        r.angles = a;
        r.camera = camera.id;
        pos_data.records.push_back(r);
      }
    }
    const PriorBlock block = BuildPriorBlock(pos_data, rig, {});
    PairSelectionOptions options;
    const PairSelection sdc = SelectPairs(block, options);
    options.intertest.use_sdc = false;
    const PairSelection all = SelectPairs(block, options);
    const EdgeSet sdc_full = Edges(sdc.full_tcn),
                  all_full = Edges(all.full_tcn);
    const EdgeSet sdc_reduced = Edges(sdc.reduced_tcn),
                  all_reduced = Edges(all.reduced_tcn);
    size_t found_full = 0, found_reduced = 0;
    for (const auto& e : sdc_full) {
      EXPECT_TRUE(all_full.count(e));
      found_full += all_full.count(e);
    }
    for (const auto& e : sdc_reduced) found_reduced += all_reduced.count(e);
    const double recall_full = double(found_full) / all_full.size();
    const double recall_reduced = double(found_reduced) / all_reduced.size();
    std::printf(
        "random flight %d: full-tcn %zu (SDC recall %.4f), reduced-tcn %zu "
        "(SDC recall %.4f)\n",
        trial, all_full.size(), recall_full, all_reduced.size(),
        recall_reduced);
    EXPECT_GE(recall_full, 0.95);
    EXPECT_GE(recall_reduced, 0.995);
  }
}

TEST(PairsStage, PaperGraphsMayLeaveSocSplitsApart) {
  // Site 1's single side-tilted camera flown serpentine: neighbouring strips
  // diverge, and their overlap fails SOC.
  const PriorBlock block = Preset("site1");
  PairSelectionOptions options;
  options.keep_connected = false;
  const PairSelection paper = SelectPairs(block, options);
  EXPECT_GT(paper.reduced_tcn_components, 1u);
  EXPECT_EQ(paper.components.sizes.size(), paper.reduced_tcn_components);
  EXPECT_EQ(paper.bridging_edges, 0u);
  options.keep_connected = true;
  const PairSelection joined = SelectPairs(block, options);
  EXPECT_EQ(joined.components.sizes.size(), 1u);
  EXPECT_GT(joined.bridging_edges, 0u);
}

TEST(PairsStage, TwoSeparateBlocksGiveTwoComponents) {
  FlightPlanOptions plan = PaperSitePreset("site3");
  plan.origin_lat_lon.reset();
  plan.strips = 2;
  plan.exposures_per_strip = 5;
  SimulatedFlight a = SimulateFlight(plan);
  plan.name_prefix = "far_";
  SimulatedFlight b = SimulateFlight(plan);
  for (auto& r : b.observed.records) r.position.x() += 20000;
  a.observed.records.insert(a.observed.records.end(),
                            b.observed.records.begin(),
                            b.observed.records.end());
  const PriorBlock block = BuildPriorBlock(a.observed, a.rig, {});
  const PairSelection s = SelectPairs(block, {});
  EXPECT_EQ(s.components.sizes, (std::vector<uint32_t>{50, 50}));
  EXPECT_EQ(s.mst.size(), 98u);
}

TEST(PairsStage, MethodsAndOutputs) {
  const PriorBlock block = Preset("site3");
  PairSelectionOptions options;
  for (const char* name : {"mst-expansion", "mst", "reduced-tcn", "full-tcn",
                           "knn", "exhaustive"}) {
    options.method = ParsePairMethod(name);
    EXPECT_EQ(PairMethodName(options.method), name);
    const PairSelection s = SelectPairs(block, options);
    EXPECT_FALSE(s.pairs.empty()) << name;
    EXPECT_TRUE(std::is_sorted(s.pairs.begin(), s.pairs.end()));
    if (std::string(name) == "exhaustive") {
      EXPECT_EQ(s.pairs.size(), 750u * 749 / 2);
    }
    if (std::string(name) == "full-tcn") {
      EXPECT_EQ(s.pairs.size(), s.full_tcn_pairs);
    }
  }
  EXPECT_THROW(ParsePairMethod("fastest"), std::invalid_argument);
  options.method = PairMethod::kExhaustive;
  options.exhaustive_max_images = 100;
  EXPECT_THROW(SelectPairs(block, options), std::invalid_argument);

  options = PairSelectionOptions();
  const PairSelection s = SelectPairs(block, options);
  const auto dir = std::filesystem::temp_directory_path() / "obsfm_pairs_stage";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  WritePairSelection(block, s, options, dir.string());
  const TextFile text = TextFile::Read((dir / "pairs.txt").string());
  ASSERT_EQ(text.lines.size(), s.pairs.size());
  EXPECT_EQ(text.lines[0], block.images[s.pairs[0].first].name + " " +
                               block.images[s.pairs[0].second].name);
  const auto json = nlohmann::json::parse([&] {
    std::string all;
    for (const auto& l : TextFile::Read((dir / "pairs.json").string()).lines)
      all += l + "\n";
    return all;
  }());
  EXPECT_EQ(json["images"], 750);
  EXPECT_EQ(json["method"], "mst-expansion");
  EXPECT_EQ(json["pairs"], s.pairs.size());
  EXPECT_EQ(json["intersection_tests"], s.intersection_tests);
  EXPECT_EQ(json["by_method"]["full_tcn"], s.full_tcn_pairs);
  EXPECT_EQ(json["by_method"]["reduced_tcn"], s.reduced_tcn.size());
  EXPECT_EQ(json["by_method"]["mst"], 749);
  EXPECT_EQ(json["by_method"]["mst_expansion"], s.mst_expansion.size());
  EXPECT_EQ(json["components"], 1);
  EXPECT_TRUE(json["time_s"].is_number());
  for (const char* figure :
       {"footprints.svg", "graph_mst_expansion.svg", "graph_full_tcn.svg",
        "weights_mst.png", "weights_reduced_tcn.png", "footprints.csv"}) {
    EXPECT_GT(std::filesystem::file_size(dir / figure), 1000u) << figure;
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace obsfm
