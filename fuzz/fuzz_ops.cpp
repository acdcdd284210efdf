// libFuzzer target: an operations list against a fixed model — the input
// read as an OPS file (MODEL_FORMAT operations) and applied to
// fuzz/seeds/ops_model.json (a block with a boss and a blind hole, voxel
// size 2) in one live session, the way `semform edit`,
// the Python module and `semform serve` apply it. Checked besides the error
// contract: a refused operation leaves the session exactly as it was, the
// `--json` document has only finite numbers, and undoing every committed
// operation gives back the fixed model.

#include "fuzz_common.h"
#include "semform/kernel/model_document.h"
#include "semform/session/session.h"

namespace {

semform::session::Session& fixedSession() {
  static semform::session::Session* s = [] {
    // As `semform edit --no-hints`: the interval search of the hints re-runs
    // the pipeline dozens of times per refusal, too slow under the sanitizers.
    semform::session::SessionOptions o;
    o.exactTier = false;
    o.hints = false;
    return new semform::session::Session(
        semform::session::Session::load(std::string(SEMFORM_SOURCE_DIR) + "/fuzz/seeds/ops_model.json", o));
  }();
  return *s;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using semform::fuzz::finding;
  semform::session::Session& s = fixedSession();
  static const std::string fixed = s.documentJson().dump();
  const std::string path = semform::fuzz::writeInput("ops.json", data, size);
  // Undoes every committed operation: the fixed model must come back.
  const auto restore = [&](const char* what) {
    while (s.undo()) {
    }
    if (s.documentJson().dump() != fixed)
      finding(what, s.documentJson().dump());
  };
  std::vector<semform::Operation> ops;
  try {
    ops = semform::readOperations(path);
  } catch (const semform::InputError& e) {
    if (std::string(e.what()).find(path) == std::string::npos)
      finding("an OPS refusal that does not name the file", e.what());
    return 0;
  }
  // The first byte picks --accept (kept invalid but solvable states) and
  // --keep-going (refusals skipped).
  semform::session::EditOptions eo;
  eo.accept = size > 0 && (data[0] & 1);
  eo.keepGoing = size > 0 && (data[0] & 2);
  semform::session::EditRun run;
  try {
    run = s.edit(ops, eo);
  } catch (const semform::InputError& e) {
    // An operation that names what is not there (`semform edit` exits 2 with
    // the pointer): a refusal, after which the session must still be sound.
    if (std::string(e.what()).find(path) == std::string::npos)
      finding("an operation refusal that does not name the file", e.what());
    restore("a refused operation left the session changed");
    return 0;
  }
  const semform::validity::Report& r = run.report;
  const std::string after = s.documentJson().dump();
  if (r.committed == 0 && after != fixed)
    finding("nothing was committed but the document changed", after.substr(0, 4000));
  if (s.revision() != r.committed)
    finding("the revision is not the number of committed operations", std::to_string(s.revision()));
  std::ostringstream sink;
  std::streambuf* o = std::cout.rdbuf(sink.rdbuf());
  try {
    semform::cli::printJson(semform::session::editDocument(run));
  } catch (const semform::InputError& e) {
    std::cout.rdbuf(o);
    finding("a non-finite number in the edit report", e.what());
  }
  std::cout.rdbuf(o);
  restore("undoing every committed operation did not give back the fixed model");
  return 0;
}
