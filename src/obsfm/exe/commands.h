#pragma once

#include <CLI/CLI.hpp>
#include <functional>

#include "obsfm/cluster/cluster_session.h"

namespace obsfm {

// Adds every subcommand of docs/interfaces.md to `app`; after parsing, `run`
// holds the action of the chosen one. `cluster`: the MPI run this process
// is a rank of (none: a plain run); extract, match and run spread their work
// over it (cluster_role.h).
void RegisterCommands(CLI::App& app, std::function<int()>& run,
                      ClusterSession* cluster);

// Whether a command spreads over the ranks of an MPI run (the others run on
// rank 0 alone).
bool IsDistributedCommand(const std::string& name);

namespace cli {

// One subcommand each, in <name>_command.cc.
void AddPairsCommand(CLI::App& app, std::function<int()>& run);
void AddExtractCommand(CLI::App& app, std::function<int()>& run,
                       ClusterSession* cluster);
void AddMatchCommand(CLI::App& app, std::function<int()>& run,
                     ClusterSession* cluster);
void AddMapCommand(CLI::App& app, std::function<int()>& run);
void AddRunCommand(CLI::App& app, std::function<int()>& run,
                   ClusterSession* cluster);
void AddDemoCommand(CLI::App& app, std::function<int()>& run);
void AddEvalCommand(CLI::App& app, std::function<int()>& run);
void AddDevicesCommand(CLI::App& app, std::function<int()>& run);

}  // namespace cli
}  // namespace obsfm
