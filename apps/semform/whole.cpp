// Every command of the command line in one process, the voxel engine's way
// (semform::cli::run): the tests compare the executable's own answers
// (cli.cpp's runHere) against it.

#include "cli_common.h"

int main(int argc, char** argv) {
  return semform::cli::run(std::vector<std::string>(argv + 1, argv + argc));
}
