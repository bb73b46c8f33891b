#include "obsfm/cluster/worker.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <functional>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "obsfm/cluster/protocol.h"
#include "obsfm/util/string_util.h"
#include "obsfm/util/threading.h"

namespace obsfm {
namespace {

// The worker's compute: its extractor (made at the first image), matcher
// and the features the coordinator has sent and not yet released.
class WorkerState {
 public:
  WorkerState(CoordinatorLink& link, const WorkerSetup& setup)
      : link_(link),
        setup_(setup),
        matcher_(FeatureMatcher::Create(setup.matcher)) {}

  int pairs_per_call() const { return std::max(1, matcher_->batch_size()); }
  std::string matcher_backend() const {
    return BackendName(matcher_->backend());
  }

  void Extract(const ExtractTask& task) {
    // The coordinator listed the image: a worker that cannot open it sees
    // another file system, and skipping it as a bad image would lose it.
    if (::access(task.path.c_str(), R_OK) != 0) {
      throw std::runtime_error(fmt::format(
          "cannot open {} ({}): every rank must see the images at the "
          "coordinator's paths",
          EchoText(task.path, 300), std::strerror(errno)));
    }
    std::call_once(extractor_once_,
                   [&] { extractor_ = FeatureExtractor::Create(setup_.sift); });
    const ExtractedImage e =
        ExtractImage(*extractor_, task.path, setup_.image, task.camera);
    link_.Send(static_cast<uint8_t>(ClusterKind::kExtracted),
               Encode(task.index, e));
  }

  // On the receiving thread, before the batch is queued: its new images
  // are there for every batch after it. Returns its place in the order of
  // arrival (the coordinator's order).
  uint64_t Hold(const MatchBatch& batch) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [id, features] : batch.new_images)
      resident_[id] = features;
    return arrived_++;
  }

  // Batches run on several threads and may finish out of order: an
  // image's features go only once every batch up to its last has finished.
  void Finished(const MatchBatch& batch, uint64_t arrival) {
    std::lock_guard<std::mutex> lock(mutex_);
    releases_[arrival] = batch.release;
    for (auto it = releases_.find(next_unfinished_); it != releases_.end();
         it = releases_.find(++next_unfinished_)) {
      for (const int64_t id : it->second) resident_.erase(id);
      releases_.erase(it);
    }
  }

  void Match(const MatchBatch& batch, uint64_t arrival) {
    const FeatureSource source = [&](int64_t id) {
      std::lock_guard<std::mutex> lock(mutex_);
      const auto it = resident_.find(id);
      if (it == resident_.end()) {
        throw std::runtime_error("cluster worker: no features of image " +
                                 std::to_string(id));
      }
      return it->second;
    };
    MatchedBatch out;
    out.index = batch.index;
    const size_t chunk = pairs_per_call();
    for (size_t begin = 0; begin < batch.pairs.size(); begin += chunk) {
      const size_t end = std::min(batch.pairs.size(), begin + chunk);
      for (MatchedPair& m : MatchAndVerify(
               *matcher_, source, setup_.pair_matching,
               {batch.pairs.begin() + begin, batch.pairs.begin() + end})) {
        out.pairs.push_back(std::move(m));
      }
    }
    Finished(batch, arrival);
    link_.Send(static_cast<uint8_t>(ClusterKind::kMatched), Encode(out));
  }

 private:
  CoordinatorLink& link_;
  const WorkerSetup& setup_;
  std::unique_ptr<FeatureMatcher> matcher_;
  std::once_flag extractor_once_;
  std::unique_ptr<FeatureExtractor> extractor_;
  std::mutex mutex_;
  std::map<int64_t, std::shared_ptr<const ImageFeatures>> resident_;
  // Batches by arrival: the releases of those finished, the first not.
  uint64_t arrived_ = 0;
  std::map<uint64_t, std::vector<int64_t>> releases_;
  uint64_t next_unfinished_ = 0;
};

}  // namespace

void ServeCoordinator(CoordinatorLink& link, const WorkerSetup& setup) {
  const int threads = ResolveNumThreads(setup.num_threads);
  WorkerHello hello;
  hello.threads = threads;
  hello.memory_budget_bytes = setup.memory_budget_bytes > 0
                                  ? setup.memory_budget_bytes
                                  : PhysicalMemoryBytes() / 2;
  std::unique_ptr<WorkerState> made;
  try {
    made = std::make_unique<WorkerState>(link, setup);
  } catch (const std::exception& e) {
    link.Send(static_cast<uint8_t>(ClusterKind::kError), e.what());
    throw;
  }
  WorkerState& state = *made;
  hello.pairs_per_call = state.pairs_per_call();
  hello.matcher_backend = state.matcher_backend();
  hello.settings = setup.settings;
  link.Send(static_cast<uint8_t>(ClusterKind::kHello), Encode(hello));
  // The first failure goes to the coordinator (which fails the run).
  std::mutex error_mutex;
  std::string error;
  auto report = [&](const std::string& what) {
    std::lock_guard<std::mutex> lock(error_mutex);
    if (!error.empty()) return;
    error = what;
    link.Send(static_cast<uint8_t>(ClusterKind::kError), error);
  };
  // Work for the pool; an empty function stops a thread.
  BlockingQueue<std::function<void()>> work;
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&] {
      for (;;) {
        const std::function<void()> job = work.Pop();
        if (!job) return;
        try {
          job();
        } catch (const std::exception& e) {
          report(e.what());
        }
      }
    });
  }
  for (;;) {
    const ClusterMessage m = link.Receive();
    const auto kind = static_cast<ClusterKind>(m.kind);
    if (kind == ClusterKind::kStop) break;
    if (kind == ClusterKind::kMatch) {
      // Held as it arrives: its images are there for every later batch.
      std::shared_ptr<MatchBatch> batch;
      try {
        batch = std::make_shared<MatchBatch>(DecodeMatchBatch(m.body));
      } catch (const std::exception& e) {
        report(e.what());
        continue;
      }
      const uint64_t arrival = state.Hold(*batch);
      work.Push([&state, batch, arrival] { state.Match(*batch, arrival); });
    } else {
      work.Push([&state, kind, body = m.body] {
        if (kind != ClusterKind::kExtract) {
          throw std::runtime_error("cluster worker: unknown message kind " +
                                   std::to_string(static_cast<int>(kind)));
        }
        state.Extract(DecodeExtractTask(body));
      });
    }
  }
  for (size_t t = 0; t < pool.size(); ++t) work.Push({});
  for (std::thread& t : pool) t.join();
  link.Send(static_cast<uint8_t>(ClusterKind::kStopped), "");
  if (!error.empty()) throw std::runtime_error(error);
}

}  // namespace obsfm
