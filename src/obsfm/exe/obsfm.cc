// The obsfm command line: one executable, one subcommand per stage
// (see docs/interfaces.md). Exit codes: 0 success, 2 bad input or usage,
// 3 no result (no model), 1 any other failure.
#include <glog/logging.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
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
  std::fflush(stdout);  // what the command printed comes first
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

// What a rank's command came to: its exit code and error line (empty
// when none).
struct Outcome {
  int code = 0;
  std::string error;
};

// "PATH: cannot create directories: Read-only file system" for the
// standard library's "filesystem error: cannot create directories:
// Read-only file system [PATH]"; a folder the user may not write, or a
// path through a file, is bad input (2), anything else a failure (1).
Outcome FilesystemFailure(const std::filesystem::filesystem_error& e) {
  std::string what = e.what();
  const std::string prefix = "filesystem error: ";
  if (what.rfind(prefix, 0) == 0) what.erase(0, prefix.size());
  const std::string path = e.path1().string();
  if (!path.empty()) {
    const size_t at = what.rfind(" [" + path + "]");
    if (at != std::string::npos) what.erase(at);
    what = path + ": " + what;
  }
  const std::errc code = static_cast<std::errc>(e.code().value());
  const bool input = code == std::errc::permission_denied ||
                     code == std::errc::read_only_file_system ||
                     code == std::errc::not_a_directory ||
                     code == std::errc::is_a_directory ||
                     code == std::errc::file_exists ||
                     code == std::errc::operation_not_permitted ||
                     code == std::errc::no_such_file_or_directory;
  return {input ? 2 : 1, what};
}

// Parses the command line and runs the command. A rank above 0 prints no
// help and runs only the commands that spread over the ranks: it reports
// their errors to rank 0, and has no error of any other command.
Outcome ParseAndRun(CLI::App& app, const std::function<int()>& run, int argc,
                    char** argv, const int& verbosity, bool worker_rank) {
  using namespace obsfm;
  const auto distributed = [&] {
    return !app.get_subcommands().empty() &&
           IsDistributedCommand(app.get_subcommands().front()->get_name());
  };
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help, --version
    return {worker_rank ? 0 : app.exit(e), ""};
  } catch (const CLI::ParseError& e) {
    if (worker_rank && !distributed()) return {};
    const std::string unknown = UnknownCommand(app, argc, argv);
    return {2, (unknown.empty() ? EchoText(e.what(), 300) : unknown) +
                   " (see --help)"};
  }
  if (worker_rank && !distributed()) return {};
  InitLogging(verbosity);
  // Ceres logs through glog: its warnings (a linear solve that failed, and
  // the trust region that shrank past it) are debug output here.
  google::InitGoogleLogging(argv[0]);
  FLAGS_logtostderr = true;
  FLAGS_minloglevel = verbosity >= 2 ? google::GLOG_INFO : google::GLOG_ERROR;
  UseOneBlasThreadPerCaller();
  host::RegisterComputeBackends(ComputeRegistry::Default());
  try {
    return {run ? run() : 0, ""};
  } catch (const InputError& e) {
    return {2, e.what()};
  } catch (const NoResultError& e) {
    return {3, e.what()};
  } catch (const std::filesystem::filesystem_error& e) {
    return FilesystemFailure(e);
  } catch (const std::invalid_argument& e) {
    return {2, e.what()};
  } catch (const std::exception& e) {
    return {1, e.what()};
  }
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
  const bool worker_rank = cluster && cluster->rank() > 0;
  Outcome outcome = ParseAndRun(app, run, argc, argv, verbosity, worker_rank);
  if (!cluster) {
    if (!outcome.error.empty()) PrintError(outcome.error);
    return outcome.code;
  }
  // Every rank leaves through the session, whatever happened: rank 0 says
  // why it failed before it waits for the workers to stop, then why they
  // did.
  if (!worker_rank && !outcome.error.empty()) PrintError(outcome.error);
  try {
    for (const std::string& failure : cluster->End(outcome.error)) {
      PrintError(failure);
    }
  } catch (const std::exception& e) {
    PrintError(e.what());
    if (outcome.code == 0) outcome.code = 1;
  }
  return outcome.code;
}
