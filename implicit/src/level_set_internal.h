#pragma once

// Internal: the grids behind a LevelSet. Only implicit/ and cells/ sources
// include this (it pulls in OpenVDB).

#include "occupancy.h"
#include "semform/implicit/level_set.h"

#include <mutex>
#include <openvdb/openvdb.h>

namespace semform::implicit {

/// A sampled feature: its occupancy (scan conversion of the certified
/// tessellation, always present) and, made on first use, the narrow-band
/// signed-distance grid and closest-face grid (OpenVDB mesh-to-volume on the
/// same mesh) that measures, probes, rendering and export need.
struct LevelSet::Impl {
  std::string name;
  double voxelSize = 0;
  int narrowBand = 3;
  std::shared_ptr<const Occupancy> occupancy;
  /// SamplingOptions::distanceTolerance (0: the distances come from the occupancy's mesh).
  double distanceTolerance = 0;
  /// The certified error of the mesh the distances come from.
  double distanceError() const;

  /// The distance grid (negative inside, interior as tiles); built on first use, thread-safe.
  const openvdb::FloatGrid::Ptr& sdf() const;
  /// The closest-face grid on the distance grid's active voxels; built with it.
  const openvdb::Int32Grid::Ptr& faces() const;

private:
  void build() const;
  mutable std::once_flag once_;
  mutable openvdb::FloatGrid::Ptr sdf_;
  mutable openvdb::Int32Grid::Ptr faces_;
  mutable double distanceError_ = -1;
};

/// The transform every semform grid of voxel size h uses.
openvdb::math::Transform::Ptr sharedTransform(double voxelSize);

} // namespace semform::implicit
