// The obsfm command line: one executable, one subcommand per stage
// (see shared interfaces spec). Exit codes: 0 success, 2 bad input or usage,
// 1 any other failure.
#include <glog/logging.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <functional>
#include <iostream>
#include <map>
#include <memory>

#include "host/mpi/mpi_session.h"    // the entry point's includes of host/:
#include "host/register_backends.h"  // the library never includes host/
#include "obsfm/compute/registry.h"
#include "obsfm/exe/commands.h"
#include "obsfm/util/error.h"
#include "obsfm/util/logging.h"
#include "obsfm/util/string_util.h"
#include "obsfm/util/threading.h"

namespace {

// One line whatever the message carries from an input: control characters
// escaped (no terminal escape sequence gets through), cut at 1000
// characters.
void PrintError(const std::string& message) {
  std::fprintf(stderr, "error: %s\n", obsfm::EchoText(message, 1000).c_str());
}

// "unknown command "frobnicate"; the commands: ..." when the first word is
// none (CLI11 says only that a subcommand is required); empty otherwise.
std::string UnknownCommand(CLI::App& app, int argc, char** argv) {
  if (!app.get_subcommands().empty()) return "";
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "-v" || arg == "--verbosity") {
      ++i;  // its value
      continue;
    }
    if (arg.empty() || arg[0] == '-') continue;
    std::string names;
    for (const CLI::App* sub :
         app.get_subcommands([](CLI::App*) { return true; })) {
      if (sub->get_name() == arg) return "";
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    return "unknown command \"" + obsfm::EchoText(arg, 40) +
           "\"; the commands: " + names;
  }
  return "";
}

}  // namespace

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

  // Under mpirun (or srun), this process's rank: MPI starts before the
  // command line is parsed (MPI_Init may take its own arguments).
  std::unique_ptr<ClusterSession> cluster;
  try {
    cluster = host::StartMpiSession(&argc, &argv);
  } catch (const std::exception& e) {
    PrintError(e.what());
    return 1;
  }
  std::function<int()> run;
  RegisterCommands(app, run, cluster.get());

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    const std::string unknown = UnknownCommand(app, argc, argv);
    std::fprintf(
        stderr, "error: %s (see --help)\n",
        unknown.empty() ? EchoText(e.what(), 300).c_str() : unknown.c_str());
    return 2;
  }

  // A command that does not spread over the ranks runs on rank 0 alone.
  if (cluster && cluster->rank() > 0 &&
      !IsDistributedCommand(app.get_subcommands().front()->get_name())) {
    return 0;
  }
  InitLogging(verbosity);
  // Ceres logs through glog: its warnings (a linear solve that failed, and
  // the trust region that shrank past it) are debug output here.
  google::InitGoogleLogging(argv[0]);
  FLAGS_logtostderr = true;
  FLAGS_minloglevel = verbosity >= 2 ? google::GLOG_INFO : google::GLOG_ERROR;
  UseOneBlasThreadPerCaller();
  host::RegisterComputeBackends(ComputeRegistry::Default());
  try {
    return run ? run() : 0;
  } catch (const InputError& e) {
    PrintError(e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    PrintError(e.what());
    return 2;
  } catch (const std::exception& e) {
    PrintError(e.what());
    return 1;
  }
}
