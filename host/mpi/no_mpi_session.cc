// StartMpiSession of a build without MPI (OBSFM_MPI off).
#include <stdexcept>
#include <string>

#include "host/mpi/mpi_session.h"

namespace obsfm::host {

std::unique_ptr<ClusterSession> StartMpiSession(int*, char***) {
  if (LaunchedWorldSize() > 1) {
    throw std::runtime_error(
        "started as " + std::to_string(LaunchedWorldSize()) +
        " MPI ranks, but this obsfm was built without MPI (OBSFM_MPI off: "
        "install libopenmpi-dev and build again); every rank would redo the "
        "whole command on one workspace");
  }
  return nullptr;
}

}  // namespace obsfm::host
