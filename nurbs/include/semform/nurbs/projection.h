#pragma once

#include "semform/nurbs/curve.h"
#include "semform/nurbs/surface.h"

#include <optional>

namespace semform::nurbs {

/// Intersection of the line p + t·dir with S near its closest point:
/// Newton on (u, v, t) clamped to S's domain. Empty when the line misses S
/// (within tol), e.g. beyond the face's boundary.
struct LineHit {
  double u = 0, v = 0, t = 0;
  Vec3 point;
};
std::optional<LineHit> intersectLine(const NurbsSurface& S, const Vec3& p, const Vec3& dir, double tol);

/// Projection of a curve along `dir` onto S: every point p of c goes to where
/// the line p + t·dir meets S. The result is fitted in c's spline space
/// (weights kept), refined at knot midpoints until it is within `tol` of the
/// true projection at test points between the collocation sites. Throws
/// InputError("projection") naming the curve parameter where a line misses
/// S (the curve overhangs the surface).
/// `normalOffset` moves every projected point by that distance along S's
/// unit normal Su x Sv there (an offset of the projection, for wrap features).
NurbsCurve projectAlong(const NurbsCurve& c, const Vec3& dir, const NurbsSurface& S, double tol,
                        double normalOffset = 0);

/// Projection of a surface along `dir` onto S, fitted on a tensor spline
/// space whose u knots are those of `uSpace` (a curve projected with
/// projectAlong, so the v = 0 boundary reproduces it exactly) and whose v
/// direction is cubic, refined until within `tol`.
NurbsSurface projectAlong(const NurbsSurface& F, const NurbsCurve& uSpace, const Vec3& dir, const NurbsSurface& S,
                          double tol, double normalOffset = 0);

} // namespace semform::nurbs
