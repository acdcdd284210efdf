#pragma once

// Shared pieces of the semform command line: options, exit codes, output.

#include "semform/cells/cellular_model.h"
#include "semform/kernel/feature_model.h"
#include "semform/session/session.h"

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace semform::cli {

/// Exit codes (CLI.md).
enum ExitCode : int { kExitOk = 0, kExitInvalid = 1, kExitBadInput = 2, kExitInternal = 3 };

/// Bad command-line usage: exit code 2 with the message.
struct UsageError {
  std::string message;
};

/// Options common to every sub-command.
struct CommonOptions {
  bool json = false;
  bool quiet = false;
  int threads = 0;             ///< 0: all cores
  double voxelSize = 0;        ///< 0: the model's
  std::size_t memoryBytes = 0; ///< --memory MiB; 0: $SEMFORM_MEMORY_MIB or a quarter of physical memory
};

/// One sub-command's command line, parsed by CLI11 (Debian libcli11-dev):
/// the common options, the command's own options and flags, and its
/// positional arguments. Register them, then parse(); the references stay
/// valid for the object's life and hold the parsed values.
///
///     CommandLine cl(kCheckUsage, description);
///     const bool& voxelOnly = cl.flag("--voxel-only");
///     const std::string& model = cl.positional("MODEL");
///     if (!cl.parse(args))
///       return kExitOk; // --help: printed
///
/// Errors are UsageErrors: an unknown option (with "did you mean"), a
/// missing or extra positional argument, an option without a value or with
/// an empty one, an option given twice with different values (a repeated
/// flag is the flag), bad common values. `--threads N` limits TBB while the
/// object lives.
class CommandLine {
public:
  CommandLine(const char* usage, const char* description);
  ~CommandLine();
  CommandLine(const CommandLine&) = delete;
  CommandLine& operator=(const CommandLine&) = delete;

  /// `--name VALUE` or `--name=VALUE`; "" when absent.
  const std::string& option(const char* name);
  const bool& flag(const char* name);
  /// The next positional argument (all are required).
  const std::string& positional(const char* name);
  /// Parses `args` (without the command's name); false when --help was
  /// given, after printing "usage: <usage><description>".
  bool parse(const std::vector<std::string>& args);
  const CommonOptions& common() const { return common_; }

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  CommonOptions common_;
};

/// Prints a `--json` document after checking that every number in it is
/// finite: nlohmann writes NaN and infinity as `null`, so a non-finite
/// result (extreme weights, coordinates or knot spacing) would pass
/// silently. Throws InputError naming the first such value's pointer.
void printJson(const nlohmann::ordered_json& document);

/// A whole-number option's value within [lo, hi]; UsageError naming the
/// option and the range otherwise.
long long wholeNumberOption(const std::string& text, const std::string& option, long long lo, long long hi);
/// A positive, finite number option's value; UsageError naming the option otherwise.
double positiveNumberOption(const std::string& text, const std::string& option);

/// The session options the common options set (voxel size, memory budget).
session::SessionOptions sessionOptions(const CommonOptions& common);

/// Runs one command line (without the program name): the sub-command's exit
/// code, errors printed to stderr as CLI.md says (3 only for internal errors).
/// Every command, in this process (dispatch.cpp).
int run(std::vector<std::string> args);

/// What the executable runs without loading the voxel engine (main.cpp):
/// the usage, --version, an unknown command, `nurbs`, `solve` and, with
/// `refuseEdits`, an `edit` whose first operation the document alone
/// refuses (editRefusedOnDocument). nullopt: the engine runs the command.
std::optional<int> runHere(const std::vector<std::string>& args, bool refuseEdits);

/// Runs a command and turns what it throws into CLI.md's message and exit code.
int guarded(const std::function<int()>& command);

/// `semform edit`'s command line, registered the same way wherever it is parsed.
struct EditCommand {
  EditCommand();
  CommandLine cl;
  const std::string& out;
  const bool& accept;
  const bool& keepGoing;
  const bool& noHints;
  const bool& atomic;
  const std::string& model;
  const std::string& opsPath;
  /// The session options of an edit: no overlaps, no history.
  session::SessionOptions sessionOptions() const;
  /// OPS as read (one group with --atomic).
  std::vector<Operation> operations() const;
};

/// Prints an edit run as `semform edit` does (text or --json) and returns
/// its exit code; `written`: the model was written to `out`.
int reportEdit(const session::EditRun& run, std::size_t operations, const CommonOptions& common, const std::string& out,
               bool written);

/// `semform edit` when the document alone refuses its first operation (a
/// value outside its range, a relation broken, a removal that orphans
/// dependents) and neither --accept nor --keep-going asks for more: the
/// same report as the whole pipeline's, without sampling anything.
/// nullopt when the geometry has to decide.
std::optional<int> editRefusedOnDocument(const std::vector<std::string>& args);

int runNurbs(std::vector<std::string> args);
int runSolve(std::vector<std::string> args);
int runCells(std::vector<std::string> args);
int runExport(std::vector<std::string> args);
int runMesh(std::vector<std::string> args);
int runRender(std::vector<std::string> args);
int runCheck(std::vector<std::string> args);
int runEdit(std::vector<std::string> args);
int runValidateClass(std::vector<std::string> args);
int runServe(std::vector<std::string> args);
int runSweep(std::vector<std::string> args);
/// For the server's fuzz target: `semform serve MODEL` on a free loopback
/// port in this process (started on the first call), without its Host rule;
/// returns the port.
int startServerForFuzzing(const std::string& modelPath);

} // namespace semform::cli
