#include "obsfm/sfm/global/rotation_averaging.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <numeric>
#include <set>
#include <stdexcept>

#include "obsfm/util/graph_bridges.h"
#include "obsfm/util/threading.h"
#include "obsfm/util/timer.h"
#include "obsfm/util/union_find.h"

namespace obsfm {
namespace {

constexpr double kDeg = M_PI / 180;

// Angle-axis of cam2_from_cam1^-1 * q2 * q1^-1 over sigma: zero when the
// absolute rotations (Ceres order w, x, y, z) reproduce the relative one.
struct RelativeRotationCost {
  RelativeRotationCost(const Eigen::Quaterniond& cam2_from_cam1, double scale)
      : inverse{cam2_from_cam1.w(), -cam2_from_cam1.x(), -cam2_from_cam1.y(),
                -cam2_from_cam1.z()},
        scale(scale) {}

  template <typename T>
  bool operator()(const T* q1, const T* q2, T* residual) const {
    const T q1_inverse[4] = {q1[0], -q1[1], -q1[2], -q1[3]};
    T q21[4], error[4];
    ceres::QuaternionProduct(q2, q1_inverse, q21);
    const T rel[4] = {T(inverse[0]), T(inverse[1]), T(inverse[2]),
                      T(inverse[3])};
    ceres::QuaternionProduct(rel, q21, error);
    ceres::QuaternionToAngleAxis(error, residual);
    for (int k = 0; k < 3; ++k) residual[k] *= T(scale);
    return true;
  }

  double inverse[4];
  double scale;
};

// Angle-axis of prior^-1 * q over sigma.
struct RotationPriorCost {
  RotationPriorCost(const Eigen::Quaterniond& prior, double scale)
      : inverse{prior.w(), -prior.x(), -prior.y(), -prior.z()}, scale(scale) {}

  template <typename T>
  bool operator()(const T* q, T* residual) const {
    const T p[4] = {T(inverse[0]), T(inverse[1]), T(inverse[2]), T(inverse[3])};
    T error[4];
    ceres::QuaternionProduct(p, q, error);
    ceres::QuaternionToAngleAxis(error, residual);
    for (int k = 0; k < 3; ++k) residual[k] *= T(scale);
    return true;
  }

  double inverse[4];
  double scale;
};

// Dense indices of the images in the relative rotations.
struct ViewGraph {
  std::vector<int64_t> ids;
  std::map<int64_t, size_t> index;

