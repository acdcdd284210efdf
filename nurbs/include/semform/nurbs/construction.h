#pragma once

#include "semform/nurbs/brep.h"
#include "semform/nurbs/curve.h"

#include <vector>

namespace semform::nurbs {

/// Construction methods producing closed B-reps whose face roles are the
/// generic names of MODEL_FORMAT.md. Angles in degrees (as in model files),
/// lengths in model units. `tol` is the geometric tolerance (closedness,
/// planarity, watertightness). Every function throws InputError naming the
/// argument that is wrong (`profile`, `path`, `sections[i]`, `direction`, ...).
///
/// Caps of closed planar curves are exact planar NURBS patches collapsed at
/// the profile's area centroid ("fan" patches), so a profile must be
/// star-shaped about its centroid; a profile that is not is refused with a
/// message saying so (trimmed faces are not part of this kernel).

/// Plane of a closed planar curve: unit normal (right-handed with the curve's
/// direction) and area centroid. Throws InputError(`item`) when the curve is
/// not closed, not planar within tol, or encloses no area.
struct CurvePlane {
  Vec3 normal;
  Vec3 centroid;
  double area = 0;
};
CurvePlane planeOfClosedCurve(const NurbsCurve& c, double tol, const char* item);

/// Planar cap bounded by the closed planar curve `c`, collapsed at its centroid.
NurbsSurface makePlanarCap(const NurbsCurve& c, double tol, const char* item);

/// Extrusion of a closed planar profile along `direction` (unit or not) by
/// `distance`; `taperDeg` > 0 draws the end profile inward by
/// distance·tan(taper) (exact for polygons and circles, collocated otherwise).
/// Faces: start, end, lateral.
Brep extrude(const NurbsCurve& profile, const Vec3& direction, double distance, double taperDeg, double tol);

/// Revolution of a planar profile about an axis in its plane, which it may
/// touch but not cross. The profile is closed, or open with both ends on the
/// axis (a meridian: a ball, a vase, a knob; its caps below 360° are the
/// planar regions between it and the axis). Faces: lateral (+ start, end
/// below 360°).
Brep revolve(const NurbsCurve& profile, const Vec3& axisPoint, const Vec3& axisDirection, double angleDeg, double tol);

/// Sweep of a closed planar profile along an open path with a
/// rotation-minimising frame (double reflection, Wang et al. 2008) and
/// `twistDeg` of rotation about the path over its length. The profile is
/// taken as given at the path's start and carried along; the lateral face
/// skins the carried profile at stations along the path. Faces: start, end, lateral.
Brep sweep(const NurbsCurve& profile, const NurbsCurve& path, double twistDeg, double tol);

/// Loft through >= 2 closed planar sections (made compatible), interpolating
/// in the section direction with `degree` (clamped to sections - 1).
/// Faces: first, last, lateral.
Brep skin(const std::vector<NurbsCurve>& sections, int degree, double tol);

/// Solid bounded by the ruled surface between two closed planar curves and
/// their caps (skin of degree 1). Faces: first, last, lateral.
Brep ruledSolid(const NurbsCurve& c0, const NurbsCurve& c1, double tol);

/// Bilinearly blended Coons patch of four non-rational boundary curves:
/// c0 = S(u, 0), c1 = S(u, 1), d0 = S(0, v), d1 = S(1, v), with matching
/// corners within tol (The NURBS Book §10.5).
NurbsSurface coonsPatch(const NurbsCurve& c0, const NurbsCurve& c1, const NurbsCurve& d0, const NurbsCurve& d1,
                        double tol);

/// Solid primitives (exact), axis along +z from the origin unless noted.
Brep makeBox(const Vec3& size, double tol);
Brep makeCylinder(double radius, double height, double tol);
Brep makeCone(double baseRadius, double topRadius, double height, double tol);
Brep makeSphere(double radius, double tol);
Brep makeTorus(double majorRadius, double minorRadius, double tol);

/// Rotation-minimising frames along a curve at parameters `ts` (sorted):
/// columns (tangent, normal, binormal). Double reflection method.
std::vector<Eigen::Matrix3d> rotationMinimisingFrames(const NurbsCurve& c, const std::vector<double>& ts);

} // namespace semform::nurbs
