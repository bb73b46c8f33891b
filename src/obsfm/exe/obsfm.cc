// The obsfm command line: one executable, one subcommand per stage
// (see shared interfaces spec). Exit codes: 0 success, 2 bad input or usage,
// 1 any other failure.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <functional>
#include <iostream>
#include <map>

#include "host/register_backends.h"  // the one include of host/ in src/
#include "obsfm/compute/registry.h"
#include "obsfm/exe/commands.h"
#include "obsfm/util/error.h"
#include "obsfm/util/logging.h"

int main(int argc, char** argv) {
  using namespace obsfm;
  CLI::App app{
      "obsfm: Structure from Motion for oblique UAV images with match graphs "
      "from maximal spanning tree expansions"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "obsfm 0.1.0");
  int verbosity = 1;
  app.add_option("-v,--verbosity", verbosity,
                 "0 = warnings only, 1 = progress (default), 2 = debug")
      ->check(CLI::Range(0, 2));

  std::function<int()> run;
  RegisterCommands(app, run);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "error: %s (see --help)\n", e.what());
    return 2;
  }

  InitLogging(verbosity);
  host::RegisterComputeBackends(ComputeRegistry::Default());
  try {
    return run ? run() : 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
