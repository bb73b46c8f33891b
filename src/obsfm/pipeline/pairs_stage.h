#pragma once

#include <string>
#include <vector>

#include "obsfm/graph/match_graph.h"
#include "obsfm/pairs/spatial_pairs.h"
#include "obsfm/pairs/src_intertest.h"
#include "obsfm/priors/image_priors.h"

namespace obsfm {

enum class PairMethod {
  kMstExpansion,
  kMst,
  kReducedTcn,
  kFullTcn,
  kKnn,
  kExhaustive
};

// "mst-expansion", "mst", "reduced-tcn", "full-tcn", "knn", "exhaustive".
PairMethod ParsePairMethod(const std::string& name);  // std::invalid_argument
std::string PairMethodName(PairMethod method);
// Every method's name, as --method takes them.
std::vector<std::string> PairMethodNames();

struct PairSelectionOptions {
  PairMethod method = PairMethod::kMstExpansion;
  SrcInterTestOptions intertest;  // T_I = 8, R_o = 0.5
  MatchGraphOptions graph;        // R_w = 0.6, R_e = 3, alpha = 45, T_e = 1
  KnnPairOptions knn;             // COLMAP spatial matcher defaults
  // Beyond the paper: where SOC splits the block into parts that the
  // Full-TCN connects, the Full-TCN edges between those parts join the MST
  // (after every Reduced-TCN edge) and are expansion candidates, so that the
  // match graph stays connected. Off: the paper's graphs exactly.
  bool keep_connected = true;
  // `exhaustive` refuses larger blocks (n (n - 1) / 2 pairs).
  int exhaustive_max_images = 20000;

  void Check() const;  // throws std::invalid_argument
};

struct PairSelection {
  std::string method;
  std::vector<ImagePair> pairs;  // the selected method's pairs, sorted
  // The four TCN graphs, always computed (they cost little beyond the
  // intersection tests): weights over the Full-TCN and Reduced-TCN. The
  // Full-TCN edges are kept only when selected or drawn (small blocks).
  std::vector<GraphEdge> full_tcn, reduced_tcn, mst, mst_expansion;
  size_t full_tcn_pairs = 0;
  Components components;  // of the MST (with keep_connected: bridged)
  size_t reduced_tcn_components = 0;  // of the Reduced-TCN alone
  size_t bridging_edges = 0;  // Full-TCN edges between Reduced-TCN parts
  uint64_t intersection_tests = 0;
  uint64_t neighbors_visited = 0;
  int images_capped = 0;
  bool sdc = true;
  double time_intertest_s = 0, time_graph_s = 0, time_total_s = 0;
};

// Stage 2: SRC-InterTest over the footprints, the TCN graphs, and the
// selected method's pairs.
PairSelection SelectPairs(const PriorBlock& block,
                          const PairSelectionOptions& options);

// pairs.txt (COLMAP matches_importer format: "name1 name2" a line).
std::string PairsToText(const PriorBlock& block,
                        const std::vector<ImagePair>& pairs);
// pairs.json with the keys of docs/interfaces.md and the parameters used.
std::string PairsToJson(const PriorBlock& block, const PairSelection& selection,
                        const PairSelectionOptions& options);

// Writes pairs.txt, pairs.json, footprints.csv and the pictures into `out`.
void WritePairSelection(const PriorBlock& block, const PairSelection& selection,
                        const PairSelectionOptions& options,
                        const std::string& out);

}  // namespace obsfm
