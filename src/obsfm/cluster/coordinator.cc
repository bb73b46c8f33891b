#include "obsfm/cluster/coordinator.h"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <stdexcept>

#include "obsfm/graph/partition.h"
#include "obsfm/util/string_util.h"

namespace obsfm {
namespace {

void Send(WorkerLinks& links, int worker, ClusterKind kind, std::string body,
          ClusterTraffic* traffic) {
  traffic->bytes_sent += body.size();
  links.Send(worker, static_cast<uint8_t>(kind), std::move(body));
}

// The next result; a worker's error, or anything but `expected`, is thrown.
ClusterMessage ReceiveResult(WorkerLinks& links, ClusterKind expected,
                             ClusterTraffic* traffic) {
  ClusterMessage m = links.Receive();
  traffic->bytes_received += m.body.size();
  if (m.kind == static_cast<uint8_t>(ClusterKind::kError)) {
    throw std::runtime_error(
        fmt::format("cluster worker {}: {}", m.worker, EchoText(m.body, 300)));
  }
  if (m.kind != static_cast<uint8_t>(expected)) {
    throw std::runtime_error(fmt::format(
        "cluster worker {}: message of kind {} where {} was expected", m.worker,
        m.kind, static_cast<int>(expected)));
  }
  return m;
}

// One worker's share of the pairs as batches, and for each batch the
// images first needed there and those needed last there.
struct WorkerPlan {
  std::vector<std::vector<std::pair<int64_t, int64_t>>> batches;
  std::vector<std::vector<int64_t>> first_needed, last_needed;
  size_t next = 0, in_flight = 0, window = 1;
};

WorkerPlan PlanBatches(const std::vector<std::pair<int64_t, int64_t>>& pairs,
                       const std::vector<size_t>& share, size_t per_batch) {
  WorkerPlan plan;
  std::map<int64_t, size_t> first, last;
  for (size_t k = 0; k < share.size(); ++k) {
    if (k % per_batch == 0) plan.batches.emplace_back();
    const auto& pair = pairs[share[k]];
    plan.batches.back().push_back(pair);
    for (const int64_t id : {pair.first, pair.second}) {
      first.emplace(id, plan.batches.size() - 1);
      last[id] = plan.batches.size() - 1;
    }
  }
  plan.first_needed.resize(plan.batches.size());
  plan.last_needed.resize(plan.batches.size());
  for (const auto& [id, b] : first) plan.first_needed[b].push_back(id);
  for (const auto& [id, b] : last) plan.last_needed[b].push_back(id);
  return plan;
}

}  // namespace

std::vector<WorkerHello> GreetWorkers(WorkerLinks& links) {
  ClusterTraffic ignored;
  links.hello.resize(links.size());
  int missing = static_cast<int>(
      std::count(links.hello.begin(), links.hello.end(), std::string()));
  while (missing > 0) {
    ClusterMessage m = ReceiveResult(links, ClusterKind::kHello, &ignored);
    if (links.hello.at(m.worker).empty()) --missing;
    links.hello[m.worker] = std::move(m.body);
  }
  std::vector<WorkerHello> hellos;
  for (const std::string& h : links.hello) hellos.push_back(DecodeHello(h));
  // Ranks started with other flags would mix their features and matches.
  for (size_t w = 1; w < hellos.size(); ++w) {
    if (hellos[w].settings != hellos[0].settings) {
      throw std::runtime_error(fmt::format(
          "cluster worker {} runs with other settings than worker 0 ({}): "
          "start every rank with the same command line",
          w,
          EchoText(SettingsDifference(hellos[0].settings, hellos[w].settings),
                   300)));
    }
  }
  return hellos;
}

ClusterTraffic ExtractOnWorkers(
    WorkerLinks& links, const std::vector<ExtractTask>& tasks,
    size_t bytes_per_image,
    const std::function<void(size_t, ExtractedImage&)>& commit) {
  const std::vector<WorkerHello> hellos = GreetWorkers(links);
  ClusterTraffic traffic;
  traffic.workers = links.size();
  std::vector<size_t> in_flight(hellos.size(), 0), window;
  for (const WorkerHello& h : hellos) {
    const size_t fit = bytes_per_image > 0
                           ? h.memory_budget_bytes / bytes_per_image
                           : size_t(h.threads) + 1;
    window.push_back(std::clamp<size_t>(fit, 1, h.threads + 1));
  }
  size_t next = 0;
  auto feed = [&](int w) {
    for (; in_flight[w] < window[w] && next < tasks.size(); ++next) {
      ExtractTask task = tasks[next];
      task.index = next;
      Send(links, w, ClusterKind::kExtract, Encode(task), &traffic);
      ++in_flight[w];
    }
  };
  for (int w = 0; w < links.size(); ++w) feed(w);
  for (size_t done = 0; done < tasks.size(); ++done) {
    const ClusterMessage m =
        ReceiveResult(links, ClusterKind::kExtracted, &traffic);
    uint64_t index = 0;
    ExtractedImage image = DecodeExtracted(m.body, &index);
    if (index >= tasks.size()) {
      throw std::runtime_error("cluster worker: result of no task");
    }
    --in_flight.at(m.worker);
    commit(index, image);
    feed(m.worker);
  }
  return traffic;
}

ClusterTraffic MatchOnWorkers(
    WorkerLinks& links, const std::vector<std::pair<int64_t, int64_t>>& pairs,
    const FeatureSource& load, int pairs_per_batch,
    const std::function<void(MatchedPair&)>& commit) {
  const std::vector<WorkerHello> hellos = GreetWorkers(links);
  ClusterTraffic traffic;
  traffic.workers = links.size();
  const PairPartition partition = PartitionPairs(pairs, links.size());
  traffic.images_shared = partition.images_shared;
  std::vector<WorkerPlan> plans;
  for (int w = 0; w < links.size(); ++w) {
    const size_t per_batch =
        std::max({1, pairs_per_batch, hellos[w].pairs_per_call});
    plans.push_back(PlanBatches(pairs, partition.pairs_of_part[w], per_batch));
    plans.back().window = hellos[w].threads + 1;
  }
  auto feed = [&](int w) {
    WorkerPlan& plan = plans[w];
    for (; plan.in_flight < plan.window && plan.next < plan.batches.size();
         ++plan.next) {
      MatchBatch batch;
      batch.index = plan.next;
      for (const int64_t id : plan.first_needed[plan.next]) {
        batch.new_images.emplace_back(id, load(id));
      }
      traffic.images_sent += batch.new_images.size();
      batch.release = plan.last_needed[plan.next];
      batch.pairs = plan.batches[plan.next];
      Send(links, w, ClusterKind::kMatch, Encode(batch), &traffic);
      ++plan.in_flight;
    }
  };
  size_t batches = 0;
  for (int w = 0; w < links.size(); ++w) {
    batches += plans[w].batches.size();
    feed(w);
  }
  for (size_t done = 0; done < batches; ++done) {
    const ClusterMessage m =
        ReceiveResult(links, ClusterKind::kMatched, &traffic);
    MatchedBatch batch = DecodeMatchedBatch(m.body);
    --plans.at(m.worker).in_flight;
    for (MatchedPair& pair : batch.pairs) commit(pair);
    feed(m.worker);
  }
  return traffic;
}

}  // namespace obsfm
