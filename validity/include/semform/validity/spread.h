#pragma once

// How independent samples are spread over workers (CLI.md §sweep): the
// sweep and class validation hand their samples to a Spread, which runs
// them in this process or over MPI ranks (apps/semform/spread.h) and
// gives the results back in sample order. Results travel as text, so a
// result computed on another rank is the one computed here, byte for byte.

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace semform::validity {

/// Computes samples [begin, end) on this worker, in that order (a worker
/// walks its samples so that consecutive ones differ little), one text
/// each. It may keep state between calls (an incremental session).
using ChunkWork = std::function<std::vector<std::string>(std::size_t begin, std::size_t end)>;

/// Runs samples [0, n) through `work` and returns every result in sample
/// order on the process that writes the answer, nullopt on the others. A
/// spread may split [0, n) into chunks in any way: a result must depend on
/// its sample alone.
using Spread = std::function<std::optional<std::vector<std::string>>(std::size_t n, const ChunkWork& work)>;

/// In this process: the whole range as one chunk.
inline std::optional<std::vector<std::string>> spreadHere(std::size_t n, const ChunkWork& work) {
  return n == 0 ? std::vector<std::string>{} : work(0, n);
}

} // namespace semform::validity
