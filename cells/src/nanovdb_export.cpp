#include "nanovdb_export.h"

#include "semform/nurbs/atomic_write.h"

#include <nanovdb/util/IO.h>
#include <nanovdb/util/OpenToNanoVDB.h>
#include <vector>

namespace semform::cells::detail {

void writeNanoVdb(const std::string& path, const openvdb::GridPtrVec& grids) {
  std::vector<nanovdb::GridHandle<nanovdb::HostBuffer>> handles;
  handles.reserve(grids.size());
  for (const auto& g : grids) {
    const auto f = openvdb::gridConstPtrCast<openvdb::FloatGrid>(g);
    // Values as they are (no quantisation, no dithering): the same
    // distances as model.vdb, voxel for voxel.
    handles.push_back(nanovdb::openToNanoVDB(*f, nanovdb::StatsMode::Default, nanovdb::ChecksumMode::Default, 0));
  }
  writeFileAtomically(
      path, [&](std::ostream& os) { nanovdb::io::writeGrids(os, handles, nanovdb::io::Codec::NONE); }, true);
}

} // namespace semform::cells::detail
