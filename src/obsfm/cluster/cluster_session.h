#pragma once

#include <functional>
#include <string>
#include <vector>

#include "obsfm/cluster/links.h"

namespace obsfm {

// This process's place in a distributed run (`mpirun -np N obsfm ...`;
// host/ implements it over MPI): rank 0 owns the workspace and its
// database and coordinates; every rank works, rank 0 on a thread of its
// own. None (a null session) is a plain run.
class ClusterSession {
 public:
  virtual ~ClusterSession() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  virtual int local_rank() const = 0;  // among the ranks on this node
  virtual int local_size() const = 0;
  // Rank 0: the workers, one per rank; rank 0's own (worker 0) is a thread
  // running `serve`, started at the first call. The session stops them all
  // when it ends.
  virtual WorkerLinks& Workers(
      const std::function<void(CoordinatorLink&)>& serve) = 0;
  // Ranks > 0: rank 0.
  virtual CoordinatorLink& Coordinator() = 0;
  // This rank's way out, whatever the command did (served, failed before
  // serving, had nothing to serve): called once on every rank, with the
  // rank's error (empty when none). Rank 0 stops every worker and returns
  // the errors the worker ranks reported and it did not receive in the run
  // ("rank 2: ..."), its own left out; a worker rank sends its error to
  // rank 0 and waits to be stopped. No rank can then wait for another that
  // has left.
  virtual std::vector<std::string> End(const std::string& error) = 0;
};

}  // namespace obsfm
