#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace obsfm {

// Adds every subcommand of the interfaces spec to `app`; after parsing, `run`
// holds the action of the chosen one.
void RegisterCommands(CLI::App& app, std::function<int()>& run);

}  // namespace obsfm
