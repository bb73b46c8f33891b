#include "obsfm/exe/commands.h"

namespace obsfm {

void RegisterCommands(CLI::App& app, std::function<int()>& run,
                      ClusterSession* cluster) {
  cli::AddPairsCommand(app, run);
  cli::AddExtractCommand(app, run, cluster);
  cli::AddMatchCommand(app, run, cluster);
  cli::AddMapCommand(app, run);

  cli::AddRunCommand(app, run, cluster);
  cli::AddDemoCommand(app, run);
  cli::AddEvalCommand(app, run);

  cli::AddDevicesCommand(app, run);
}

bool IsDistributedCommand(const std::string& name) {
  return name == "extract" || name == "match" || name == "run";
}

}  // namespace obsfm
