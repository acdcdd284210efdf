// `semform edit`'s command line and report, and the edits the executable
// refuses itself: an operation the document alone refuses needs no voxel
// engine (main.cpp), and its report is the pipeline's own (the same
// document_check.cpp stages, the same report writers).

#include "cli_common.h"
#include "semform/validity/document_check.h"

#include <iostream>

namespace semform::cli {

namespace {
const char* kEditUsage = "semform edit MODEL OPS [--out FILE] [--accept] [--keep-going] [--atomic] [--no-hints] "
                         "[--json] [--voxel-size H] [--threads N]";
const char* kEditDescription =
    "\n\nApplies the operations in OPS one by one with validity maintenance. Each operation that leaves\n"
    "the model valid is committed; the first that does not is reported (with \"operation\": N, from 0)\n"
    "and the model stays at its last valid state (--accept keeps the invalid state instead and goes\n"
    "on; --keep-going goes on from the last valid state with the next operation). Every refusal\n"
    "is reported with its operation index, and the summary says which operations were committed,\n"
    "refused and not tried. --out FILE writes the resulting model atomically. Exit code 0 when\n"
    "every operation was committed valid, 1 otherwise. --atomic applies the whole list as one group\n"
    "(MODEL_FORMAT.md): checked once at its end, committed or refused whole (parameters tied by a\n"
    "relation change together); it is then reported as one operation.\n";
} // namespace

EditCommand::EditCommand()
    : cl(kEditUsage, kEditDescription), out(cl.option("--out")), accept(cl.flag("--accept")),
      keepGoing(cl.flag("--keep-going")), noHints(cl.flag("--no-hints")), atomic(cl.flag("--atomic")),
      model(cl.positional("MODEL")), opsPath(cl.positional("OPS")) {}

session::SessionOptions EditCommand::sessionOptions() const {
  session::SessionOptions so = cli::sessionOptions(cl.common());
  so.hints = !noHints;
  so.exactTier = false;
  so.historyLimit = 0; // one list, no undo: nothing to keep
  return so;
}

std::vector<Operation> EditCommand::operations() const {
  std::vector<Operation> ops = readOperations(opsPath, session::documentLimits(sessionOptions()));
  if (atomic && !ops.empty())
    ops = {groupOf(ops)};
  return ops;
}

int reportEdit(const session::EditRun& run, std::size_t operations, const CommonOptions& common, const std::string& out,
               bool written) {
  const validity::Report& r = run.report;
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
    std::cout << r.committed << " of " << operations << " operation(s) committed"
              << (committed.empty() ? "" : " (" + committed + ")") << (refused.empty() ? "" : "; refused: " + refused)
              << (notTried.empty() ? "" : "; not tried: " + notTried)
              << (written ? "; the model is written to " + out : "") << "\n";
  }
  return r.valid() && r.committed == static_cast<int>(operations) ? kExitOk : kExitInvalid;
}

std::optional<int> editRefusedOnDocument(const std::vector<std::string>& args) {
  EditCommand c;
  if (!c.cl.parse(args))
    return kExitOk;
  if (c.accept || c.keepGoing)
    return std::nullopt; // the later operations need the pipeline
  // As runEdit reads them (the same errors for bad input) ...
  const session::SessionOptions so = c.sessionOptions();
  const std::vector<Operation> ops = c.operations();
  const ModelDocument doc = readModel(c.model, session::documentLimits(so));
  if (ops.empty())
    return std::nullopt;
  validateOperations(doc, ops);
  // ... and the first operation through the stages that need no geometry:
  // ranges and relations on the document alone (nothing solved), and for a
  // removal or a group the dependency analysis on the solved model first.
  validity::Report refusal;
  try {
    if (ops[0].kind == Operation::Kind::Remove || ops[0].kind == Operation::Kind::Group) {
      const FeatureModel start(doc);
      validity::DocumentTrial t = validity::tryOnDocument(start, ops[0], false, false);
      if (t.dependency || t.documentOnly)
        refusal = std::move(t.report);
    } else {
      refusal.violations = validity::refusedOnDocument(doc, ops[0]);
    }
  } catch (const FeatureError&) {
    return std::nullopt; // the pipeline reports the starting state's violations
  } catch (const InputError&) {
    return std::nullopt; // the session names the operation in it
  }
  if (refusal.valid())
    return std::nullopt;
  session::EditRun run;
  run.operations.resize(ops.size()); // not tried, after the first
  session::OperationResult& first = run.operations[0];
  first.status = session::OperationResult::Status::Refused;
  first.report = std::move(refusal);
  validity::prefixWithOperation(first.report, doc, ops[0]);
  first.report.operation = 0;
  run.report = first.report;
  run.report.committed = 0;
  const bool written = !c.out.empty();
  if (written)
    writeModel(doc, c.out); // the model as it was (Session::save)
  return reportEdit(run, ops.size(), c.cl.common(), c.out, written);
}

} // namespace semform::cli
