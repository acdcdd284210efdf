// `semform check MODEL` and `semform edit MODEL OPS` (CLI.md): validity
// maintenance on a model as it stands, and operations run one by one
// through the whole pipeline.

#include "cli_common.h"
#include "semform/session/session.h"
#include "semform/validity/checker.h"
#include "semform/validity/class_validation.h"
#include "spread.h"

#include <cstdio>
#include <iostream>

namespace semform::cli {

namespace {
const char* kCheckUsage = "semform check MODEL [--json] [--voxel-size H] [--voxel-only] [--threads N]";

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
  EditCommand c;
  if (!c.cl.parse(args))
    return kExitOk;
  session::EditOptions eo;
  eo.accept = c.accept;
  eo.keepGoing = c.keepGoing;
  const session::SessionOptions so = c.sessionOptions();
  const std::vector<Operation> ops = c.operations();
  session::Session session = session::Session::load(c.model, so);
  const session::EditRun run = session.edit(ops, eo);
  const bool written = !c.out.empty() && session.solvable();
  if (written)
    session.save(c.out);
  return reportEdit(run, ops.size(), c.cl.common(), c.out, written);
}

int runValidateClass(std::vector<std::string> args) {
  const SilentRank silent; // under mpirun, rank 0 alone prints
  return guarded([&] {
    CommandLine cl(
        "semform validate-class LIBRARY CLASS [--samples N] [--seed S] [--json] [--threads N]",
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
    const auto answer = validity::validateClass(readModel(library), className, samples, s, processSpread());
    if (!answer)
      return kExitOk; // another rank writes it
    const validity::ClassValidation& v = *answer;
    if (common.json)
      printJson(validity::toJson(v));
    else if (!common.quiet)
      std::cout << validity::describe(v);
    return v.valid == v.samples ? kExitOk : kExitInvalid;
  });
}

} // namespace semform::cli
