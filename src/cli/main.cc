// travsim: the command-line front end. Each command group lives in its own cmd_*.cc file; this file
// only assembles them and turns every failure into one message and an exit code.
#include "cli/cli_common.h"
#include "common/cluster.h"
#include "label/campaign.h"
#include "cli/version.h"
#include "label/store.h"
#include "app/pipeline.h"
#include "plan/route.h"
#include "service/service.h"
#include "sim/robot.h"
#include "sim/world.h"
#include "terrain/heightmap.h"

#include <iostream>
#include <string>

namespace {

// CLI11 reports an unknown command word as "A subcommand is required"; name the word instead.
void checkCommandWords(CLI::App& app, int argc, char** argv) {
  CLI::App* level = &app;
  std::string path = "travsim";
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (word.empty() || word[0] == '-') return;
    const auto subs = level->get_subcommands([](CLI::App*) { return true; });
    if (subs.empty()) return;
    CLI::App* next = nullptr;
    std::string valid;
    for (CLI::App* s : subs) {
      if (s->get_name() == word) next = s;
      valid += (valid.empty() ? "" : ", ") + s->get_name();
    }
    if (!next) {
      throw travsim::cli::UsageError("unknown command '" + word + "' for '" + path + "' (valid: " +
                                     valid + ")");
    }
    level = next;
    path += " " + word;
  }
}

// The exceptions that mean "the input or the usage is wrong" (exit 2); anything else is exit 1.
// Every module's bad-input error derives from travsim::InputError (common/errors.h).
bool isBadInput(const std::exception& e) { return dynamic_cast<const travsim::InputError*>(&e) != nullptr; }

}  // namespace

int main(int argc, char** argv) {
  using namespace travsim::cli;
  // Under mpirun every rank but 0 only runs the trials rank 0 hands out (common/cluster.h).
  const travsim::cluster::Session mpi(&argc, &argv);
  if (travsim::cluster::launched() && travsim::cluster::rank() > 0) {
    try {
      travsim::label::serveClusterJobs();
    } catch (const std::exception& e) {
      std::cerr << "travsim: MPI rank " << travsim::cluster::rank() << " failed: " << e.what() << "\n";
      return kExitFailure;
    }
    return kExitOk;
  }
  CLI::App app{"travsim " TRAVSIM_VERSION
               " - robot traversal simulator and labelling tool (MuJoCo)\n"
               "Exit codes: 0 ok, 2 bad usage or bad input, 3 no path (plan), 1 anything else."};
  app.set_version_flag("--version", std::string("travsim ") + TRAVSIM_VERSION);
  app.require_subcommand(1);
  app.fallthrough(false);
  registerTerrainCommands(app);
  registerSimCommands(app);
  registerLabelCommands(app);
  registerLearnCommands(app);
  registerPlanCommands(app);
  registerRenderCommands(app);
  registerPipelineCommands(app);
  registerValidateCommands(app);
  registerRefineCommands(app);
  registerServeCommands(app);
  registerImportCommands(app);
  registerPoseCommands(app);
  addNumberChecks(app);
  setCommandLine(argc, argv);

  try {
    checkCommandWords(app, argc, argv);
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    std::cerr << "travsim: error: " << e.what() << "\n(run with --help for usage)\n";
    return kExitBadInput;
  } catch (const NoPathError& e) {
    std::cerr << "travsim: " << e.what() << "\n";
    return kExitNoPath;
  } catch (const std::exception& e) {
    std::cerr << (isBadInput(e) ? "travsim: error: " : "travsim: failed: ") << e.what() << "\n";
    return isBadInput(e) ? kExitBadInput : kExitFailure;
  }
  return kExitOk;
}
