#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace obsfm {

// Adds every subcommand of the interfaces spec to `app`; after parsing, `run`
// holds the action of the chosen one.
void RegisterCommands(CLI::App& app, std::function<int()>& run);

namespace cli {

// One subcommand each, in <name>_command.cc.
void AddPairsCommand(CLI::App& app, std::function<int()>& run);
void AddExtractCommand(CLI::App& app, std::function<int()>& run);
void AddMatchCommand(CLI::App& app, std::function<int()>& run);
void AddMapCommand(CLI::App& app, std::function<int()>& run);
void AddRunCommand(CLI::App& app, std::function<int()>& run);
void AddDemoCommand(CLI::App& app, std::function<int()>& run);
void AddEvalCommand(CLI::App& app, std::function<int()>& run);
void AddDevicesCommand(CLI::App& app, std::function<int()>& run);

}  // namespace cli
}  // namespace obsfm
