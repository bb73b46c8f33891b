#include "obsfm/exe/cluster_role.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <thread>

#include "obsfm/util/threading.h"

namespace obsfm::cli {

int ThreadsPerRank(const ClusterSession* cluster, int requested) {
  if (requested > 0 || !cluster || cluster->local_size() <= 1) {
    return requested;
  }
  // A launcher that bound the rank to its cores has shared the node.
  const int allowed = AllowedCores();
  const int node = static_cast<int>(std::thread::hardware_concurrency());
  if (allowed < node) return allowed;
  return std::max(1, node / cluster->local_size());
}

ClusterRole TakeClusterRole(ClusterSession* cluster, WorkerSetup setup) {
  if (!cluster || cluster->size() <= 1) return {};
  setup.num_threads = ThreadsPerRank(cluster, setup.num_threads);
  if (setup.memory_budget_bytes == 0) {
    setup.memory_budget_bytes =
        PhysicalMemoryBytes() / 2 / std::max(1, cluster->local_size());
  }
  if (cluster->rank() > 0) {
    // Rank 0 reports what matters (skipped images, the summary).
    if (spdlog::get_level() == spdlog::level::info) {
      spdlog::set_level(spdlog::level::warn);
    }
    ServeCoordinator(cluster->Coordinator(), setup);
    return {true, nullptr};
  }
  spdlog::info("cluster: {} ranks, {} on this node, {} threads each",
               cluster->size(), cluster->local_size(),
               ResolveNumThreads(setup.num_threads));
  ClusterRole role;
  role.workers = &cluster->Workers(
      [setup](CoordinatorLink& link) { ServeCoordinator(link, setup); });
  return role;
}

}  // namespace obsfm::cli
