#pragma once

#include "semform/nurbs/curve.h"
#include "semform/nurbs/knot_vector.h"
#include "semform/nurbs/types.h"

#include <Eigen/Geometry>
#include <vector>

namespace semform::nurbs {

struct SurfaceClosestPoint {
  double u = 0, v = 0; ///< surface parameters of the closest point
  Vec3 point;
  double distance = 0;
};

/// First (E, F, G) and second (L, M, N) fundamental forms at a point; the
/// second uses the unit normal Su x Sv / |Su x Sv|.
struct FundamentalForms {
  double E = 0, F = 0, G = 0;
  double L = 0, M = 0, N = 0;
};

/// Curvatures at a point (1/length), for the normal Su x Sv.
struct SurfaceCurvature {
  double gaussian = 0, mean = 0;
  double k1 = 0, k2 = 0;                         ///< principal curvatures, k1 >= k2
  Vec3 dir1 = Vec3::Zero(), dir2 = Vec3::Zero(); ///< principal directions (unit, world space)
};

/// An exact, possibly rational, tensor-product NURBS surface.
///
/// Control point P(i, j): i along u (0..countU-1), j along v. Immutable value
/// type; validated construction (InputError naming `knots_u[k]`,
/// `control_points[i][j]`, `weights[i][j]`, ...).
class NurbsSurface {
public:
  NurbsSurface() = default;
  /// points[i][j]; weights empty (non-rational) or the same shape.
  NurbsSurface(int degreeU, int degreeV, std::vector<double> knotsU, std::vector<double> knotsV,
               const std::vector<std::vector<Vec3>>& points, const std::vector<std::vector<double>>& weights = {});
  /// From knot vectors and homogeneous points, row-major cw[i * countV + j].
  NurbsSurface(KnotVector knotsU, KnotVector knotsV, std::vector<Vec4> cw);

  int degreeU() const { return ku_.degree(); }
  int degreeV() const { return kv_.degree(); }
  const KnotVector& knotsU() const { return ku_; }
  const KnotVector& knotsV() const { return kv_; }
  std::size_t countU() const { return ku_.basisCount(); }
  std::size_t countV() const { return kv_.basisCount(); }
  const Vec4& homogeneous(std::size_t i, std::size_t j) const { return cw_[i * countV() + j]; }
  const std::vector<Vec4>& homogeneous() const { return cw_; }
  Vec3 controlPoint(std::size_t i, std::size_t j) const {
    const Vec4& c = homogeneous(i, j);
    return c.head<3>() / c.w();
  }
  double weight(std::size_t i, std::size_t j) const { return homogeneous(i, j).w(); }
  bool isRational() const { return rational_; }

  double uStart() const { return ku_.domainStart(); }
  double uEnd() const { return ku_.domainEnd(); }
  double vStart() const { return kv_.domainStart(); }
  double vEnd() const { return kv_.domainEnd(); }
  /// Throws InputError when (u, v) is not finite or outside the domain.
  void checkParameters(double u, double v) const;

  /// S(u, v). Precondition: inside the domain.
  Vec3 point(double u, double v) const;
  Vec4 homogeneousPoint(double u, double v) const;
  /// Points on the tensor grid us x vs: out[i * vs.size() + j] = S(us[i], vs[j]).
  /// Basis functions are computed once per parameter and each u row is
  /// reduced to an iso-curve first, so a grid costs about (q+1) homogeneous
  /// multiply-adds per point instead of (p+1)(q+1). Parameters must lie in
  /// the domain (throws InputError naming `us[i]` / `vs[j]` otherwise).
  void evaluateGrid(const std::vector<double>& us, const std::vector<double>& vs, Vec3* out) const;
  /// out[k * (order + 1) + l] = d^(k+l) S / du^k dv^l for k + l <= order
  /// (entries with k + l > order are left zero). The NURBS Book A3.6 + A4.4.
  void derivatives(double u, double v, int order, Vec3* out) const;
  /// Unit normal along Su x Sv; at degenerate points (poles, collapsed
  /// edges) the limit from the interior.
  Vec3 normal(double u, double v) const;
  FundamentalForms fundamentalForms(double u, double v) const;
  SurfaceCurvature curvature(double u, double v) const;

  /// The v-direction curve at fixed u (exact).
  NurbsCurve isoCurveAtU(double u) const;
  /// The u-direction curve at fixed v (exact).
  NurbsCurve isoCurveAtV(double v) const;

  /// Closest point: sampling per knot span, then 2D Newton clamped to the domain.
  SurfaceClosestPoint closestPoint(const Vec3& p) const;
  /// The closest point found by the same Newton descent from (u, v) alone:
  /// the local minimum near a good start (a tessellation's parameters of the
  /// point nearest p), without the global sampling.
  SurfaceClosestPoint closestPointFrom(const Vec3& p, double u, double v) const;

  /// Knot refinement in u or v (The NURBS Book A5.4 applied per row).
  NurbsSurface refinedU(const std::vector<double>& X) const;
  NurbsSurface refinedV(const std::vector<double>& X) const;
  /// Same shape, u (or v) running the other way.
  NurbsSurface reversedU() const;
  NurbsSurface reversedV() const;
  /// Parameters swapped: S'(v, u) = S(u, v).
  NurbsSurface transposed() const;
  NurbsSurface reparameterised(double u0, double u1, double v0, double v1) const;
  NurbsSurface transformed(const Eigen::Affine3d& T) const;
  /// Bounding box of the control net (contains the surface).
  Box3 controlBounds() const;

private:
  SurfaceClosestPoint descend(const Vec3& p, double u, double v, double dist2) const;
  void validate();

  KnotVector ku_, kv_;
  std::vector<Vec4> cw_;
  bool rational_ = false;
};

} // namespace semform::nurbs
