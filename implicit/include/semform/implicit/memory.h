#pragma once

// The memory pre-flight (issue: a memory budget that holds): before a
// command samples anything, the peak its stages will reach is estimated
// from the features' control nets and the voxel size, and the command is
// refused when the estimate exceeds the budget. The estimate is calibrated
// on measured peaks (docs/reliability.md) and errs high.

#include "semform/nurbs/brep.h"

#include <cstddef>
#include <string>
#include <vector>

namespace semform::implicit {

/// What a command builds besides the samples, for the pre-flight.
enum class MemoryStage {
  Cells,  ///< sampling, the cellular model, checks and exact overlaps (cells, check, edit, sessions)
  Render, ///< Cells plus every feature's narrow-band distance grid and the union's (render)
  Export, ///< Render plus the label grids and the boundary mesh (export)
};

/// Estimated peak bytes one B-rep adds at voxel size h for the stage: its
/// control nets' area over h² (which bounds the exact area for the shapes
/// features make), its box's blocks of 8³ voxels, and the triangles of its
/// certified tessellation at `tessellationTolerance` (0: h / 20), estimated
/// from the control nets' turning. Saturates instead of overflowing.
std::size_t estimatePeakBytes(const nurbs::Brep& brep, double voxelSize, MemoryStage stage, int narrowBand = 3,
                              double tessellationTolerance = 0);

/// The finest tessellation tolerance of the exact overlap tier, as a
/// fraction of h (level_set.h's kExactTierTolerance).
constexpr double kFinestTolerance = 1.0 / 1000;

/// One B-rep as the exact tier's memory figure reads it: its control box
/// and per face the bytes of its refined mesh at the finest tolerance (as a
/// pair refines it, and whole along a seam) and its control net's quads.
/// Made once per B-rep and voxel size (the checker keeps it with the feature).
struct ContactFigure {
  nurbs::Box3 box;
  struct Face {
    double bytes = 0;                                  ///< refined as a pair refines it (kPairTriangle's figures)
    double seamBytes = 0;                              ///< refined whole to the finest tolerance (kContactTriangle's)
    double area = 0;                                   ///< of its control net
    std::vector<std::pair<nurbs::Vec3, double>> quads; ///< its control net's quads: centre, area
  };
  std::vector<Face> faces;
};
ContactFigure contactFigure(const nurbs::Brep& brep, double voxelSize);

/// What the exact overlap tier adds at its peak: one pair's refined meshes
/// per thread (the threads TBB may use now). The B-reps whose boxes meet
/// (grown by a voxel) are the candidate pairs, and a pair holds its two meshes
/// refined only where each lies in the other's box — whole when one of
/// them is `tangent` (built on the other's faces, a blend: they meet along
/// a whole seam); one pair per thread, each counted as the largest pair.
double exactTierTransientBytesOf(const std::vector<const ContactFigure*>& figures, double voxelSize,
                                 const std::vector<char>& tangent = {});
/// The same from the B-reps (their figures made here).
double exactTierTransientBytes(const std::vector<const nurbs::Brep*>& breps, double voxelSize,
                               const std::vector<char>& tangent = {});

/// The budget in bytes: `requested` when not 0, else $SEMFORM_MEMORY_MIB
/// (InputError naming it when it is not a whole number of MiB from 1), else
/// a quarter of the machine's physical memory.
std::size_t memoryBudget(std::size_t requested);

/// Throws InputError at `memory` (with the estimate, the budget and what to
/// change) when the B-reps' estimates at h together exceed the budget.
/// With `exactOverlaps`, the exact tier's refined meshes count too
/// (exactTierTransientBytes).
void checkMemoryBudget(const std::vector<const nurbs::Brep*>& breps, double voxelSize, MemoryStage stage,
                       std::size_t requestedBudget, int narrowBand = 3, double tessellationTolerance = 0,
                       bool exactOverlaps = false, const std::vector<char>& tangent = {});
/// The same from the features' estimates already summed (`featureBytes`, of
/// `features` features): for callers that keep each feature's estimate;
/// `transientBytes` on top (the exact overlap tier's refined meshes).
void checkMemoryBudget(double featureBytes, std::size_t features, double voxelSize, MemoryStage stage,
                       std::size_t requestedBudget, double transientBytes = 0);

/// The same for a dense copy of `denseBytes` (what `what` makes, e.g.
/// "labels()") made on top of the B-reps' Cells-stage estimate: refused at
/// `memory` naming the array's size when the two together exceed the budget.
void checkDenseBudget(const std::vector<const nurbs::Brep*>& breps, double voxelSize, int narrowBand,
                      double tessellationTolerance, double denseBytes, const std::string& what,
                      std::size_t requestedBudget);

/// Physical memory of the machine in bytes (0 when unknown).
std::size_t physicalMemoryBytes();

} // namespace semform::implicit
