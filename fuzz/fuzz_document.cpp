// libFuzzer target: the model document reader and the solver — `semform solve
// MODEL --json` on the input (every feature solved, its exact B-rep built
// and measured).

#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string model = semform::fuzz::writeInput("model.json", data, size);
  semform::fuzz::runCli({"solve", model, "--json"});
  return 0;
}
