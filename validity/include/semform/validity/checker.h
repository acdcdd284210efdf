#pragma once

#include "semform/cells/cellular_model.h"
#include "semform/kernel/feature_model.h"
#include "semform/validity/report.h"

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace semform::validity {

/// The tolerances that decide results, in one place (h: the run's voxel
/// size; tol: the model tolerance, `sampling.tolerance`). Defaults are the
/// documented behaviour (docs/decisions.md, "Validity maintenance").
struct Tolerances {
  /// Another feature's surface within this many h of a boundary sample:
  /// the voxels cannot be trusted there, the sample is decided exactly.
  double nearSurfaceVoxels = 2.6;
  /// The voxel stage probes this many h either side of a face sample.
  double probeVoxels = 1.5;
  /// Features whose boxes come within this many h interact (scope, neighbours).
  double neighbourVoxels = 3;
  /// Exact material probes sit this fraction of tol off a face.
  double probeOffsetOfTolerance = 0.5;
  /// The exact solids' certified tessellation error, as a fraction of tol.
  /// Membership within twice this of a surface is decided on the NURBS
  /// face, so it sets the cost of the exact tier, not its answers (at 1 the
  /// error band swallows the probes and the NURBS queries cost more than
  /// the smaller mesh saves).
  double exactTessellationOfTolerance = 0.5;
  /// Faces examined by regions (boundary status, thin layers) are refined
  /// where another feature's surface crosses them down to cells of radius
  /// max(this · tol, regionRadiusOfVoxel · h): a region wider than about
  /// 1.5 times that radius is found wherever it lies on the face (every
  /// edit pays for the cells along each crossing curve: at h = 0.5 and
  /// tol = 0.02 a radius of tol made an edit of the freeform-boss example
  /// 15 times dearer than none, h / 4 twice) ...
  double regionRadiusOfTolerance = 1;
  double regionRadiusOfVoxel = 0.25;
  /// ... except within a strip this many tol wide along the face's sides,
  /// which the crossing test leaves out (a face of another feature ending
  /// on this face's edge would otherwise refine the whole edge).
  double regionEdgeOfTolerance = 2;
  /// Continuity: largest normal angle for G1 (radians, about 0.57°) and
  /// largest curvature jump for G2 (relative to max(1, |k|)); G0 gaps use tol.
  double continuityAngle = 1e-2;
  double continuityCurvature = 5e-2;
};

struct CheckOptions {
  Tolerances tolerances;
  double voxelSize = 0; ///< 0: the model's `sampling.voxel_size`
  /// Bytes the sampling and the cells may take (implicit::memoryBudget(0) when 0);
  /// checked over the whole model before anything is sampled.
  std::size_t memoryBudget = 0;
  /// Decide candidates on the exact geometry (DESIGN.md §4). Off: report
  /// what the voxel stage alone finds (`confirmed: "voxel"`), for diagnosis.
  bool exact = true;
  /// Parameter cells per face and direction: the samples of a face, or the
  /// start grid that examining by regions refines.
  int samplesPerFace = 10;
  bool hints = true; ///< search parameter intervals (semform edit)
  /// Certified tessellation error of the sampled occupancies; 0: h / 20
  /// (what sessions use: the exact overlap tier refines where features meet).
  double tessellationTolerance = 0;
  /// Certified tessellation error of the level sets' distance grids when
  /// finer (implicit::SamplingOptions::distanceTolerance); 0: the occupancy's.
  double distanceTolerance = 0;
  /// The caller computes exact overlaps of this sampling (cells::exactOverlaps):
  /// the memory pre-flight counts their refined meshes.
  bool exactOverlaps = false;
  /// Only the checks of the features on their own (parameters, solving,
  /// curvature, continuity, self-intersection): no sampling, cells or
  /// interactions (class validation).
  bool geometryOnly = false;
};

/// Runs the checks of DESIGN.md §1 steps 3–9 on solved models. Keeps the
/// level sets and exact solids of features whose B-rep did not change
/// between calls (an editing session re-samples only what changed).
/// Not thread-safe itself (its checks run in parallel inside).
class Checker {
public:
  explicit Checker(CheckOptions options = {});
  ~Checker();
  Checker(Checker&&) noexcept;
  Checker& operator=(Checker&&) noexcept;

  const CheckOptions& options() const;

  /// Every check on every feature. Parameter, constraint and geometric
  /// checks run for the features in `scope` (empty: all); the cellular
  /// model always covers the whole model; boundary and interaction checks
  /// run for `scope`.
  Report check(const FeatureModel& model, const std::vector<std::string>& scope = {});

  /// The model's features sampled and cut into cells as check() does it,
  /// from the same caches (features whose B-rep did not change keep their
  /// level sets; the cellular model is updated, not rebuilt). Valid until
  /// the next call on this checker.
  const std::vector<cells::FeatureInput>& sampled(const FeatureModel& model);
  const cells::CellularModel& cellularModel(const FeatureModel& model);
  /// What the last sampled() / cellularModel() / check() sampled, without
  /// looking at a model again: the cellular model, each feature's B-rep
  /// fingerprint (brepFingerprint), and a number that changes whenever they
  /// do (a caller holding the model they were made from knows they are
  /// still its own while it stays the same).
  const cells::CellularModel& lastCellularModel() const;
  const std::vector<std::uint64_t>& lastFingerprints() const;
  std::uint64_t samplingGeneration() const;

  struct Impl;

private:
  std::unique_ptr<Impl> impl_;
};

/// Solves and checks a model document as it stands (semform check):
/// solver failures become `solver` / `model_constraint` violations.
/// Throws DocumentError for documents that cannot be read at all.
Report checkDocument(const ModelDocument& doc, Checker& checker);

/// The outcome of one operation run through the whole pipeline.
struct EditOutcome {
  std::shared_ptr<const FeatureModel> model; ///< the new state if committed, else the one given
  bool committed = false;
  Report report; ///< the violations of the new state (empty when committed cleanly)
};

/// DESIGN.md §1 for one operation: dependency analysis, interaction scope,
/// solving, checks, commit or recovery. A refused operation returns the
/// model it was given, untouched; with `accept` an invalid (but solvable)
/// state is committed anyway. Hints: the interval of a modified parameter
/// that keeps the model valid (by bracketing and bisection through this
/// same pipeline, to the model tolerance), replace_class for a
/// transmutation, remove_feature for absorption, the dependents blocking a
/// removal. Throws DocumentError for an operation that is malformed
/// (unknown feature or parameter): that is bad input, not a violation.
EditOutcome applyOperation(const std::shared_ptr<const FeatureModel>& model, const Operation& op, Checker& checker,
                           bool accept = false, const std::atomic<bool>* cancel = nullptr);

/// Thrown by applyOperation when `cancel` was set during its interval
/// search (each probe is a whole check): nothing was applied.
class Stopped : public InputError {
public:
  Stopped() : InputError("operation", "cancelled while its hints were searched") {}
};

/// The features an operation can affect (DESIGN.md §1 step 2): the
/// changed feature, its dependents and the features whose bounding boxes
/// meet theirs (grown by Tolerances::neighbourVoxels voxels) before or
/// after, at the run's voxel size (the checker's options: --voxel-size,
/// else the document's).
std::vector<std::string> interactionScope(const FeatureModel& before, const FeatureModel& after, const Operation& op,
                                          const CheckOptions& options = {});

/// A fingerprint of a B-rep's exact geometry (faces, roles, orientation):
/// equal fingerprints, same sampled form.
std::uint64_t brepFingerprint(const nurbs::Brep& brep);

/// A hash of a model's state (its document as written and every solved
/// B-rep's control points), to show that a refused operation changed nothing.
std::uint64_t modelStateHash(const FeatureModel& model);

} // namespace semform::validity
