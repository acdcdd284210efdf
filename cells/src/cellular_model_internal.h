#pragma once

// Internal: the grids behind a CellularModel (OpenVDB types inside).

#include "level_set_internal.h"
#include "semform/cells/cellular_model.h"

namespace semform::cells {

struct CellularModel::Impl {
  double h = 0;
  std::vector<std::vector<int>> lists{{}};
  std::vector<Cell> cells;
  std::vector<bool> additive;
  std::size_t featureCount = 0;
  openvdb::Int32Grid::Ptr labels; ///< owner-list id per voxel (0: no owner)
  openvdb::Int32Grid::Ptr cellIds;
  std::vector<openvdb::CoordBBox> featureBoxes;        ///< index bbox of each feature's narrow band
  std::vector<openvdb::Int32Grid::ConstPtr> faceGrids; ///< each feature's closest-face grid
  std::vector<CellFace> cellFaces;                     ///< cell id + 1 per voxel
};

/// The model level set: additive features united, subtractive ones removed,
/// in precedence order (export.cpp). Throws InputError when nothing is additive.
openvdb::FloatGrid::Ptr modelLevelSet(const std::vector<FeatureInput>& features);

} // namespace semform::cells
