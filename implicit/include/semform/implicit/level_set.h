#pragma once

#include "semform/implicit/memory.h"
#include "semform/nurbs/brep.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace semform::implicit {

using nurbs::Vec3;

struct Occupancy; // scan conversion (implicit/src/occupancy.h; no OpenVDB inside)

/// A box of voxels as a dense array, indexed [i][j][k] (x, y, z; k
/// fastest): element (i, j, k) is world voxel origin + (i, j, k), which
/// spans [n·h, (n+1)·h] on each axis (the shared transform).
template <class T> struct DenseVoxels {
  std::array<int, 3> origin{}; ///< world voxel index of element (0, 0, 0)
  std::array<int, 3> shape{};  ///< elements along x, y, z (all 0: empty)
  std::vector<T> values;       ///< shape[0]·shape[1]·shape[2], row-major
};

/// The tessellation tolerance, as a fraction of h, that the exact overlap
/// tier refines to where features meet (cells::exactOverlaps) and that
/// sessions' distance grids are made at: fine enough that a lens 0.1 h deep
/// is measured within 0.5 %.
constexpr double kExactTierTolerance = kFinestTolerance;

/// How B-reps are sampled. Lengths in model units.
struct SamplingOptions {
  double voxelSize = 0.5;           ///< h: the shared transform's voxel size
  int narrowBand = 3;               ///< half-width of the narrow band, in voxels
  double tessellationTolerance = 0; ///< certified mesh error of the occupancy; 0: h / 20
  /// Certified mesh error of the distance grids (made on first use) when
  /// finer than the occupancy's: the B-rep is tessellated again for them.
  /// Sessions sample at h / 20 and ask kExactTierTolerance·h here, so that
  /// exported and queried level sets are exact to it. 0: the occupancy's mesh.
  double distanceTolerance = 0;
  std::size_t memoryBudget = 0; ///< bytes the command may use; 0: memoryBudget(0) (memory.h)
  /// Check the budget in sampleBreps (off where the caller has checked the
  /// whole model and samples only part of it: the checker's incremental sampling).
  bool checkBudget = true;
  /// Refuse a voxel size larger than the B-rep (a user's mistake in `cells`
  /// or `export`); validity maintenance samples such small features anyway
  /// and decides them on the exact geometry.
  bool refuseCoarse = true;
};

/// A sampled feature: its occupancy at the voxel centres (exact scan
/// conversion of its certified tessellation: the crossings of the rays
/// through the voxel centres along x, y and z, and the 8³ blocks its
/// interior covers) and, made on first use by the members that need it
/// (distance, faceId, volume, area, activeVoxelCount, memoryBytes, export),
/// a narrow-band signed-distance level set (OpenVDB FloatGrid, negative
/// inside, interior as tiles) with a companion Int32 grid holding, on the
/// same active voxels, the index of the closest B-rep face. All level
/// sets made with the same voxel size share one transform: voxel i spans
/// [i·h, (i+1)·h] on each axis (centres at (i + 1/2)·h), so faces at round
/// coordinates fall between voxels. Cheap to copy (shared, immutable).
class LevelSet {
public:
  LevelSet();
  ~LevelSet();
  LevelSet(const LevelSet&);
  LevelSet& operator=(const LevelSet&);

  const std::string& name() const;
  double voxelSize() const;
  int narrowBand() const;
  /// Active (narrow-band) voxels of the distance grid (builds it).
  std::size_t activeVoxelCount() const;
  /// Bytes held by the distance and closest-face grids (OpenVDB memUsage; builds them).
  std::size_t memoryBytes() const;
  /// Certified error bound of the tessellation the distances were computed from.
  double tessellationError() const;

  /// Enclosed volume and surface area measured on the level set (model units).
  double volume() const;
  double area() const;
  /// Trilinearly interpolated signed distance at a world point; ±band·h
  /// (the background) outside the narrow band.
  double distance(const Vec3& world) const;
  /// Index of the closest B-rep face at the voxel containing `world`; -1
  /// outside the narrow band.
  int faceId(const Vec3& world) const;
  /// The distance grid over the bounding box of its active voxels:
  /// distances in the narrow band, ∓ the background (band·h) inside and
  /// outside it (builds the grid).
  DenseVoxels<float> denseDistance() const;
  /// The closest-face grid on the same box: B-rep face index in the narrow
  /// band, -1 elsewhere.
  DenseVoxels<std::int32_t> denseFaceIds() const;
  /// The shape of denseDistance() and denseFaceIds(), without making them
  /// (builds the grid): for the memory budget.
  std::array<int, 3> denseShape() const;
  /// The scan conversion, for the cells module's sources (null for a
  /// default-constructed level set).
  std::shared_ptr<const Occupancy> occupancy() const;

  struct Impl;
  /// For the implicit and cells modules' sources (OpenVDB types inside).
  const Impl& impl() const { return *impl_; }
  explicit LevelSet(std::shared_ptr<const Impl> impl);

private:
  std::shared_ptr<const Impl> impl_;
};

/// Pre-flight estimate of the peak bytes `brep` adds to a command that samples
/// it and builds the cells (estimatePeakBytes at MemoryStage::Cells).
std::size_t estimateSamplingBytes(const nurbs::Brep& brep, const SamplingOptions& options);

/// Samples the exact B-rep: certified tessellation (error well below h),
/// then its scan conversion along x, y and z (cost: the triangles plus one
/// crossing per boundary voxel face); the distance and closest-face grids
/// follow on first use (OpenVDB mesh-to-volume). Throws InputError naming
/// `voxel_size` for a voxel size that is not positive and finite or larger
/// than the B-rep, and `memory` (with the estimate) when the sampling would
/// exceed the budget — before allocating.
LevelSet sampleBrep(const nurbs::Brep& brep, const SamplingOptions& options, const std::string& name);

/// Throws InputError naming `voxel_size` when h is larger than the B-rep
/// (SamplingOptions::refuseCoarse).
void refuseCoarseVoxels(const nurbs::Brep& brep, double voxelSize, const std::string& name);

/// A B-rep to sample, with the name its level set gets.
struct SampleItem {
  const nurbs::Brep* brep = nullptr;
  std::string name;
};

/// Samples several B-reps in parallel (TBB, across the items and within
/// each), with one memory pre-flight for all of them together. The result is
/// the same as sampling them one by one; when several fail, the error of the
/// first failing item (in order) is thrown, prefixed with its name.
std::vector<LevelSet> sampleBreps(const std::vector<SampleItem>& items, const SamplingOptions& options);

} // namespace semform::implicit
