// libFuzzer target: NURBS input, evaluators and constructors — `semform nurbs
// eval FILE` (curves and surfaces with derivatives) and `semform nurbs
// tessellate FILE --tolerance 0.05` (a solid from a profile by extrude, revolve, sweep or
// loft, its certified tessellation, exact area and volume) on the input.

#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string in = semform::fuzz::writeInput("nurbs.json", data, size);
  semform::fuzz::runCli({"nurbs", "eval", in});
  const std::string mesh = (semform::fuzz::workDir() / "mesh.ply").string();
  // At a fixed tolerance of 0.05 (the file's own is read and checked, not
  // used): finer ones cost seconds a run under the sanitizers.
  semform::fuzz::runCli({"nurbs", "tessellate", in, "--out", mesh, "--tolerance", "0.05", "--json"});
  return 0;
}