  explicit ViewGraph(const std::vector<RelativeRotation>& relative) {
    for (const RelativeRotation& r : relative) {
      for (const int64_t id : {r.image_id1, r.image_id2}) {
        if (index.emplace(id, ids.size()).second) ids.push_back(id);
      }
    }
  }
};

// Per relative rotation: 0 when a triangle of kept edges through it closes
// within cycle_max_deg, 1 when it is in no triangle, 2 when every triangle
// through it fails to close.
std::vector<int> TriangleSupport(const ViewGraph& graph,
                                 const std::vector<RelativeRotation>& relative,
                                 const std::vector<bool>& kept,
                                 double cycle_max_deg) {
  const size_t n = graph.ids.size();
  // Per image: neighbour -> edge.
  std::vector<std::map<size_t, size_t>> adjacent(n);
  for (size_t e = 0; e < relative.size(); ++e) {
    if (!kept[e]) continue;
    const size_t a = graph.index.at(relative[e].image_id1),
                 b = graph.index.at(relative[e].image_id2);
    adjacent[a].emplace(b, e);
    adjacent[b].emplace(a, e);
  }
  // to_from_from of an edge, either way round.
  auto rotation = [&](size_t e, size_t from) {
    const RelativeRotation& r = relative[e];
    return graph.index.at(r.image_id1) == from ? r.cam2_from_cam1
                                               : r.cam2_from_cam1.conjugate();
  };
  std::vector<int> support(relative.size(), 1);
  for (size_t e = 0; e < relative.size(); ++e) {
    if (!kept[e]) continue;
    size_t a = graph.index.at(relative[e].image_id1),
           b = graph.index.at(relative[e].image_id2);
    if (adjacent[a].size() > adjacent[b].size()) std::swap(a, b);
    bool confirmed = false, refuted = false;
    for (const auto& [k, ak] : adjacent[a]) {
      auto kb = adjacent[b].find(k);
      if (k == b || kb == adjacent[b].end()) continue;
      const Eigen::Quaterniond via_k =
          rotation(kb->second, k) * rotation(ak, a);
      const double deg = RotationAngleDeg(rotation(e, a).conjugate() * via_k);
      (deg <= cycle_max_deg ? confirmed : refuted) = true;
      if (confirmed) break;
    }
    support[e] = confirmed ? 0 : refuted ? 2 : 1;
  }
  return support;
}

// Initial rotations: priors where given, the rest along a maximum spanning
// tree of the kept relative rotations, grown from the images with a prior
// (or per component from its image of largest total weight).
std::vector<Eigen::Quaterniond> InitialRotations(
    const ViewGraph& graph, const std::vector<RelativeRotation>& relative,
    const std::vector<bool>& kept,
    const std::map<int64_t, Eigen::Quaterniond>& priors, double cycle_max_deg) {
  const size_t n = graph.ids.size();
  std::vector<size_t> order(relative.size());
  std::iota(order.begin(), order.end(), 0);
  // Edges a consistent triangle confirms first, then those in no triangle,
  // those every triangle refutes last: one wrong edge in the tree turns
  // the whole subtree beyond it, and the averaging may not turn it back.
  const std::vector<int> support =
      TriangleSupport(graph, relative, kept, cycle_max_deg);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    if (support[a] != support[b]) return support[a] < support[b];
    return relative[a].weight > relative[b].weight;
  });
  UnionFind sets(n);
  std::vector<std::vector<size_t>> tree(n);  // edge indices
  std::vector<double> strength(n, 0);
  for (const size_t e : order) {
    if (!kept[e]) continue;
    const size_t a = graph.index.at(relative[e].image_id1),
                 b = graph.index.at(relative[e].image_id2);
    strength[a] += relative[e].weight;
    strength[b] += relative[e].weight;
    if (!sets.Union(a, b)) continue;
    tree[a].push_back(e);
    tree[b].push_back(e);
  }
  std::vector<Eigen::Quaterniond> rotations(n, Eigen::Quaterniond::Identity());
  std::vector<bool> done(n, false);
  std::deque<size_t> queue;
  for (size_t i = 0; i < n; ++i) {
    auto it = priors.find(graph.ids[i]);
    if (it == priors.end()) continue;
    rotations[i] = it->second;
    done[i] = true;
    queue.push_back(i);
  }
  // Components without any prior start from their strongest image.
  std::map<uint32_t, size_t> root_of_component;
  for (size_t i = 0; i < n; ++i) {
    const uint32_t c = sets.Find(static_cast<uint32_t>(i));
    auto [it, fresh] = root_of_component.try_emplace(c, i);
    if (!fresh && strength[i] > strength[it->second]) it->second = i;
  }
  std::set<uint32_t> with_prior;
  for (const size_t i : queue) with_prior.insert(sets.Find(i));
  for (const auto& [component, root] : root_of_component) {
    if (with_prior.count(component)) continue;
    done[root] = true;
    queue.push_back(root);
  }
  while (!queue.empty()) {
    const size_t i = queue.front();
    queue.pop_front();
    for (const size_t e : tree[i]) {
      const RelativeRotation& r = relative[e];
      const bool forward = graph.index.at(r.image_id1) == i;
      const size_t j = graph.index.at(forward ? r.image_id2 : r.image_id1);
      if (done[j]) continue;
      rotations[j] = forward ? r.cam2_from_cam1 * rotations[i]
                             : r.cam2_from_cam1.conjugate() * rotations[i];
      done[j] = true;
      queue.push_back(j);
    }
  }
  return rotations;
}

double ResidualDeg(const RelativeRotation& r, const Eigen::Quaterniond& q1,
                   const Eigen::Quaterniond& q2) {
  return RotationAngleDeg(r.cam2_from_cam1.conjugate() * q2 * q1.conjugate());
}

