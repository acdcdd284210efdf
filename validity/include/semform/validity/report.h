#pragma once

#include "semform/nurbs/types.h"

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace semform::validity {

using nurbs::Vec3;

/// Something the designer can do about a violation (CLI.md `hints`).
struct Hint {
  /// `set_parameter` (with `interval`), `set_together` (`parameter` set to
  /// `interval`'s one value in the same group as the refused edit: a model
  /// relation ties them), `replace_class` (with `className`),
  /// `remove_feature`, `remove_dependents` (with `features`),
  /// `within_range` (the values of `parameter` its declared range and the
  /// class's relations allow, as `interval`: a value refused on the
  /// document, before any geometry was checked, so these are allowed but
  /// not known valid; every `set_parameter` interval is checked valid).
  std::string action;
  std::string feature;
  std::string parameter;
  std::optional<std::pair<double, double>> interval; ///< values of `parameter` that restore validity
  std::string className;
  std::vector<std::string> features;
};

/// What broke (CLI.md `kind`).
enum class ViolationKind {
  Dimension,
  Algebraic,
  ModelConstraint,
  Solver,
  Curvature,
  Continuity,
  SelfIntersection,
  Boundary,
  Splitting,
  Disconnection,
  BoundaryClearance,
  VolumeClearance,
  Closure,
  Absorption,
  Geometric,
  Transmutation,
  Topologic
};
/// The pipeline step that found a violation (CLI.md `stage`).
enum class Stage {
  Dimension,
  Algebraic,
  ModelConstraint,
  Solver,
  Shape,
  Attachment,
  Geometry,
  Boundary,
  Interaction,
  Dependency
};
/// How a violation was decided (CLI.md `confirmed`): on the exact geometry
/// (parameter arithmetic, NURBS queries, CGAL predicates on the certified
/// tessellations); on the voxels alone, because the exact stage was switched
/// off (`--voxel-only`); or undecided — the exact stage ran but could not
/// settle the candidate (a solid it needed had no exact form), so it is
/// reported as the voxels found it rather than dismissed.
enum class Decision { Exact, Voxel, Undecided };

/// What a check concluded about one candidate and what it saw: the only
/// way a violation gets its `confirmed` (makeViolation), so "exact" comes
/// from an exact decision and nowhere else.
struct Verdict {
  Decision decision = Decision::Undecided;
  std::string evidence;
  static Verdict exact(std::string evidence = {}) { return {Decision::Exact, std::move(evidence)}; }
  static Verdict voxel(std::string evidence) { return {Decision::Voxel, std::move(evidence)}; }
  static Verdict undecided(std::string evidence) { return {Decision::Undecided, std::move(evidence)}; }
};

/// The names of the report (CLI.md): "volume_clearance", "interaction", "exact"…
const char* kindName(ViolationKind k);
const char* stageName(Stage s);
const char* decisionName(Decision d);
/// The stage a solver error names (FeatureError::stage()); Solver for any other.
Stage stageFromName(const std::string& name);

/// One broken validity condition (DESIGN.md §5).
struct Violation {
  ViolationKind kind = ViolationKind::Solver;
  std::string feature, className;
  std::vector<std::string> faces;       ///< class face names involved
  std::vector<int> cells;               ///< cells of the cellular model involved
  std::optional<nurbs::Box3> bbox;      ///< where (world)
  std::optional<Vec3> location;         ///< the worst point, where one is meaningful
  std::vector<std::string> constraints; ///< ids of the constraints involved
  Stage stage = Stage::Solver;
  Decision confirmed = Decision::Undecided; ///< from the Verdict it was made with
  std::string evidence;                     ///< what the voxel stage saw (and the exact stage, if it differed)
  std::string message;                      ///< for a designer: feature, class, face, what, where
  std::vector<Hint> hints;
};

/// A violation of `kind` found at `stage`, decided as `verdict` says.
Violation makeViolation(ViolationKind kind, Stage stage, Verdict verdict);

struct Report {
  std::vector<Violation> violations;
  /// Operations committed before the reported one (semform edit).
  int committed = 0;
  /// Index of the operation that was refused, or -1.
  int operation = -1;
  bool valid() const { return violations.empty(); }
};

nlohmann::ordered_json toJson(const Hint& h);
nlohmann::ordered_json toJson(const Violation& v);
/// The inverse of toJson (a violation computed in another process comes
/// back as it was: names, numbers and hints); std::invalid_argument when
/// `j` is not such a document.
Hint hintFromJson(const nlohmann::ordered_json& j);
Violation violationFromJson(const nlohmann::ordered_json& j);
/// {"valid": ..., "violations": [...]} (+ "operation" when set).
nlohmann::ordered_json toJson(const Report& r);
/// A readable multi-line description of a report.
std::string describe(const Report& r);

} // namespace semform::validity
