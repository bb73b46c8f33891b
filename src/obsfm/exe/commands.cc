#include "obsfm/exe/commands.h"

namespace obsfm {

void RegisterCommands(CLI::App& app, std::function<int()>& run) {
  cli::AddPairsCommand(app, run);
  cli::AddExtractCommand(app, run);
  cli::AddMatchCommand(app, run);
  cli::AddMapCommand(app, run);

  cli::AddRunCommand(app, run);
  cli::AddDemoCommand(app, run);
  cli::AddEvalCommand(app, run);

  cli::AddDevicesCommand(app, run);
}

}  // namespace obsfm
