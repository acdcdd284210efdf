#pragma once

#include "semform/nurbs/curve.h"
#include "semform/nurbs/surface.h"

namespace semform::nurbs {

/// Exact conics and quadrics as rational NURBS (The NURBS Book ch. 7-8).
/// Angles in radians here (the model format's degrees are converted by the
/// caller). Every factory throws InputError on a non-positive radius or a
/// degenerate axis.

/// Circular arc in the plane spanned by the orthonormal `xAxis`, `yAxis`,
/// from angle `start` to `end` (end > start, at most 2π): rational quadratic
/// with one Bézier segment per <= 90° (The NURBS Book A7.1). Domain [0, 1].
NurbsCurve makeArc(const Vec3& center, const Vec3& xAxis, const Vec3& yAxis, double radius, double start, double end);
/// Full circle of `radius` about `normal` through `center`, starting on the
/// x axis derived from `normal` (or `xAxis` when given and perpendicular).
NurbsCurve makeCircle(const Vec3& center, const Vec3& normal, double radius, const Vec3& xAxis = Vec3::Zero());

/// Surface of revolution of `profile` about the axis (The NURBS Book A8.1):
/// u follows the profile, v the angle in [0, angle] (radians, <= 2π).
NurbsSurface makeRevolvedSurface(const NurbsCurve& profile, const Vec3& axisPoint, const Vec3& axisDirection,
                                 double angle);
/// Ruled surface between two curves (made compatible first): u along the
/// curves, v from c0 (v = 0) to c1 (v = 1), degree 1 in v.
NurbsSurface makeRuledSurface(const NurbsCurve& c0, const NurbsCurve& c1);

/// Lateral surfaces of the quadrics, axis along `axis` through `base`.
NurbsSurface makeCylinderSurface(const Vec3& base, const Vec3& axis, double radius, double height);
NurbsSurface makeConeSurface(const Vec3& base, const Vec3& axis, double baseRadius, double topRadius, double height);
NurbsSurface makeSphereSurface(const Vec3& center, double radius);
NurbsSurface makeTorusSurface(const Vec3& center, const Vec3& axis, double majorRadius, double minorRadius);

/// Curves made compatible: same degree (elevated) and same knots on the
/// common domain [0, 1] (knot refinement). Shapes unchanged.
std::vector<NurbsCurve> makeCompatible(const std::vector<NurbsCurve>& curves);

/// A unit vector perpendicular to n.
Vec3 anyPerpendicular(const Vec3& n);

} // namespace semform::nurbs
