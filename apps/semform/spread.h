#pragma once

// How this process spreads independent samples (sweep, validate-class):
// over MPI ranks when mpirun started it (OpenMPI's environment says so),
// else in this process.

#include "semform/validity/spread.h"

#include <iosfwd>
#include <string>

namespace semform::cli {

/// This process's rank and the number of ranks as mpirun launched it
/// (OMPI_COMM_WORLD_RANK / _SIZE, or PMI_RANK / PMI_SIZE); 0 and 1 when
/// it was not launched by mpirun.
int launchedRank();
int launchedSize();

/// The spread for this process: over MPI when launched by mpirun (every
/// rank computes samples, rank 0 among them, and rank 0 gets the answer),
/// else spreadHere. Under mpirun without the MPI plugin (a build without
/// OpenMPI), or if it does not load: InputError saying so (one rank may
/// still run alone: -np 1 goes on in this process).
validity::Spread processSpread();

/// On a rank other than 0 nothing is printed (rank 0 writes the answer
/// and names any error once): std::cout and std::cerr are silenced while
/// the object lives.
class SilentRank {
public:
  SilentRank();
  ~SilentRank();
  SilentRank(const SilentRank&) = delete;
  SilentRank& operator=(const SilentRank&) = delete;

private:
  bool quiet_;
  std::streambuf* out_ = nullptr;
  std::streambuf* err_ = nullptr;
};

/// Whether this build has the MPI plugin (and why not).
bool mpiAvailable(std::string* why = nullptr);

} // namespace semform::cli
