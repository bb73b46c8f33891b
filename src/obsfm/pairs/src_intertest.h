#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "obsfm/geometry/polygon.h"

namespace obsfm {

// What SRC-InterTest needs of an image.
struct FootprintInput {
  ConvexPolygon polygon;
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  // footprint centre
  Eigen::Vector3d camera_center = Eigen::Vector3d::Zero();
  double ground_z = 0.0;  // height of the plane the footprint lies on
  // Horizontal direction of the image's x axis (image right) on the ground:
  // the frame of the SOC envelopes. Zero: use east/north.
  Eigen::Vector2d image_right = Eigen::Vector2d::Zero();
  bool valid = false;
};

struct SrcInterTestOptions {
  // SDC: stop after this many consecutive non-intersections (T_I).
  int max_consecutive_misses = 8;
  // SDC on (the paper); off tests every other image (the exhaustive test).
  bool use_sdc = true;
  // SOC overlap ratio R_o (Eq. 4).
  double overlap_ratio = 0.5;
  // Safety cap on neighbours visited per image, so a degenerate block (all
  // images at one place) cannot make the search quadratic. Reported when hit.
  int max_neighbors = 5000;
  int num_threads = 0;

  void Check() const;  // throws std::invalid_argument
};

// An intersecting pair (i < j): the Full-TCN edge with the numbers the match
// graph needs. 16 bytes: a million-image block has ~10^8 of them.
struct CandidatePair {
  uint32_t i = 0;
  uint32_t j : 31 = 0;
  uint32_t soc : 1 = 0;  // passes SOC (Eq. 4): kept in the Reduced-TCN
  float area = 0;        // overlap area, m^2
  float angle_deg = 0;   // intersection angle (Section 3.1)
};
static_assert(sizeof(CandidatePair) == 16);

struct SrcInterTestResult {
  std::vector<CandidatePair> pairs;  // each pair once, in no set order
  uint64_t intersection_tests = 0;   // polygon tests computed, each pair once
  uint64_t neighbors_visited = 0;    // kd-tree neighbours looked at
  int images_capped = 0;             // searches stopped by max_neighbors
};

// Algorithm 1 of the paper. For each image, its neighbours are visited in
// ascending distance of footprint centres (nanoflann kd-tree, k grown
// geometrically so the work per image stays constant) and tested for
// footprint intersection until the SDC stops the search.
//
// Reading of the termination rule (Figure 2, Eq. 2-3): Q_1..Q_4 hold whether
// the latest test in each quadrant around the target centre (east/north
// axes; a neighbour at the same centre counts as quadrant 1) intersected; Q_5
// counts the zeros. The search stops when Q_5 = 4 after at least one
// intersection (every quadrant's latest neighbour misses; before the first
// intersection all four are zero by construction, which must not stop it),
// or when more than T_I tests in a row miss. A quadrant that is empty (block
// edge) stays 0, so edge images stop once the populated quadrants miss.
//
// Each unordered pair is tested once: a search reuses the result of the
// other image's finished search when that search reached it (its distance is
// below where that search stopped, or the pair is among its hits). Only two
// searches running at the same moment on two threads may both test a pair;
// the pair is then kept once.
//
// SOC (Eq. 4): the overlap's width and height must reach R_o times the width
// and height of the target footprint, both envelopes taken in the target's
// image-aligned ground frame (x along image_right). A pair is kept when this
// holds with either image as the target, so the result does not depend on
// which image's search found the pair.
SrcInterTestResult SrcInterTest(const std::vector<FootprintInput>& images,
                                const SrcInterTestOptions& options);

// Overlap of one pair: area, intersection angle and SOC, as SrcInterTest
// records them; area 0 when they do not intersect.
CandidatePair EvaluatePair(const std::vector<FootprintInput>& images,
                           uint32_t i, uint32_t j, double overlap_ratio);

}  // namespace obsfm
