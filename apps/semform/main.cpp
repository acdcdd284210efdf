// The semform executable: the command line of cli.cpp.

#include "cli_common.h"

int main(int argc, char** argv) {
  return semform::cli::run(std::vector<std::string>(argv + 1, argv + argc));
}
