#pragma once

#include "semform/nurbs/types.h"

#include <functional>
#include <string>
#include <vector>

namespace semform {

using nurbs::Vec3;

/// One constraint between freeform feature definition points (thesis §4.2,
/// MODEL_FORMAT.md `point_constraints`), with its value already evaluated.
struct PointConstraint {
  enum class Kind { Fix, Distance, Angle, DistanceToLine, EqualDistance, Plane };
  std::string id;
  Kind kind = Kind::Fix;
  /// Fix: {p}; Distance: {p, q}; Angle: {p, vertex, q}; DistanceToLine:
  /// {p, a, b}; EqualDistance: {p, q, r, s}; Plane: the points in the plane.
  std::vector<int> points;
  double value = 0;            ///< distance (model units) or angle (degrees)
  Vec3 at = Vec3::Zero();      ///< Fix: the position
  bool hasNormal = false;      ///< Plane: normal given
  Vec3 normal = Vec3::UnitZ(); ///< Plane: unit normal
  bool hasThrough = false;     ///< Plane: a point of the plane given
  Vec3 through = Vec3::Zero();
};

struct PointSystem {
  std::vector<std::string> names; ///< point names, for messages
  std::vector<Vec3> prototype;    ///< prototype positions (class frame)
  std::vector<PointConstraint> constraints;
};

struct PointSolveOptions {
  double tolerance = 1e-12;  ///< residual tolerance, relative to the prototype's size
  int maxIterations = 200;   ///< per continuation step
  int continuationSteps = 0; ///< 0: chosen from how far the values move
  /// Baseline for benchmarks: plain Gauss–Newton (pseudo-inverse steps from
  /// the prototype, no damping, continuation or pull to the prototype).
  bool plainGaussNewton = false;
};

enum class PointSolveStatus { Solved, Conflicting, NotConverged, MirrorFlip };
const char* statusName(PointSolveStatus s);

struct ConstraintResidual {
  std::string id;
  double residual = 0; ///< model units (distance-like) or degrees (angles)
};

/// Result of a definition-point solve. Nothing is applied anywhere: the
/// caller takes `points` only when `status == Solved`.
struct PointSolveReport {
  PointSolveStatus status = PointSolveStatus::NotConverged;
  std::vector<Vec3> points;
  int degreesOfFreedom = 0;                  ///< 3·points − rank of the constraint Jacobian (rigid motions included)
  std::vector<std::string> redundant;        ///< consistent but implied by earlier constraints (warnings)
  std::vector<std::string> conflicting;      ///< dependent on earlier constraints and not satisfiable with them
  std::vector<ConstraintResidual> residuals; ///< per constraint, at the returned points
  int iterations = 0;
  std::string message; ///< a sentence for a designer when status != Solved
};

/// Prototype-driven solve (thesis §4.4): from the prototype, whose
/// constraints hold for `prototypeValues`, to the system's values by
/// continuation, each step a projection (minimum-norm Gauss–Newton with the
/// step's null-space part pulled to the prototype), so that degrees of
/// freedom the constraints leave open keep their prototype values and the
/// configuration stays on the prototype's branch (no mirror flips). Planar
/// orientation tests (the sense of every constrained triangle) are checked
/// against the prototype. Deterministic: the same input gives the same
/// points, whatever solved before.
PointSolveReport solvePoints(const PointSystem& system, const std::vector<double>& prototypeValues,
                             const PointSolveOptions& options = {});

/// The same with the continuation path given: `valuesAt(t)` returns the
/// constraint values for t in [0, 1] (t = 0: the prototype's, t = 1: the
/// system's). Interpolating the class parameters rather than the values
/// keeps redundant constraints consistent along the way.
PointSolveReport solvePoints(const PointSystem& system, const std::function<std::vector<double>(double)>& valuesAt,
                             const PointSolveOptions& options = {});

} // namespace semform
