#pragma once

#include "obsfm/cluster/cluster_session.h"
#include "obsfm/cluster/worker.h"

namespace obsfm::cli {

// A distributed command's part in an MPI run (extract, match, run).
struct ClusterRole {
  bool served = false;             // a worker rank, done serving rank 0
  WorkerLinks* workers = nullptr;  // rank 0 of several: its stages' workers
};

// Ranks > 0 serve rank 0 with `setup` until it stops them; rank 0 gets the
// workers, its own among them. Without a session, or alone, neither.
ClusterRole TakeClusterRole(ClusterSession* cluster, WorkerSetup setup);

// Threads of a rank for `requested` 0: the cores the launcher bound it to,
// else the node's cores shared among its ranks.
int ThreadsPerRank(const ClusterSession* cluster, int requested);

// The node's local rank for --device lists (0 without a session).
inline int LocalRank(const ClusterSession* cluster) {
  return cluster ? cluster->local_rank() : 0;
}

}  // namespace obsfm::cli