// Per image, in the bridges' preorder, the world-frame turn R^-1 P from
// its averaged rotation R (cam_from_world) to its prior P (sign towards
// the identity; none without a prior), summed from the start: a part of
// the block turned as a whole shares it, and the mean turn of a side
// comes from two sums.
struct TurnSums {
  std::vector<Eigen::Vector4d> sum;  // coefficients x, y, z, w
  std::vector<size_t> count;

  TurnSums(const GraphBridges& g, const std::vector<Eigen::Quaterniond>& turn,
           const std::vector<bool>& has)
      : sum(g.preorder.size() + 1, Eigen::Vector4d::Zero()),
        count(g.preorder.size() + 1, 0) {
    for (size_t k = 0; k < g.preorder.size(); ++k) {
      const uint32_t v = g.preorder[k];
      sum[k + 1] = sum[k];
      count[k + 1] = count[k];
      if (!has[v]) continue;
      const Eigen::Vector4d c = turn[v].coeffs();
      sum[k + 1] += c.w() < 0 ? -c : c;
      ++count[k + 1];
    }
  }
  Eigen::Vector4d Sum(const GraphBridges::Range& r) const {
    return sum[r.end] - sum[r.begin];
  }
  size_t Count(const GraphBridges::Range& r) const {
    return count[r.end] - count[r.begin];
  }
};

// A bridge whose sides' priors turn them differently.
struct OddBridge {
  size_t edge;  // index into the relative rotations
  GraphBridges::Range side;
  double deg, significance;  // the angle between the turns, over its bound
};

// The most significant of each nest of sides (one wrong relative rotation
// in a chain makes every bridge of the chain look odd), with their angle.
std::vector<std::pair<size_t, double>> MostSignificantUnnested(
    std::vector<OddBridge> odd) {
  std::sort(odd.begin(), odd.end(), [](const OddBridge& a, const OddBridge& b) {
    return a.significance > b.significance;
  });
  std::vector<std::pair<size_t, double>> chosen;
  std::vector<GraphBridges::Range> taken;
  for (const OddBridge& o : odd) {
    const bool nested = std::any_of(
        taken.begin(), taken.end(), [&](const GraphBridges::Range& r) {
          return r.Contains(o.side) || o.side.Contains(r);
        });
    if (nested) continue;
    taken.push_back(o.side);
    chosen.push_back({o.edge, o.deg});
  }
  return chosen;
}

// The standard deviation each axis of 3D normal rotation errors from
// their angles (degrees): the median angle is 1.538 sigma.
double SigmaFromMedianAngle(std::vector<double> angles) {
  std::nth_element(angles.begin(), angles.begin() + angles.size() / 2,
                   angles.end());
  return angles[angles.size() / 2] / 1.538;
}

