#pragma once

#include "semform/nurbs/curve.h"

#include <optional>
#include <string_view>
#include <vector>

namespace semform::nurbs {

enum class Parameterisation { Chord, Centripetal, Uniform };

/// The parameterisation a document names ("chord", "centripetal",
/// "uniform": model documents and NURBS files alike); none for another name.
std::optional<Parameterisation> parameterisationNamed(std::string_view name);
/// The names parameterisationNamed knows, for an error message.
inline constexpr const char* kParameterisationNames = "'chord', 'centripetal' or 'uniform'";

struct InterpolationOptions {
  int degree = 3;      ///< 1..5
  bool closed = false; ///< periodic: the seam is C^(degree-1)
  Parameterisation parameterisation = Parameterisation::Centripetal;
  std::optional<Vec3> startTangent; ///< direction at the first point (open curves only)
  std::optional<Vec3> endTangent;   ///< direction at the last point (open curves only)
  /// Explicit parameters of the points (overrides `parameterisation`): open,
  /// one per point from 0 to 1; closed, one per point from 0 plus the closing
  /// 1. Curves through the same number of points with the same parameters and
  /// degree get the same knots, so their i-th points correspond (lofting).
  std::vector<double> parameters;
};

/// The normalised parameters `interpolate` gives the points (see
/// InterpolationOptions::parameters for their count) for the kind.
std::vector<double> interpolationParameters(const std::vector<Vec3>& points, bool closed, Parameterisation kind);

/// Global interpolation through `points` in order (The NURBS Book §9.2.1-9.2.2,
/// knots by averaging, eq. 9.8 / 9.22).
///
/// Open: the curve is clamped, C(0) = points[0], C(1) = points.back().
/// Closed: a periodic B-spline through every point (do not repeat the first
/// point; a repeated last point is dropped), returned in clamped form on
/// [0, 1] starting and ending at points[0], with C^(degree-1) across the seam
/// (odd degrees: knots at the parameters; even degrees: knots at their
/// midpoints, which keeps the periodic system well-posed).
/// End tangents are directions; their magnitude is scaled to the total chord
/// length (NURBS Book eq. 9.21 convention).
///
/// Throws InputError naming `points[i]` (non-finite, coincident with the
/// previous point), `points` (too few for the degree), `degree`, `start_tangent`
/// / `end_tangent`.
NurbsCurve interpolate(const std::vector<Vec3>& points, const InterpolationOptions& options = {});

} // namespace semform::nurbs
