// The spread of this process (spread.h): the MPI plugin when mpirun
// started it, else this process alone.

#include "spread.h"

#include "mpi_plugin.h"
#include "semform/io/plugin.h"
#include "semform/nurbs/error.h"

#include <cstdlib>
#include <dlfcn.h>
#include <iostream>
#include <mutex>
#include <stdexcept>

namespace semform::cli {

namespace {

/// The first of `vars` that is set, as a number; -1 when none is.
int envNumber(std::initializer_list<const char*> vars) {
  for (const char* v : vars)
    if (const char* s = std::getenv(v); s && *s) {
      char* end = nullptr;
      const long x = std::strtol(s, &end, 10);
      if (end && *end == '\0' && x >= 0 && x < (1L << 30))
        return static_cast<int>(x);
    }
  return -1;
}

/// The number of ranks mpirun's environment gives; -1 when it gives none.
int launchedSizeVar() {
  return envNumber({"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"});
}

struct Plugin {
  detail::MpiEntry entry = nullptr;
  std::string why;
};

const Plugin& plugin() {
  static Plugin p;
  static std::once_flag once;
  std::call_once(once, [] {
#ifdef SEMFORM_MPI_PLUGIN_BUILT
    // RTLD_GLOBAL: OpenMPI loads its own components with dlopen, and they
    // resolve libmpi's symbols in the global scope.
    p.entry = reinterpret_cast<detail::MpiEntry>(io::loadPluginEntry(
        {"libsemform_mpi.so", "SEMFORM_MPI_PLUGIN", SEMFORM_MPI_PLUGIN_BUILT, SEMFORM_MPI_PLUGIN_INSTALLED},
        detail::kMpiEntry, RTLD_NOW | RTLD_GLOBAL, &p.why));
    if (!p.entry && p.why.rfind("not found", 0) == 0)
      p.why = "libsemform_mpi.so (the MPI plugin) was " + p.why;
#else
    p.why = "this semform was built without MPI (Debian's libopenmpi-dev was not installed when it was configured)";
#endif
  });
  return p;
}

} // namespace

int launchedRank() {
  const int r = envNumber({"OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK"});
  return r < 0 ? 0 : r;
}

int launchedSize() {
  const int s = launchedSizeVar();
  return s < 1 ? 1 : s;
}

bool mpiAvailable(std::string* why) {
  const Plugin& p = plugin();
  if (!p.entry && why)
    *why = p.why;
  return p.entry != nullptr;
}

SilentRank::SilentRank() : quiet_(launchedRank() != 0) {
  if (quiet_) {
    out_ = std::cout.rdbuf(nullptr);
    err_ = std::cerr.rdbuf(nullptr);
  }
}

SilentRank::~SilentRank() {
  if (quiet_) {
    std::cout.clear();
    std::cerr.clear();
    std::cout.rdbuf(out_);
    std::cerr.rdbuf(err_);
  }
}

validity::Spread processSpread() {
  if (launchedSizeVar() < 1) // not started by mpirun
    return validity::spreadHere;
  std::string why;
  if (!mpiAvailable(&why)) {
    if (launchedSize() == 1)
      return validity::spreadHere;
    throw InputError("mpirun", "started as " + std::to_string(launchedSize()) +
                                   " ranks, but the samples cannot be spread: " + why +
                                   "; every rank would compute every sample (run it without mpirun)");
  }
  return [](std::size_t n, const validity::ChunkWork& work) -> std::optional<std::vector<std::string>> {
    detail::MpiSpreadCall call;
    call.n = n;
    call.work = &work;
    plugin().entry(&call);
    if (call.failure == detail::MpiSpreadCall::Failure::Input)
      throw InputError(call.item, call.message);
    if (call.failure == detail::MpiSpreadCall::Failure::Internal)
      throw std::runtime_error(call.message);
    return std::move(call.results);
  };
}

} // namespace semform::cli