// The bridges of the kept relative rotations whose two sides' priors turn
// them differently (max_bridge_sigmas, min_bridge_deg), with that angle.
std::vector<std::pair<size_t, double>> BridgesAtOdds(
    const ViewGraph& graph, const std::vector<RelativeRotation>& relative,
    const std::vector<bool>& kept,
    const std::vector<Eigen::Quaterniond>& rotations,
    const std::map<int64_t, Eigen::Quaterniond>& priors,
    const RotationAveragingOptions& options) {
  const size_t n = graph.ids.size();
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  std::vector<size_t> edge_of;
  std::vector<bool> has(n, false);  // a kept edge and a prior
  for (size_t e = 0; e < relative.size(); ++e) {
    if (!kept[e]) continue;
    const size_t a = graph.index.at(relative[e].image_id1),
                 b = graph.index.at(relative[e].image_id2);
    edges.push_back({static_cast<uint32_t>(a), static_cast<uint32_t>(b)});
    edge_of.push_back(e);
    has[a] = has[b] = true;
  }
  std::vector<Eigen::Quaterniond> turn(n, Eigen::Quaterniond::Identity());
  std::vector<double> angles;
  for (size_t i = 0; i < n; ++i) {
    auto it = priors.find(graph.ids[i]);
    has[i] = has[i] && it != priors.end();
    if (!has[i]) continue;
    turn[i] = rotations[i].conjugate() * it->second;  // in the world frame
    angles.push_back(RotationAngleDeg(turn[i]));
  }
  const GraphBridges g = FindBridges(n, edges);
  if (g.bridges.empty() || angles.empty()) return {};
  const double sigma_deg = SigmaFromMedianAngle(std::move(angles));  // priors'
  const TurnSums sums(g, turn, has);
  std::vector<OddBridge> odd;
  for (const GraphBridges::Bridge& b : g.bridges) {
    const double ns = sums.Count(b.side),
                 nb = sums.Count(b.component) - sums.Count(b.side);
    if (ns < 2 || nb < 2) continue;
    const Eigen::Quaterniond ts(sums.Sum(b.side)),
        tb(sums.Sum(b.component) - sums.Sum(b.side));
    const double deg =
        RotationAngleDeg(ts.normalized().conjugate() * tb.normalized());
    const double bound =
        std::max(options.min_bridge_deg, options.max_bridge_sigmas * sigma_deg *
                                             std::sqrt(1 / ns + 1 / nb));
    if (deg > bound) odd.push_back({edge_of[b.edge], b.side, deg, deg / bound});
  }
  return MostSignificantUnnested(std::move(odd));
}

// The relative rotations' noise each axis at reference_weight from the
// residuals of the kept ones; 0 when the view graph has too few cycles.
// Only the cycles' share of the noise shows in the residuals: E - N + C
// of the E edges' degrees of freedom (the priors, weak beside relative
// rotations so weighted, take little of it).
double RelativeNoiseDeg(const ViewGraph& graph,
                        const std::vector<RelativeRotation>& relative,
                        const std::vector<bool>& kept,
                        const std::vector<Eigen::Quaterniond>& rotations,
                        const RotationAveragingOptions& options) {
  const size_t n = graph.ids.size();
  UnionFind sets(n);
  std::vector<double> scaled;
  size_t unions = 0;
  for (size_t e = 0; e < relative.size(); ++e) {
    if (!kept[e]) continue;
    const RelativeRotation& r = relative[e];
    const size_t a = graph.index.at(r.image_id1),
                 b = graph.index.at(r.image_id2);
    if (sets.Union(a, b)) ++unions;  // N - C in the end
    scaled.push_back(ResidualDeg(r, rotations[a], rotations[b]) *
                     std::sqrt(r.weight / options.reference_weight));
  }
  const size_t edges = scaled.size(), cycles = edges - unions;
  // Fewer than 10 independent cycles, or under a tenth of the edges: the
  // spread would be mostly chance.
  if (cycles < 10 || 10 * cycles < edges) return 0;
  return SigmaFromMedianAngle(std::move(scaled)) *
         std::sqrt(static_cast<double>(edges) / cycles);
}

