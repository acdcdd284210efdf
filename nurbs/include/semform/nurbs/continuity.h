#pragma once

#include "semform/nurbs/brep.h"
#include "semform/nurbs/curve.h"
#include "semform/nurbs/surface.h"

namespace semform::nurbs {

/// Geometric continuity orders, ordered (G0 < G1 < G2).
enum class Continuity { None = -1, G0 = 0, G1 = 1, G2 = 2 };
const char* continuityName(Continuity c);

/// Thresholds deciding which order a join achieves.
struct ContinuityTolerances {
  double position = 1e-6;  ///< G0: largest gap (model units)
  double angle = 1e-6;     ///< G1: largest tangent / normal angle (radians)
  double curvature = 1e-4; ///< G2: largest curvature difference, relative to max(1, |k|) (1/length)
};

/// Measured continuity of a join: the achieved order and the worst values,
/// each with where it occurs.
struct ContinuityReport {
  Continuity achieved = Continuity::None;
  double maxGap = 0;           ///< positional gap
  double maxAngle = 0;         ///< radians between tangents (curves) or normals (surfaces)
  double maxCurvatureDiff = 0; ///< curves: |k1 N1 - k2 N2|; surfaces: normal curvatures across and along the edge
  double gapAt = 0, angleAt = 0, curvatureAt = 0; ///< edge parameter in [0, 1] of each worst value
  Vec3 gapPoint = Vec3::Zero(), anglePoint = Vec3::Zero(), curvaturePoint = Vec3::Zero();
};

/// Continuity where curve a ends and curve b starts (end of a vs start of b).
ContinuityReport curveJoinContinuity(const NurbsCurve& a, const NurbsCurve& b, const ContinuityTolerances& tol = {});
/// Continuity of a curve across its interior knot u (left vs right limits),
/// or across the seam of a closed curve when u is a domain end.
ContinuityReport curveKnotContinuity(const NurbsCurve& c, double u, const ContinuityTolerances& tol = {});

/// Continuity between two surfaces along a shared edge: side `sa` of a and
/// side `sb` of b, sampled at `samples` points (`sameDirection` as in
/// BrepEdge). Normals are compared up to sign (orientation is the B-rep's
/// business); G2 compares normal curvature along and across the edge.
ContinuityReport surfaceEdgeContinuity(const NurbsSurface& a, Side sa, const NurbsSurface& b, Side sb,
                                       bool sameDirection, int samples = 33, const ContinuityTolerances& tol = {});

/// Continuity along a B-rep edge.
ContinuityReport edgeContinuity(const Brep& brep, const BrepEdge& e, int samples = 33,
                                const ContinuityTolerances& tol = {});

} // namespace semform::nurbs
