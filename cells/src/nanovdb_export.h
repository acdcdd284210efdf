#pragma once

// DIR/model.nvdb (CLI.md export): the exported level sets as NanoVDB grids
// (Debian's libnanovdb-dev), for GPU solvers. In a file of its own:
// OpenToNanoVDB.h is a large template, compiled here only.

#include <openvdb/openvdb.h>
#include <string>

namespace semform::cells::detail {

/// Writes the float level sets `grids` (names, transforms and the level-set
/// class kept) to `path` atomically; InputError naming the path on failure.
void writeNanoVdb(const std::string& path, const openvdb::GridPtrVec& grids);

} // namespace semform::cells::detail