// One averaging of the kept relative rotations and the priors from
// `rotations`, which it replaces; true when a prior was used. Robust (the
// Cauchy loss) unless `least_squares`.
bool SolveRound(const ViewGraph& graph,
                const std::vector<RelativeRotation>& relative,
                const std::vector<bool>& kept,
                const std::map<int64_t, Eigen::Quaterniond>& priors,
                const RotationAveragingOptions& options, bool least_squares,
                std::vector<Eigen::Quaterniond>* rotations_out) {
  std::vector<Eigen::Quaterniond>& rotations = *rotations_out;
  const size_t n = graph.ids.size();
  std::vector<std::array<double, 4>> q(n);
  for (size_t i = 0; i < n; ++i) {
    q[i] = {rotations[i].w(), rotations[i].x(), rotations[i].y(),
            rotations[i].z()};
  }
  ceres::Problem problem;
  UnionFind sets(n);
  std::vector<bool> has_prior(n, false), used(n, false);
  for (size_t e = 0; e < relative.size(); ++e) {
    if (!kept[e]) continue;
    const RelativeRotation& r = relative[e];
    const size_t a = graph.index.at(r.image_id1),
                 b = graph.index.at(r.image_id2);
    const double scale = std::sqrt(r.weight / options.reference_weight) /
                         (options.relative_sigma_deg * kDeg);
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<RelativeRotationCost, 3, 4, 4>(
            new RelativeRotationCost(r.cam2_from_cam1, scale)),
        least_squares ? nullptr : new ceres::CauchyLoss(options.loss_scale),
        q[a].data(), q[b].data());
    sets.Union(a, b);
    used[a] = used[b] = true;
  }
  for (size_t i = 0; i < n; ++i) {
    auto it = priors.find(graph.ids[i]);
    if (!used[i] || it == priors.end()) continue;
    has_prior[i] = true;
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<RotationPriorCost, 3, 4>(
            new RotationPriorCost(it->second,
                                  1 / (options.prior_sigma_deg * kDeg))),
        new ceres::HuberLoss(options.prior_loss_scale), q[i].data());
  }
  // The gauge of each component without a prior: one image held.
  std::set<uint32_t> anchored;
  for (size_t i = 0; i < n; ++i) {
    if (has_prior[i]) anchored.insert(sets.Find(i));
  }
  for (size_t i = 0; i < n; ++i) {
    if (!used[i]) continue;
    problem.SetManifold(q[i].data(), new ceres::QuaternionManifold());
    if (anchored.insert(sets.Find(i)).second) {
      problem.SetParameterBlockConstant(q[i].data());
    }
  }
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  solver.max_num_iterations = options.max_num_iterations;
  solver.num_threads = ResolveNumThreads(options.num_threads);
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  if (problem.NumResidualBlocks() > 0) {
    ceres::Solve(solver, &problem, &summary);
  }
  for (size_t i = 0; i < n; ++i) {
    rotations[i] =
        Eigen::Quaterniond(q[i][0], q[i][1], q[i][2], q[i][3]).normalized();
  }
  return std::any_of(has_prior.begin(), has_prior.end(),
                     [](bool b) { return b; });
}

// The relative rotations' noise (RelativeNoiseDeg) from a least-squares
// averaging of the kept ones from `rotations`: robust, the residuals of
// an assumed noise far too small would be sparse, most of them near zero
// (the strip of the test: 0.16 deg estimated for 3.5).
double EstimateRelativeNoiseDeg(
    const ViewGraph& graph, const std::vector<RelativeRotation>& relative,
    const std::vector<bool>& kept,
    const std::map<int64_t, Eigen::Quaterniond>& priors,
    const RotationAveragingOptions& options,
    std::vector<Eigen::Quaterniond> rotations) {
  SolveRound(graph, relative, kept, priors, options, /*least_squares=*/true,
             &rotations);
  return RelativeNoiseDeg(graph, relative, kept, rotations, options);
}

// Drops (from `kept`, into result->dropped) the relative rotations
// further than max_relative_error_deg from `rotations`; how many.
size_t DropFarRelatives(const ViewGraph& graph,
                        const std::vector<RelativeRotation>& relative,
                        const std::vector<Eigen::Quaterniond>& rotations,
                        const RotationAveragingOptions& options,
                        std::vector<bool>* kept,
                        RotationAveragingResult* result) {
  size_t dropped = 0;
  for (size_t e = 0; e < relative.size(); ++e) {
    if (!(*kept)[e]) continue;
    const double residual = ResidualDeg(
        relative[e], rotations[graph.index.at(relative[e].image_id1)],
        rotations[graph.index.at(relative[e].image_id2)]);
    if (residual > options.max_relative_error_deg) {
      (*kept)[e] = false;
      result->dropped.push_back({e, residual});
      ++dropped;
    }
  }
  return dropped;
}

