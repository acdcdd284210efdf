#pragma once

// Internal: the OpenVDB grids behind a LevelSet. Only implicit/ and cells/
// sources include this (it pulls in OpenVDB).

#include "semform/implicit/level_set.h"

#include <openvdb/openvdb.h>

namespace semform::implicit {

struct LevelSet::Impl {
  std::string name;
  double voxelSize = 0;
  int narrowBand = 3;
  double tessellationError = 0;
  openvdb::FloatGrid::Ptr sdf;
  openvdb::Int32Grid::Ptr faces;
};

/// The transform every semform grid of voxel size h uses.
openvdb::math::Transform::Ptr sharedTransform(double voxelSize);

} // namespace semform::implicit
