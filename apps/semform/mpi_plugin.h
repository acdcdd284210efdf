#pragma once

// The one call between the command line (spread.cpp) and the MPI plugin
// libsemform_mpi.so (mpi_plugin.cpp, the only code that links OpenMPI).
// Both sides are built together by the same compiler, so the call passes
// C++ objects; no exception crosses it. The plugin is loaded only in a
// process mpirun started: every other command pays nothing for MPI.

#include "semform/validity/spread.h"

#include <optional>
#include <string>
#include <vector>

namespace semform::cli::detail {

struct MpiSpreadCall {
  std::size_t n = 0;
  const validity::ChunkWork* work = nullptr;
  std::optional<std::vector<std::string>> results; ///< rank 0: every result in order
  int rank = 0, size = 1;
  /// What went wrong (on this rank or another: the first failure rank 0
  /// saw); every rank returns after the others have stopped.
  enum class Failure { None, Input, Internal } failure = Failure::None;
  std::string item, message; ///< an InputError's item and message, or an internal error's text
};

/// The plugin's entry point, looked up by name: initialises MPI, spreads
/// the samples, finalises MPI (once per process).
inline constexpr const char* kMpiEntry = "semform_mpi_spread";
using MpiEntry = void (*)(MpiSpreadCall*);

} // namespace semform::cli::detail
