#pragma once

// Internal: the block-sparse label storage behind a CellularModel (OpenVDB
// types inside).

#include "level_set_internal.h"
#include "semform/cells/cellular_model.h"

#include <array>
#include <cstdint>
#include <memory>
#include <tuple>

namespace semform::cells {

using implicit::BlockKey;
using implicit::BlockMask;
using implicit::FeatureBlocks;
using implicit::FeatureBlocksPtr;
using implicit::kBlockDim;
using implicit::kBlockVoxels;

/// A mixed block's voxels: their owner-list ids (0: no owner) and their
/// components inside the block (0xffff: none). Immutable once its model is
/// built, and shared with the model's updates for as long as the block's
/// labels and list ids stay the same (copy-on-write: an update copied 32 MB
/// of unchanged labels and components on a 100-rod model).
struct MixedBlock {
  std::array<std::int32_t, kBlockVoxels> labels;
  std::array<std::uint16_t, kBlockVoxels> comp;
};

/// The labelled voxels: per block either one owner-list id (a uniform
/// block) or 512 of them (0: no owner).
struct LabelBlocks {
  std::vector<BlockKey> keys;                           ///< sorted, only blocks with an owner
  std::vector<std::int32_t> uniform;                    ///< the block's owner-list id, or -1 for a mixed block
  std::vector<std::shared_ptr<const MixedBlock>> mixed; ///< per block: its voxels when mixed, else null
};

/// Voxel faces of one block between two of its components, or a component
/// and one of a neighbour block's, or a component and unowned space: in
/// component terms, so that an update can keep the records of blocks it did
/// not touch.
struct FaceRecord {
  std::uint16_t a = 0, b = 0; ///< local components (0xffff: an unowned voxel)
  /// b's block: 0..5 the neighbour (-x, +x, -y, +y, -z, +z), 6 this one;
  /// 8 + d: none (unowned space across face d)
  std::uint8_t dir = 0;
  std::uint32_t count = 0;     ///< voxel faces
  std::uint32_t faceStart = 0; ///< its (feature, face) pairs: recordFaces[faceStart, faceStart + faceCount), sorted
  std::uint32_t faceCount = 0;
};

/// One connected component of a block's equally labelled voxels.
struct CompStat {
  std::uint32_t voxels = 0;
  /// Its owner-list id, kept here rather than read from the block's voxels:
  /// the passes over every component (cells, the lists in use) read these
  /// in order, where a look into each mixed block was a cache miss per
  /// block (most of those passes' time on a 100-rod model).
  std::int32_t label = 0;
  std::array<std::uint8_t, 3> lo{}, hi{}; ///< bounds in block coordinates (0..7)
};

/// Equally labelled voxels joining component `a` of a block to component
/// `b` of its neighbour along +axis.
struct LocalEdge {
  std::uint16_t a = 0, b = 0;
  std::uint8_t axis = 0;
  bool operator<(const LocalEdge& o) const { return std::tie(axis, a, b) < std::tie(o.axis, o.a, o.b); }
  bool operator==(const LocalEdge& o) const { return a == o.a && b == o.b && axis == o.axis; }
};

struct CellularModel::Impl {
  double h = 0;
  std::vector<std::vector<int>> lists{{}};
  std::vector<Cell> cells;
  std::vector<bool> additive;
  std::size_t featureCount = 0;
  std::vector<FeatureBlocksPtr> featureBlocks; ///< each feature's interior, for updates (shared between models)
  std::vector<std::shared_ptr<const implicit::Occupancy>> occupancy; ///< each feature's scan conversion (face lookups)
  LabelBlocks labels;
  std::vector<std::int32_t> cellOfComp; ///< cell of each component (see compBase)
  std::vector<std::uint32_t> compBase;  ///< per block: its first component
  std::vector<CompStat> compStats;      ///< per component (see compBase)
  std::vector<LocalEdge> edges;         ///< per block (from edgeStart[b] to edgeStart[b + 1]), kept by updates
  std::vector<std::uint32_t> edgeStart; ///< per block, like labels.keys, plus the end
  std::vector<CellFace> cellFaces;
  /// Every block's interface records, flat: block b's are
  /// records[recordStart[b], recordStart[b + 1]), their (feature, face)
  /// pairs in recordFaces. An update copies an untouched block's range: the
  /// model-wide gather then reads them in order, where records kept per
  /// block behind a pointer each (shared between models) were a cache miss
  /// per block and per record.
  std::vector<FaceRecord> records;
  std::vector<std::uint32_t> recordStart;
  std::vector<std::pair<int, int>> recordFaces;
};

BlockKey blockKey(const openvdb::Coord& origin);
openvdb::Coord blockOrigin(BlockKey key);

/// The owner-list ids as an OpenVDB Int32Grid (uniform blocks as tiles,
/// pruned), on the shared transform: for export and memory figures.
openvdb::Int32Grid::Ptr labelGrid(const CellularModel::Impl& impl);

/// The model level set: additive features united, subtractive ones removed,
/// in precedence order (export.cpp). Throws InputError when nothing is additive.
openvdb::FloatGrid::Ptr modelLevelSet(const std::vector<FeatureInput>& features);

} // namespace semform::cells
