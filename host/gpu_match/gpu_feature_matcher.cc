#include "host/gpu_match/gpu_feature_matcher.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <map>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "match_params.h"
#include "obsfm/matching/two_nearest.h"

namespace obsfm::gpu {
namespace {

struct MatchScanParams {
  match_scan_PARAMS
};

// Pairs a batch carries: enough to keep a GPU busy while the CPU verifies
// the previous batch, few enough that a failure redoes little.
constexpr int kBatchSize = 32;
// Groups a dispatch aims at (a large GPU holds about 1000 at once): the
// data is split into chunks when the query tiles alone are fewer.
constexpr int kTargetGroups = 1024;
// Descriptor bytes kept on the device between batches.
constexpr size_t kResidentBytes = size_t{256} << 20;

int CeilDiv(int a, int b) { return (a + b - 1) / b; }

// How one direction of a pair is dispatched.
struct Direction {
  KernelDevice::BufferId queries = -1, data = -1;
  int n_query = 0, n_data = 0;
  int query_tiles = 0, data_tiles = 0, chunk_tiles = 0, chunks = 0;
  int partial_offset = 0;  // in partials (3 ints each)
  bool query_is_first = true;
  int query_points = 0, data_points = 0;

  Direction() = default;
  // CPU devices: one chunk (the query tiles are groups enough for a few
  // cores, and each chunk more reloads every query tile).
  Direction(int nq, int nd, bool cpu) : n_query(nq), n_data(nd) {
    query_tiles = CeilDiv(nq, OBSFM_MATCH_TILE);
    data_tiles = CeilDiv(nd, OBSFM_MATCH_TILE);
    const int wanted =
        cpu ? 1
            : std::clamp(CeilDiv(kTargetGroups, query_tiles), 1, data_tiles);
    chunk_tiles = CeilDiv(data_tiles, wanted);
    chunks = CeilDiv(data_tiles, chunk_tiles);
  }
  size_t partials() const { return static_cast<size_t>(n_query) * chunks; }
};

// A pair's two directions and where its guide's points lie.
struct PairPlan {
  Direction forward, backward;
  bool empty = true;
  bool guided = false;
};

class GpuFeatureMatcher : public FeatureMatcher {
 public:
  GpuFeatureMatcher(std::unique_ptr<KernelDevice> device,
                    const MatchingOptions& options)
      : FeatureMatcher(options), device_(std::move(device)) {
    MatchingOptions cpu = options;
    cpu.compute = {ComputeBackend::kCpu, ""};
    cpu.flann_min_features = 0;  // the device's exact neighbours
    fallback_ = FeatureMatcher::Create(cpu);
    // The kernel reads points[0..1] when unguided: a defined stand-in.
    no_points_ = device_->Create(4 * sizeof(float));
    const float zeros[4] = {0, 0, 0, 0};
    device_->Write(no_points_, zeros, sizeof(zeros));
  }

  ComputeBackend backend() const override { return device_->backend(); }
  int batch_size() const override { return kBatchSize; }
  KernelDevice& device() const { return *device_; }

  FeatureMatches Match(const FeatureDescriptors& d1,
                       const FeatureDescriptors& d2,
                       const EpipolarGuide* guide) const override {
    return MatchBatch({Task{-1, -1, &d1, &d2, guide}}).front();
  }

  std::vector<FeatureMatches> MatchBatch(
      const std::vector<Task>& tasks) const override {
    std::lock_guard lock(mutex_);
    try {
      return RunBatch(tasks);
    } catch (const std::exception& e) {
      Recover(e);
      return fallback_->MatchBatch(tasks);
    }
  }

 private:
  struct Resident {
    KernelDevice::BufferId buffer;
    size_t bytes;
    uint64_t last_use;
  };

  // Under mutex_ (the device and its buffers are state behind const).
  std::vector<FeatureMatches> RunBatch(const std::vector<Task>& tasks) const;
  std::vector<PairPlan> Plan(const std::vector<Task>& tasks,
                             size_t* partials) const;
  KernelDevice::BufferId Descriptors(int64_t key,
                                     const FeatureDescriptors& d) const;
  KernelDevice::BufferId UploadPoints(const std::vector<Task>& tasks,
                                      std::vector<PairPlan>* plans) const;
  void Dispatch(const Direction& direction, const EpipolarGuide* guide,
                KernelDevice::BufferId points,
                KernelDevice::BufferId partials) const;
  void EvictOverBudget() const;
  void Recover(const std::exception& e) const;

