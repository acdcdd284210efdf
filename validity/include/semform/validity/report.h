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
  /// `set_parameter` (with `interval`), `replace_class` (with `className`),
  /// `remove_feature`, `remove_dependents` (with `features`).
  std::string action;
  std::string feature;
  std::string parameter;
  std::optional<std::pair<double, double>> interval; ///< values of `parameter` that restore validity
  std::string className;
  std::vector<std::string> features;
};

/// One broken validity condition (DESIGN.md §5).
struct Violation {
  /// dimension, algebraic, model_constraint, solver, curvature, continuity,
  /// self_intersection, boundary, splitting, disconnection,
  /// boundary_clearance, volume_clearance, closure, absorption, geometric,
  /// transmutation, topologic (CLI.md).
  std::string kind;
  std::string feature, className;
  std::vector<std::string> faces;       ///< class face names involved
  std::vector<int> cells;               ///< cells of the cellular model involved
  std::optional<nurbs::Box3> bbox;      ///< where (world)
  std::optional<Vec3> location;         ///< the worst point, where one is meaningful
  std::vector<std::string> constraints; ///< ids of the constraints involved
  /// Pipeline step that found it: dimension, algebraic, model_constraint,
  /// solver, shape, attachment, geometry, boundary, interaction, dependency.
  std::string stage;
  /// `exact` when decided on the exact geometry (parameter checks, NURBS
  /// queries, CGAL predicates); `voxel` when the exact stage was switched
  /// off (CheckOptions::exact).
  std::string confirmed = "exact";
  std::string evidence; ///< what the voxel stage saw (and the exact stage, if it differed)
  std::string message;  ///< for a designer: feature, class, face, what, where
  std::vector<Hint> hints;
};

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
/// {"valid": ..., "violations": [...]} (+ "operation" when set).
nlohmann::ordered_json toJson(const Report& r);
/// A readable multi-line description of a report.
std::string describe(const Report& r);

} // namespace semform::validity