// The rotations of the images a kept relative rotation reaches into
// result->rotations, and every relative rotation's residual between them.
void KeepPlaced(const ViewGraph& graph,
                const std::vector<RelativeRotation>& relative,
                const std::vector<bool>& kept,
                const std::vector<Eigen::Quaterniond>& rotations,
                RotationAveragingResult* result) {
  std::vector<bool> placed(graph.ids.size(), false);
  for (size_t e = 0; e < relative.size(); ++e) {
    if (!kept[e]) continue;
    placed[graph.index.at(relative[e].image_id1)] = true;
    placed[graph.index.at(relative[e].image_id2)] = true;
  }
  for (size_t i = 0; i < graph.ids.size(); ++i) {
    if (placed[i]) result->rotations[graph.ids[i]] = rotations[i];
  }
  result->residual_deg.assign(relative.size(), std::nan(""));
  for (size_t e = 0; e < relative.size(); ++e) {
    const size_t a = graph.index.at(relative[e].image_id1),
                 b = graph.index.at(relative[e].image_id2);
    if (placed[a] && placed[b]) {
      result->residual_deg[e] =
          ResidualDeg(relative[e], rotations[a], rotations[b]);
    }
  }
}

// Rounds of robust averaging from the priors (all of them), dropping the
// relative rotations beyond max_relative_error_deg.
RotationAveragingResult Average(
    const std::vector<RelativeRotation>& relative,
    const std::map<int64_t, Eigen::Quaterniond>& priors,
    const RotationAveragingOptions& options) {
  RotationAveragingResult result;
  const ViewGraph graph(relative);
  std::vector<bool> kept(relative.size(), true);
  for (size_t e = 0; e < relative.size(); ++e) {
    if (!(relative[e].weight > 0) ||
        relative[e].image_id1 == relative[e].image_id2)
      kept[e] = false;
  }
  std::vector<Eigen::Quaterniond> rotations;
  RotationAveragingOptions active = options;  // the relative sigma may grow
  for (result.rounds = 1;; ++result.rounds) {
    // Each round starts afresh from the priors and the tree: a wrong edge
    // of the last round's tree must not bias the next start.
    rotations = InitialRotations(graph, relative, kept, priors,
                                 options.max_relative_error_deg);
    const bool any_prior = SolveRound(graph, relative, kept, priors, active,
                                      /*least_squares=*/false, &rotations);
    size_t dropped =
        DropFarRelatives(graph, relative, rotations, options, &kept, &result);
    result.used_priors = any_prior;
    // Once, from the first round's inliers: without priors the noise only
    // scales the cost, and changes nothing.
    bool noise_grew = false;
    if (result.rounds == 1 && any_prior && options.estimate_relative_sigma) {
      result.estimated_relative_sigma_deg = EstimateRelativeNoiseDeg(
          graph, relative, kept, priors, options, rotations);
      // Within a quarter of the assumed noise a new round gains little.
      if (result.estimated_relative_sigma_deg >
          1.25 * active.relative_sigma_deg) {
        active.relative_sigma_deg = result.estimated_relative_sigma_deg;
        noise_grew = true;
      }
    }
    // Bridges once no cycle's outlier is left (and a round remains to
    // average without them).
    if (dropped == 0 && !noise_grew && result.used_priors &&
        options.max_bridge_sigmas > 0 && result.rounds < options.max_rounds) {
      for (const auto& [e, deg] :
           BridgesAtOdds(graph, relative, kept, rotations, priors, options)) {
        kept[e] = false;
        result.dropped.push_back({e, deg});
        result.dropped_bridges.insert(e);
        ++dropped;
      }
    }
    if ((dropped == 0 && !noise_grew) || result.rounds >= options.max_rounds)
      break;
  }
  result.relative_sigma_deg = active.relative_sigma_deg;
  KeepPlaced(graph, relative, kept, rotations, &result);
  return result;
}

