// `semform check MODEL` and `semform edit MODEL OPS` (CLI.md): validity
// maintenance on a model as it stands, and operations run one by one
// through the whole pipeline.

#include "cli_common.h"
#include "semform/session/session.h"
#include "semform/validity/checker.h"
#include "semform/validity/class_validation.h"

#include <cstdio>
#include <iostream>

namespace semform::cli {

namespace {
const char* kCheckUsage = "semform check MODEL [--json] [--voxel-size H] [--voxel-only] [--threads N]";
const char* kEditUsage = "semform edit MODEL OPS [--out FILE] [--accept] [--keep-going] [--no-hints] [--json] "
                         "[--voxel-size H] [--threads N]";

/// The report as `--json` (`document`, made by the session's code) or as text.
void print(const validity::Report& r, const CommonOptions& common, const nlohmann::ordered_json& document) {
  if (common.json)
    printJson(document);
  else if (!common.quiet)
    std::cout << validity::describe(r);
}
} // namespace

int runCheck(std::vector<std::string> args) {
  CommandLine cl(kCheckUsage,
                 "\n\nRuns full validity maintenance on the model as it stands: parameter ranges and relations, model\n"
                 "constraints, solving, curvature and continuity, boundary constraints and the nine interactions\n"
                 "(voxel candidates confirmed on the exact geometry; --voxel-only skips the confirmation, for\n"
                 "diagnosis). Exit code 0 when valid, 1 when not.\n");
  const bool& voxelOnly = cl.flag("--voxel-only");
  const std::string& model = cl.positional("MODEL");
  if (!cl.parse(args))
    return kExitOk;
  const CommonOptions& common = cl.common();
  session::SessionOptions so = sessionOptions(common);
  so.exact = !voxelOnly;
  so.exactTier = false; // no overlaps reported: the checks' own sampling
  session::Session session = session::Session::load(model, so);
  const validity::Report& r = session.checkReport();
  print(r, common, validity::toJson(r));
  return r.valid() ? kExitOk : kExitInvalid;
}

int runEdit(std::vector<std::string> args) {
  CommandLine cl(kEditUsage,
                 "\n\nApplies the operations in OPS one by one with validity maintenance. Each operation that leaves\n"
                 "the model valid is committed; the first that does not is reported (with \"operation\": N, from 0)\n"
                 "and the model stays at its last valid state (--accept keeps the invalid state instead and goes\n"
                 "on; --keep-going goes on from the last valid state with the next operation). Every refusal\n"
                 "is reported with its operation index, and the summary says which operations were committed,\n"
                 "refused and not tried. --out FILE writes the resulting model atomically. Exit code 0 when\n"
                 "every operation was committed valid, 1 otherwise.\n");
  const std::string& out = cl.option("--out");
  const bool& accept = cl.flag("--accept");
  const bool& keepGoing = cl.flag("--keep-going");
  const bool& noHints = cl.flag("--no-hints");
  const std::string& model = cl.positional("MODEL");
  const std::string& opsPath = cl.positional("OPS");
  if (!cl.parse(args))
    return kExitOk;
  const CommonOptions& common = cl.common();
  session::EditOptions eo;
  eo.accept = accept;
  eo.keepGoing = keepGoing;
  session::SessionOptions so = sessionOptions(common);
  so.hints = !noHints;
  so.exactTier = false;
  so.historyLimit = 0; // one list, no undo: nothing to keep
  const std::vector<Operation> ops = readOperations(opsPath, session::documentLimits(so));
  session::Session session = session::Session::load(model, so);
  const session::EditRun run = session.edit(ops, eo);
  const validity::Report& r = run.report;
  if (!out.empty() && session.solvable())
    session.save(out);
  if (common.json) {
    printJson(session::editDocument(run));
  } else if (!common.quiet) {
    // Every operation that was not committed valid, then the summary.
    using Status = session::OperationResult::Status;
    bool any = false;
    std::string committed, refused, notTried;
    for (std::size_t k = 0; k < run.operations.size(); ++k) {
      const auto& o = run.operations[k];
      const std::string index = std::to_string(k);
      std::string& list = o.status == Status::Refused ? refused : o.status == Status::NotTried ? notTried : committed;
      list += (list.empty() ? "" : ", ") + index;
      if (!o.report.valid()) {
        validity::Report shown = o.report;
        shown.operation = -1; // named in the line's head
        std::cout << "operation " << index << (o.status == Status::Refused ? " refused, " : " kept invalid, ")
                  << validity::describe(shown);
        any = true;
      }
    }
    if (!any)
      std::cout << validity::describe(r);
    std::cout << r.committed << " of " << ops.size() << " operation(s) committed"
              << (committed.empty() ? "" : " (" + committed + ")") << (refused.empty() ? "" : "; refused: " + refused)
              << (notTried.empty() ? "" : "; not tried: " + notTried)
              << (out.empty() || !session.solvable() ? "" : "; the model is written to " + out) << "\n";
  }
  return r.valid() && r.committed == static_cast<int>(ops.size()) ? kExitOk : kExitInvalid;
}

int runValidateClass(std::vector<std::string> args) {
  CommandLine cl("semform validate-class LIBRARY CLASS [--samples N] [--seed S] [--json] [--threads N]",
                 "\n\nSamples the class's parameter space (within its ranges and algebraic constraints, a fixed seed)\n"
                 "and reports where the class itself fails — solver, self-intersection, curvature, continuity —\n"
                 "with the parameter regions the failures concentrate in. Exit code 0 when every sample is valid.\n");
  const std::string& n = cl.option("--samples");
  const std::string& seed = cl.option("--seed");
  const std::string& library = cl.positional("LIBRARY");
  const std::string& className = cl.positional("CLASS");
  if (!cl.parse(args))
    return kExitOk;
  const CommonOptions& common = cl.common();
  // Whole numbers by the CLI's one parser ("12abc" and "1e400" are refused,
  // naming the option); a seed up to 2^53, exactly representable.
  const int samples = n.empty() ? 64 : static_cast<int>(wholeNumberOption(n, "--samples", 1, 1000000));
  const auto s = seed.empty() ? std::uint64_t{1}
                              : static_cast<std::uint64_t>(wholeNumberOption(seed, "--seed", 0, 9007199254740992LL));
  const validity::ClassValidation v = validity::validateClass(readModel(library), className, samples, s);
  if (common.json)
    printJson(validity::toJson(v));
  else if (!common.quiet)
    std::cout << validity::describe(v);
  return v.valid == v.samples ? kExitOk : kExitInvalid;
}

} // namespace semform::cli
