#pragma once

#include "semform/nurbs/brep.h"

namespace semform::nurbs {

/// A G1 rolling-ball blend (fillet) of radius `radius` filling the concave
/// corner where face `b` stands on face `a` along a closed boundary of `b`
/// (e.g. a boss's side on the base's top). The spine is the side of `b`
/// lying on `a` (within tol); each cross-section is the exact rational arc
/// tangent to both faces. Faces: `blend` (the arc surface), `contact0` (the
/// strip on `a`), `contact1` (the strip on `b`); a closed B-rep.
/// Throws InputError when no closed side of `b` lies on `a`, or when the
/// faces meet at a corner too open or closed to blend (angle near 0 or 180°).
Brep makeCornerBlend(const BrepFace& a, const BrepFace& b, double radius, double fitTol, double tol);

} // namespace semform::nurbs