// The set of `turns` of largest total weight (each 1 when `weights` is
// empty) within max_deg of one of them (each a candidate): their indices,
// total weight and sign-aligned mean.
std::vector<size_t> Consensus(const std::vector<Eigen::Quaterniond>& turns,
                              const std::vector<size_t>& weights,
                              double max_deg, size_t* total,
                              Eigen::Quaterniond* mean) {
  auto weight = [&](size_t i) { return weights.empty() ? 1 : weights[i]; };
  std::vector<size_t> best;
  *total = 0;
  for (const Eigen::Quaterniond& candidate : turns) {
    std::vector<size_t> in;
    size_t sum = 0;
    for (size_t i = 0; i < turns.size(); ++i) {
      if (RotationAngleDeg(candidate.conjugate() * turns[i]) <= max_deg) {
        in.push_back(i);
        sum += weight(i);
      }
    }
    if (sum > *total) best = std::move(in), *total = sum;
  }
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();
  for (const size_t i : best) {
    const Eigen::Vector4d c =
        turns[i].coeffs() * static_cast<double>(weight(i));
    sum += c.dot(turns[best[0]].coeffs()) < 0 ? -c : c;
  }
  if (!best.empty()) *mean = Eigen::Quaterniond(sum).normalized();
  return best;
}

// A relative rotation that does not fit its images' priors: it joins no
// cluster, and says how its two clusters' world-frame turns differ.
struct OddEdge {
  uint32_t a, b;            // image indices
  Eigen::Quaterniond turn;  // W_b^-1 W_a
};

// The clusters joined to `root` one at a time, each where two or more odd
// relative rotations to those joined (and most of them) agree on its turn
// W (`frame`, the root's the identity). Returns the group, root first.
std::vector<uint32_t> GrowGroup(uint32_t root, const std::vector<OddEdge>& odd,
                                UnionFind* sets, double max_deg,
                                std::map<uint32_t, Eigen::Quaterniond>* frame) {
  std::vector<uint32_t> group = {root};
  (*frame)[root] = Eigen::Quaterniond::Identity();
  for (;;) {
    std::map<uint32_t, std::vector<Eigen::Quaterniond>> candidates;
    for (const OddEdge& o : odd) {
      const uint32_t ca = sets->Find(o.a), cb = sets->Find(o.b);
      const bool in_a = frame->count(ca) > 0, in_b = frame->count(cb) > 0;
      if (in_a && !in_b) {
        candidates[cb].push_back(frame->at(ca) * o.turn.conjugate());
      }
      if (in_b && !in_a) candidates[ca].push_back(frame->at(cb) * o.turn);
    }
    uint32_t next = 0;
    size_t support = 0;
    Eigen::Quaterniond w;
    for (const auto& [c, turns] : candidates) {
      Eigen::Quaterniond mean;
      size_t n = 0;
      Consensus(turns, {}, max_deg, &n, &mean);
      if (n >= 2 && 2 * n > turns.size() && n > support) {
        next = c, support = n, w = mean;
      }
    }
    if (support == 0) return group;
    (*frame)[next] = w;
    group.push_back(next);
  }
}

