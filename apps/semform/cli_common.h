#pragma once

// Shared pieces of the semform command line: options, exit codes, output.

#include "semform/cells/cellular_model.h"
#include "semform/kernel/feature_model.h"
#include "semform/session/session.h"

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace semform::cli {

/// Exit codes (CLI.md).
enum ExitCode : int { kExitOk = 0, kExitInvalid = 1, kExitBadInput = 2, kExitInternal = 3 };

/// Bad command-line usage: exit code 2 with the message.
struct UsageError {
  std::string message;
};

/// Options common to every sub-command, parsed out of the argument list.
struct CommonOptions {
  bool json = false;
  bool quiet = false;
  bool help = false;
  int threads = 0;             ///< 0: all cores
  double voxelSize = 0;        ///< 0: the model's
  std::size_t memoryBytes = 0; ///< --memory MiB; 0: $SEMFORM_MEMORY_MIB or a quarter of physical memory
};

/// Prints "usage: <usage><description>" when --help was given; returns whether it was.
bool printHelp(const CommonOptions& common, const char* usage, const char* description);

/// Prints a `--json` document after checking that every number in it is
/// finite: nlohmann writes NaN and infinity as `null`, so a non-finite
/// result (extreme weights, coordinates or knot spacing) would pass
/// silently. Throws InputError naming the first such value's pointer.
void printJson(const nlohmann::ordered_json& document);

/// The session options the common options set (voxel size, memory budget).
session::SessionOptions sessionOptions(const CommonOptions& common);

/// Removes the common options from args (throws UsageError on bad values).
CommonOptions parseCommonOptions(std::vector<std::string>& args);
/// Takes `--name VALUE` out of args; empty when absent.
std::string takeOption(std::vector<std::string>& args, const std::string& name);
/// Takes the flag `name` out of args; whether it was there.
bool takeFlag(std::vector<std::string>& args, const std::string& name);
/// Rejects leftover `--options` and checks the number of positional args.
void expectPositionals(const std::vector<std::string>& args, std::size_t n, const char* usage);

/// Runs one command line (without the program name): the sub-command's exit
/// code, errors printed to stderr as CLI.md says (3 only for internal errors).
int run(std::vector<std::string> args);

int runNurbs(std::vector<std::string> args);
int runSolve(std::vector<std::string> args);
int runCells(std::vector<std::string> args);
int runExport(std::vector<std::string> args);
int runRender(std::vector<std::string> args);
int runCheck(std::vector<std::string> args);
int runEdit(std::vector<std::string> args);
int runValidateClass(std::vector<std::string> args);

} // namespace semform::cli
