#include <cstdlib>

#include "host/mpi/mpi_session.h"

namespace obsfm::host {
namespace {

int EnvInt(const char* name) {
  const char* v = std::getenv(name);
  return v && *v ? std::atoi(v) : 0;
}

}  // namespace

int LaunchedWorldSize() {
  // Open MPI's mpirun, PMI (srun --mpi=pmi2, MPICH), PMIx (srun --mpi=pmix,
  // whose step size Slurm states).
  if (const int n = EnvInt("OMPI_COMM_WORLD_SIZE")) return n;
  if (const int n = EnvInt("PMI_SIZE")) return n;
  if (std::getenv("PMIX_RANK")) {
    const int n = EnvInt("SLURM_STEP_NUM_TASKS");
    return n > 0 ? n : 1;
  }
  return 0;
}

}  // namespace obsfm::host