// Priors at odds with the relative rotations, not noisy but wrong. A
// prior cam_from_world P_i = R_i W that a world-frame turn W spoils (a
// gimbal yaw, a mount) makes each relative rotation Q_ij = R_j R_i^-1
// give P_j^-1 Q_ij P_i = W_j^-1 W_i: the identity within the prior noise
// where both priors are right. Images joined by relative rotations that
// fit their priors within max_deg are a cluster of one W. From the
// largest, clusters are joined one at a time where two or more of their
// relative rotations to those joined agree on the cluster's W (one could
// be a wrong relative rotation). Of the clusters so joined, the W most
// images share is the frame; clusters further than max_deg from it have
// their priors wrong when most images share it (else none is judged).
// Local on purpose: an averaging without the priors lets a long chain of
// one camera drift far enough to make its good priors look wrong.
std::vector<std::pair<int64_t, double>> PriorsAtOdds(
    const std::vector<RelativeRotation>& relative,
    const std::map<int64_t, Eigen::Quaterniond>& priors, double max_deg) {
  std::map<int64_t, uint32_t> index;
  std::vector<int64_t> ids;
  for (const auto& [id, p] : priors) {
    index[id] = static_cast<uint32_t>(ids.size());
    ids.push_back(id);
  }
  std::vector<OddEdge> odd;
  UnionFind sets(ids.size());
  for (const RelativeRotation& r : relative) {
    auto a = index.find(r.image_id1), b = index.find(r.image_id2);
    if (a == index.end() || b == index.end() || a->second == b->second) {
      continue;
    }
    const Eigen::Quaterniond turn = priors.at(r.image_id2).conjugate() *
                                    r.cam2_from_cam1 * priors.at(r.image_id1);
    if (RotationAngleDeg(turn) <= max_deg) {
      sets.Union(a->second, b->second);
    } else {
      odd.push_back({a->second, b->second, turn});
    }
  }
  std::map<uint32_t, std::vector<int64_t>> members;
  for (size_t i = 0; i < ids.size(); ++i) {
    members[sets.Find(static_cast<uint32_t>(i))].push_back(ids[i]);
  }
  std::vector<std::pair<int64_t, double>> at_odds;
  if (members.size() < 2) return at_odds;
  std::map<uint32_t, Eigen::Quaterniond> frame;  // W of each joined cluster
  while (frame.size() < members.size()) {
    // A new group from the largest cluster not joined yet.
    uint32_t root = 0;
    size_t largest = 0;
    for (const auto& [c, m] : members) {
      if (!frame.count(c) && m.size() > largest) root = c, largest = m.size();
    }
    const std::vector<uint32_t> group =
        GrowGroup(root, odd, &sets, max_deg, &frame);
    // The frame most of the group's images share.
    std::vector<Eigen::Quaterniond> frames;
    std::vector<size_t> sizes;
    size_t images = 0, sharing = 0;
    for (const uint32_t c : group) {
      frames.push_back(frame[c]);
      sizes.push_back(members[c].size());
      images += members[c].size();
    }
    Eigen::Quaterniond z;
    Consensus(frames, sizes, max_deg, &sharing, &z);
    if (2 * sharing <= images) continue;
    for (const uint32_t c : group) {
      const double deg = RotationAngleDeg(z.conjugate() * frame[c]);
      if (deg <= max_deg) continue;
      for (const int64_t id : members[c]) at_odds.push_back({id, deg});
    }
  }
  std::sort(at_odds.begin(), at_odds.end());
  return at_odds;
}

}  // namespace

void RotationAveragingOptions::Check() const {
  if (!(relative_sigma_deg > 0) || !(reference_weight > 0) ||
      !(loss_scale > 0) || !(prior_sigma_deg > 0) || !(prior_loss_scale > 0)) {
    throw std::invalid_argument(
        "rotation averaging: sigmas, weights and loss scales must be > 0");
  }
  if (!(max_prior_error_deg >= 0)) {
    throw std::invalid_argument(
        "rotation averaging: max_prior_error_deg must be >= 0");
  }
  if (!(max_bridge_sigmas >= 0) || !(min_bridge_deg >= 0)) {
    throw std::invalid_argument(
        "rotation averaging: max_bridge_sigmas and min_bridge_deg must be "
        ">= 0");
  }
  if (!(max_relative_error_deg > 0) || max_rounds < 1 ||
      max_num_iterations < 1) {
    throw std::invalid_argument(
        "rotation averaging: max_relative_error_deg > 0, max_rounds >= 1 and "
        "max_num_iterations >= 1 needed");
  }
}

double RotationAngleDeg(const Eigen::Quaterniond& q) {
  const double w = std::min(1.0, std::abs(q.normalized().w()));
  return 2 * std::acos(w) / kDeg;
}

RotationAveragingResult AverageRotations(
    const std::vector<RelativeRotation>& relative,
    const std::map<int64_t, Eigen::Quaterniond>& priors,
    const RotationAveragingOptions& options) {
  options.Check();
  Timer timer;
  std::vector<std::pair<int64_t, double>> rejected;
  if (options.max_prior_error_deg > 0) {
    rejected = PriorsAtOdds(relative, priors, options.max_prior_error_deg);
  }
  std::map<int64_t, Eigen::Quaterniond> trusted = priors;
  for (const auto& [id, deg] : rejected) trusted.erase(id);
  RotationAveragingResult result = Average(relative, trusted, options);
  result.rejected_priors = std::move(rejected);
  result.time_s = timer.ElapsedSeconds();
  return result;
}

}  // namespace obsfm