  std::unique_ptr<KernelDevice> device_;
  std::unique_ptr<FeatureMatcher> fallback_;
  KernelDevice::BufferId no_points_ = -1;
  mutable std::mutex mutex_;
  // Under mutex_: descriptors on the device by key, and the batch's others.
  mutable std::map<int64_t, Resident> resident_;
  mutable std::vector<KernelDevice::BufferId> temporary_;
  mutable uint64_t clock_ = 0;
  mutable bool warned_ = false;
};

// Partials of one direction merged in chunk order into two bests a query.
std::vector<TwoNearest> Merge(const Direction& d,
                              const std::vector<int>& partials) {
  std::vector<TwoNearest> bests(d.n_query);
  for (int q = 0; q < d.n_query; ++q) {
    for (int c = 0; c < d.chunks; ++c) {
      const int* p = &partials[3 * (d.partial_offset +
                                    static_cast<size_t>(q) * d.chunks + c)];
      bests[q].Merge(
          {static_cast<float>(p[0]), static_cast<float>(p[1]), p[2]});
    }
  }
  return bests;
}

std::vector<PairPlan> GpuFeatureMatcher::Plan(const std::vector<Task>& tasks,
                                              size_t* partials) const {
  std::vector<PairPlan> plans(tasks.size());
  *partials = 0;
  for (size_t i = 0; i < tasks.size(); ++i) {
    const int n1 = static_cast<int>(tasks[i].descriptors1->rows());
    const int n2 = static_cast<int>(tasks[i].descriptors2->rows());
    PairPlan& plan = plans[i];
    plan.empty = n1 == 0 || n2 == 0;
    if (plan.empty) continue;
    plan.guided = tasks[i].guide != nullptr;
    const bool cpu = device_->is_cpu();
    plan.forward = Direction(n1, n2, cpu);
    plan.backward = Direction(n2, n1, cpu);
    plan.backward.query_is_first = false;
    plan.forward.partial_offset = static_cast<int>(*partials);
    *partials += plan.forward.partials();
    plan.backward.partial_offset = static_cast<int>(*partials);
    *partials += plan.backward.partials();
  }
  return plans;
}

std::vector<FeatureMatches> GpuFeatureMatcher::RunBatch(
    const std::vector<Task>& tasks) const {
  ++clock_;
  size_t partial_count = 0;
  std::vector<PairPlan> plans = Plan(tasks, &partial_count);
  if (partial_count == 0) return std::vector<FeatureMatches>(tasks.size());
  const size_t partial_bytes = partial_count * 3 * sizeof(int);
  if (partial_bytes > device_->max_buffer_bytes() && tasks.size() > 1) {
    // Halves, each in its own submission.
    const auto middle = tasks.begin() + tasks.size() / 2;
    std::vector<FeatureMatches> out = RunBatch({tasks.begin(), middle});
    for (FeatureMatches& m : RunBatch({middle, tasks.end()}))
      out.push_back(std::move(m));
    return out;
  }
  // Uploads first: on host-visible memory a write waits for the work
  // recorded before it.
  for (size_t i = 0; i < tasks.size(); ++i) {
    if (plans[i].empty) continue;
    for (Direction* d : {&plans[i].forward, &plans[i].backward}) {
      const bool first = d->query_is_first;
      d->queries =
          Descriptors(first ? tasks[i].key1 : tasks[i].key2,
                      first ? *tasks[i].descriptors1 : *tasks[i].descriptors2);
      d->data =
          Descriptors(first ? tasks[i].key2 : tasks[i].key1,
                      first ? *tasks[i].descriptors2 : *tasks[i].descriptors1);
    }
  }
  const KernelDevice::BufferId points = UploadPoints(tasks, &plans);
  const KernelDevice::BufferId partials = device_->Create(partial_bytes);
  temporary_.push_back(partials);
  for (size_t i = 0; i < tasks.size(); ++i) {
    if (plans[i].empty) continue;
    Dispatch(plans[i].forward, tasks[i].guide, points, partials);
    Dispatch(plans[i].backward, tasks[i].guide, points, partials);
  }
  std::vector<int> host(partial_count * 3);
  device_->Read(partials, host.data(), partial_bytes);
  for (KernelDevice::BufferId b : temporary_) device_->Release(b);
  temporary_.clear();
  EvictOverBudget();

  std::vector<FeatureMatches> out(tasks.size());
  for (size_t i = 0; i < tasks.size(); ++i) {
    if (plans[i].empty) continue;
    out[i] = MatchesFromNeighbours(options_, Merge(plans[i].forward, host),
                                   Merge(plans[i].backward, host));
  }
  return out;
}

KernelDevice::BufferId GpuFeatureMatcher::Descriptors(
    int64_t key, const FeatureDescriptors& d) const {
  if (key >= 0) {
    if (auto it = resident_.find(key); it != resident_.end()) {
      it->second.last_use = clock_;
      return it->second.buffer;
    }
  }
  const size_t bytes = static_cast<size_t>(d.rows()) * 128;
  if (bytes > device_->max_buffer_bytes()) {
    throw std::runtime_error(std::to_string(d.rows()) +
                             " descriptors exceed the device's largest buffer");
  }
  const KernelDevice::BufferId buffer = device_->Create(bytes);
  device_->Write(buffer, d.data(), bytes);
  if (key >= 0) {
    resident_[key] = {buffer, bytes, clock_};
  } else {
    temporary_.push_back(buffer);
  }
  return buffer;
}

// The guided pairs' points, first image's then second's, a pair after the
// other; the plans learn where theirs are.
KernelDevice::BufferId GpuFeatureMatcher::UploadPoints(
    const std::vector<Task>& tasks, std::vector<PairPlan>* plans) const {
  std::vector<float> points;
  auto append = [&](const std::vector<Eigen::Vector2d>& from, size_t n) {
    if (from.size() != n) {
      throw std::invalid_argument("a guide's points are not its descriptors");
    }
    const int offset = static_cast<int>(points.size() / 2);
    for (const Eigen::Vector2d& x : from) {
      points.push_back(static_cast<float>(x.x()));
      points.push_back(static_cast<float>(x.y()));
    }
    return offset;
  };
  for (size_t i = 0; i < tasks.size(); ++i) {
    PairPlan& plan = (*plans)[i];
    if (plan.empty || !plan.guided) continue;
    const EpipolarGuide& g = *tasks[i].guide;
    const int first = append(g.points1, tasks[i].descriptors1->rows());
    const int second = append(g.points2, tasks[i].descriptors2->rows());
    plan.forward.query_points = plan.backward.data_points = first;
    plan.forward.data_points = plan.backward.query_points = second;
  }
  if (points.empty()) return no_points_;
  const size_t bytes = points.size() * sizeof(float);
  const KernelDevice::BufferId buffer = device_->Create(bytes);
  device_->Write(buffer, points.data(), bytes);
  temporary_.push_back(buffer);
  return buffer;
}

void GpuFeatureMatcher::Dispatch(const Direction& d, const EpipolarGuide* guide,
                                 KernelDevice::BufferId points,
                                 KernelDevice::BufferId partials) const {
  MatchScanParams p{};
  p.n_query = d.n_query;
  p.n_data = d.n_data;
  p.query_tiles = d.query_tiles;
  p.data_tiles = d.data_tiles;
  p.chunk_tiles = d.chunk_tiles;
  p.chunks = d.chunks;
  p.partial_offset = d.partial_offset;
  p.guided = guide != nullptr;
  p.query_is_first = d.query_is_first;
  p.query_points = d.query_points;
  p.data_points = d.data_points;
  if (guide) {
    const EpipolarGuide::FloatBand band = guide->AsFloat();
    float* e[9] = {&p.e0, &p.e1, &p.e2, &p.e3, &p.e4,
                   &p.e5, &p.e6, &p.e7, &p.e8};
    for (int k = 0; k < 9; ++k) *e[k] = band.e[k];
    p.max_distance_sq = band.max_distance_sq;
  }
  const size_t groups = static_cast<size_t>(d.query_tiles) * d.chunks;
  device_->Run(Kernel::kMatchScan, {d.queries, d.data, points, partials}, &p,
               sizeof(p), groups * OBSFM_GROUP_SIZE);
}

// Least recently used descriptors off the device, down to the budget.
void GpuFeatureMatcher::EvictOverBudget() const {
  size_t bytes = 0;
  for (const auto& [key, r] : resident_) bytes += r.bytes;
  while (bytes > kResidentBytes) {
    auto oldest = std::min_element(
        resident_.begin(), resident_.end(), [](const auto& a, const auto& b) {
          return a.second.last_use < b.second.last_use;
        });
    if (oldest->second.last_use == clock_) break;  // this batch's
    bytes -= oldest->second.bytes;
    device_->Release(oldest->second.buffer);
    resident_.erase(oldest);
  }
}

// After a failure: nothing recorded survives, nor anything kept.
void GpuFeatureMatcher::Recover(const std::exception& e) const {
  if (!warned_) {
    spdlog::warn(
        "{}: matching failed on the device ({}); the batch, and any later "
        "one that fails, is matched on the CPU",
        device_->name(), e.what());
    warned_ = true;
  }
  device_->DiscardPending();
  try {
    for (const auto& [key, r] : resident_) device_->Release(r.buffer);
    for (KernelDevice::BufferId b : temporary_) device_->Release(b);
  } catch (const std::exception&) {
  }
  resident_.clear();
  temporary_.clear();
}

}  // namespace

std::unique_ptr<FeatureMatcher> CreateGpuFeatureMatcher(
    std::unique_ptr<KernelDevice> device, const MatchingOptions& options) {
  options.Check();
  return std::make_unique<GpuFeatureMatcher>(std::move(device), options);
}

KernelDevice* GpuMatcherDevice(const FeatureMatcher& matcher) {
  const auto* gpu = dynamic_cast<const GpuFeatureMatcher*>(&matcher);
  return gpu ? &gpu->device() : nullptr;
}

}  // namespace obsfm::gpu
