// The semform executable. It runs what needs no voxel engine itself — the
// usage, `nurbs`, `solve`, an edit the document alone refuses — and loads
// the engine (libsemform_engine.so: everything, with OpenVDB, CGAL and the
// rest) with dlopen only for commands that sample, check or export.
// Written by hand: binding OpenVDB's ~57 000 symbols at start-up took
// 50-60 ms of every command, a typo's refusal included; no loader option
// avoids it (libopenvdb is linked -z now), and a second executable would
// change the command line.

#include "cli_common.h"

#include <climits>
#include <cstdio>
#include <dlfcn.h>
#include <string>
#include <unistd.h>

namespace {

/// Where the engine is: next to the executable (the build tree), else the
/// installed place relative to it (CMake's SEMFORM_ENGINE_FROM_BIN).
std::string enginePath() {
  char self[PATH_MAX];
  const ssize_t n = ::readlink("/proc/self/exe", self, sizeof self - 1);
  std::string dir = n > 0 ? std::string(self, static_cast<std::size_t>(n)) : std::string();
  dir = dir.substr(0, dir.find_last_of('/') + 1);
  const std::string beside = dir + "libsemform_engine.so";
  if (::access(beside.c_str(), R_OK) == 0)
    return beside;
  return dir + SEMFORM_ENGINE_FROM_BIN;
}

} // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (const auto done = semform::cli::runHere(args, true))
    return *done;
  const std::string path = enginePath();
  void* engine = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!engine) {
    std::fprintf(stderr, "semform: internal error: cannot load the voxel engine %s: %s\n", path.c_str(), ::dlerror());
    return semform::cli::kExitInternal;
  }
  using Entry = int (*)(int, char**);
  const auto run = reinterpret_cast<Entry>(::dlsym(engine, "semform_engine_run"));
  if (!run) {
    std::fprintf(stderr, "semform: internal error: %s has no entry semform_engine_run\n", path.c_str());
    return semform::cli::kExitInternal;
  }
  return run(argc, argv);
}
