// Shared pieces of the travsim command line: exit codes, errors, parsing helpers.
#pragma once

#include "common/errors.h"

#include "terrain/raster_io.h"

#include <CLI/CLI.hpp>

#include <array>
#include <stdexcept>
#include <string>

namespace travsim::cli {

/// Exit codes of every travsim command (documented in the README).
enum ExitCode : int { kExitOk = 0, kExitFailure = 1, kExitBadInput = 2, kExitNoPath = 3 };

/// Bad usage found after parsing (conflicting or inapplicable flags, malformed values): exit 2.
class UsageError : public InputError {
 public:
  using InputError::InputError;
};

/// No path between start and goal: exit code 3.
class NoPathError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// "A,B" -> two finite numbers; throws UsageError naming the flag.
std::array<double, 2> parsePair(const std::string& flag, const std::string& text);

/// "ROW,COL" -> two tile indices; throws UsageError for non-integers or values no grid has.
std::array<int, 2> parseTile(const std::string& text);

/// Adds --nodata, --height-scale, --height-offset-m, --input-resolution-m, --band to a command
/// that reads a terrain file.
void addRasterLoadOptions(CLI::App& cmd, terrain::RasterLoadOptions& options);

/// Every numeric flag of `app` and its subcommands refuses NaN, infinities, negative or overflowing
/// unsigned values (CLI11 would take them silently). Call once all commands are registered.
void addNumberChecks(CLI::App& app);

/// Registers `travsim terrain ...`.
void registerTerrainCommands(CLI::App& app);
/// Registers `travsim robots` and `travsim envelope`.
void registerSimCommands(CLI::App& app);
/// Registers `travsim trial`, `campaign`, `export`, `merge`.
void registerLabelCommands(CLI::App& app);
/// Registers `travsim train`, `evaluate`, `map`.
void registerLearnCommands(CLI::App& app);
/// Registers `travsim plan`, `compare`, `replay`.
void registerPlanCommands(CLI::App& app);
/// Registers `travsim render scene|maps|paths`.
void registerRenderCommands(CLI::App& app);
/// Registers `travsim pipeline`.
void registerPipelineCommands(CLI::App& app);
/// validate
void registerValidateCommands(CLI::App& app);
/// refine
void registerRefineCommands(CLI::App& app);
/// Registers `travsim import-urdf`.
void registerImportCommands(CLI::App& app);
/// Registers `travsim settle` and `patches`.
void registerPoseCommands(CLI::App& app);
/// Registers `travsim serve`.
void registerServeCommands(CLI::App& app);
/// Remembers the command line for manifests (main calls it once).
void setCommandLine(int argc, char** argv);
/// The command line as given, for manifests.
const std::string& commandLine();

}  // namespace travsim::cli
