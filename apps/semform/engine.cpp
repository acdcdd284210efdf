// The voxel engine's entry: every command, loaded by the executable
// (main.cpp) only for commands that sample, check or export.

#include "cli_common.h"

extern "C" __attribute__((visibility("default"))) int semform_engine_run(int argc, char** argv) {
  return semform::cli::run(std::vector<std::string>(argv + 1, argv + argc));
}
