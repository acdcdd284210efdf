#pragma once

// Reading NURBS geometry and solids from JSON (the `semform nurbs` input
// formats, docs/formats.md). Every error is a DocumentError naming the file
// and JSON pointer of the offending value.

#include "semform/kernel/json_reader.h"
#include "semform/nurbs/brep.h"
#include "semform/nurbs/curve.h"
#include "semform/nurbs/surface.h"

#include <string>
#include <vector>

namespace semform::cli {

/// Explicit NURBS curve: degree, knots, control_points, optional weights.
/// `extraKeys` are further fields the caller reads itself.
nurbs::NurbsCurve readNurbsCurve(const JsonView& v, const std::vector<std::string>& extraKeys = {});
/// Explicit NURBS surface: degree_u, degree_v, knots_u, knots_v,
/// control_points[i][j], optional weights[i][j].
nurbs::NurbsSurface readNurbsSurface(const JsonView& v, const std::vector<std::string>& extraKeys = {});
/// Any curve: explicit NURBS, {"through": [...], "degree", "closed",
/// "parameterisation", "start_tangent", "end_tangent"}, {"circle": {center,
/// normal, radius}} or {"arc": {center, x_axis, y_axis, radius, start, end}} (degrees).
nurbs::NurbsCurve readCurve(const JsonView& v);
/// A solid: a primitive, a construction, or explicit faces.
nurbs::Brep readSolid(const JsonView& v, double geometricTolerance);

/// Runs f, turning a geometry InputError into a DocumentError at v's pointer
/// (plus the error's own item as a pointer suffix when `itemIsPointer`).
template <class F> auto atPointer(const JsonView& v, F&& f, bool itemIsPointer = true) -> decltype(f()) {
  try {
    return f();
  } catch (const DocumentError&) {
    throw;
  } catch (const InputError& e) {
    throw DocumentError(v.file(), v.pointer() + (itemIsPointer && !e.item().empty() ? itemToPointer(e.item()) : ""),
                        itemIsPointer ? e.message() : e.what());
  }
}

} // namespace semform::cli
