#pragma once

#include "semform/implicit/level_set.h"

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace semform::cells {

using nurbs::Vec3;

/// A feature as the cellular model sees it: its level set and nature, given
/// in precedence order (lowest first; DESIGN.md §3).
struct FeatureInput {
  std::string id;
  bool additive = true;
  implicit::LevelSet levelSet;
};

/// A cell: a 6-connected region of voxels with one owner list.
struct Cell {
  int id = 0;
  std::vector<int> owners; ///< feature indices, by precedence (lowest first)
  bool material = false;   ///< the highest-precedence owner is additive
  std::size_t voxels = 0;
  double volume = 0;           ///< voxels · h³ (model units cubed)
  std::vector<int> neighbours; ///< adjacent cells (sorted)
  bool touchesOutside = false; ///< shares a voxel face with space owned by no feature
  nurbs::Box3 bounds;          ///< world bounding box of its voxels
};

/// The interface between two adjacent cells, or between a cell and space
/// no feature owns, with the feature faces lying there.
struct CellFace {
  int cellA = 0;              ///< the lower cell id
  int cellB = -1;             ///< the other cell, or -1 for unowned space
  std::size_t voxelFaces = 0; ///< voxel faces between them
  double area = 0;            ///< voxelFaces · h² (a staircase: an upper estimate on slanted faces)
  /// (feature index, B-rep face index) of the faces of the features whose
  /// membership changes across the interface (read from their face grids).
  std::vector<std::pair<int, int>> featureFaces;
  bool onModelBoundary = false; ///< between material and non-material (unowned space is non-material)
};

struct FeatureVolume {
  double volume = 0;      ///< all cells it owns
  double contributed = 0; ///< cells whose state it decides (it is their highest-precedence owner)
};

struct Overlap {
  int a = 0, b = 0; ///< feature indices, a < b
  double volume = 0;
};

/// The cellular model of a set of features: owner lists interned in a
/// table, a label grid of owner-list ids, cells (deterministic ids: in the
/// order of their first voxel in tree order), adjacency and volumes.
/// Results do not depend on the thread count.
class CellularModel {
public:
  /// Builds the model; all level sets must share one voxel size
  /// (InputError naming the feature otherwise).
  static CellularModel build(const std::vector<FeatureInput>& features);

  /// The model after some features changed, re-labelling only the voxels
  /// of the region they cover before and after (their narrow bands'
  /// bounding boxes). `features` is the whole new list in the same order,
  /// of the same length or one longer (a feature added at the end);
  /// `changed` lists the indices whose level sets differ (an added feature
  /// included). The result is identical to build(features).
  CellularModel updated(const std::vector<FeatureInput>& features, const std::vector<std::size_t>& changed) const&;
  /// The same, from a model about to be replaced: the untouched blocks'
  /// labels are moved rather than shared when nothing else holds this model
  /// (reference counts touched per block were a tenth of an edit on a
  /// 100-rod model). This model is left empty.
  CellularModel updated(const std::vector<FeatureInput>& features, const std::vector<std::size_t>& changed) &&;

  double voxelSize() const;
  const std::vector<Cell>& cells() const;
  /// The owner-list table; entry 0 is the empty list.
  const std::vector<std::vector<int>>& ownerLists() const;
  std::vector<FeatureVolume> featureVolumes() const;
  /// Cell faces, sorted by (cellA, cellB) with unowned space first.
  const std::vector<CellFace>& cellFaces() const;
  /// Every pair of features sharing volume, with the shared volume.
  std::vector<Overlap> overlaps() const;
  /// The label grid as a dense array of owner-list ids (0: no owner) over
  /// the bounding box of the owned voxels.
  implicit::DenseVoxels<std::int32_t> denseLabels() const;
  /// The shape denseLabels() would have, without making it (for the memory budget).
  std::array<int, 3> denseShape() const;
  /// The cell at a world point, or -1.
  int cellAt(const Vec3& world) const;
  /// The cell just behind a boundary point p with outward unit normal n:
  /// the first at p − s·h·n, s = 0.5, 1, 1.5, that `accept(cell)` takes, or
  /// -1. One voxel's probe misses where the face crosses its voxel near a
  /// corner; the renderer and the page's scene share this rule.
  template <class Accept> int cellBehind(const Vec3& p, const Vec3& n, Accept&& accept) const {
    for (const double s : {0.5, 1.0, 1.5}) {
      const int c = cellAt(p - s * voxelSize() * n);
      if (c >= 0 && accept(cells()[static_cast<std::size_t>(c)]))
        return c;
    }
    return -1;
  }
  /// A hash of the label grid (coordinates and owner-list ids), for
  /// determinism checks.
  std::uint64_t labelHash() const;

  struct Impl;
  /// For the cells module's sources (OpenVDB types inside).
  const Impl& impl() const { return *impl_; }

private:
  std::shared_ptr<const Impl> impl_;
};

/// Level-set measures of the whole model: the CSG of the features in
/// precedence order (additive united, subtractive removed).
struct ModelMeasures {
  double volume = 0; ///< enclosed by the model level set (model units cubed)
  double area = 0;   ///< of its zero surface (model units squared)
};
/// Throws InputError when no feature is additive (there is no material).
ModelMeasures measureModel(const std::vector<FeatureInput>& features);

} // namespace semform::cells
