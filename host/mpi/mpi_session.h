#pragma once

#include <memory>

#include "obsfm/cluster/cluster_session.h"

namespace obsfm::host {

// The MPI session when this process was started by an MPI launcher
// (mpirun, mpiexec, srun: it sets OMPI_COMM_WORLD_SIZE, PMI_SIZE or
// PMIX_RANK) and the build has MPI; otherwise none, and nothing of MPI is
// touched. MPI is initialised here (threads: serialized) and finalised
// when the session ends, after rank 0 has stopped the workers.
// A build without MPI refuses a launch of several ranks (each would run the
// whole command on the same workspace).
std::unique_ptr<ClusterSession> StartMpiSession(int* argc, char*** argv);

// The number of ranks an MPI launcher started (its environment), 0 when
// none did.
int LaunchedWorldSize();

}  // namespace obsfm::host
