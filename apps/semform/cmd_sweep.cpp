// `semform sweep MODEL SWEEP.json` (CLI.md §sweep): the model at many
// parameter values, in one process or spread over MPI ranks.

#include "cli_common.h"
#include "semform/kernel/json_writer.h"
#include "semform/nurbs/atomic_write.h"
#include "semform/session/sweep.h"
#include "spread.h"

#include <iostream>

namespace semform::cli {

int runSweep(std::vector<std::string> args) {
  const SilentRank silent;
  return guarded([&] {
    CommandLine cl("semform sweep MODEL SWEEP.json [--out FILE] [--json] [--voxel-size H] [--voxel-only] "
                   "[--threads N]",
                   "\n\nEvaluates the model at many parameter values (SWEEP.json: a grid or seeded random samples of\n"
                   "<feature>.<parameter> ranges or values) and reports each sample valid or not with its violations,\n"
                   "and the valid fraction. Under mpirun -np K the samples are spread over the ranks (rank 0 writes\n"
                   "the answer, the same whatever K); without it, in this process. --out FILE writes the --json\n"
                   "document to FILE. Exit code 0 when the sweep ran, whatever the samples' validity.\n");
    const std::string& out = cl.option("--out");
    const bool& voxelOnly = cl.flag("--voxel-only");
    const std::string& modelPath = cl.positional("MODEL");
    const std::string& sweepPath = cl.positional("SWEEP.json");
    if (!cl.parse(args))
      return kExitOk;
    const CommonOptions& common = cl.common();
    session::SessionOptions so = sessionOptions(common);
    so.exact = !voxelOnly;
    const ModelDocument model = readModel(modelPath, session::documentLimits(so));
    const session::SweepSpec spec = session::loadSweep(sweepPath, model);
    if (!out.empty())
      requireValidPath(out, "--out");
    const auto answer = session::runSweep(model, spec, so, processSpread());
    if (!answer)
      return kExitOk; // another rank writes it
    if (!out.empty()) {
      const std::string text = dumpFinite(*answer, 2) + "\n";
      writeFileAtomically(out, [&](std::ostream& o) { o << text; });
    }
    if (common.json)
      printJson(*answer);
    else if (!common.quiet)
      std::cout << session::describeSweep(*answer);
    return kExitOk;
  });
}

} // namespace semform::cli
