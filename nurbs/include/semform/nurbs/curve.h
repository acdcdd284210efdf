#pragma once

#include "semform/nurbs/knot_vector.h"
#include "semform/nurbs/types.h"

#include <Eigen/Geometry>
#include <utility>
#include <vector>

namespace semform::nurbs {

/// Result of a closest-point query on a curve.
struct CurveClosestPoint {
  double u = 0; ///< curve parameter of the closest point
  Vec3 point;   ///< world-space closest point
  double distance = 0;
};

/// An exact, possibly rational, 3D NURBS curve.
///
/// Immutable value type: operations return new curves. Control points are
/// stored homogeneously (w·P, w) for evaluation speed; they are never given
/// pre-multiplied by the caller. Construction validates everything (knot
/// vector rules, control point count, finite coordinates, weights > 0, not all
/// control points coincident) and throws InputError naming the item
/// (`knots[i]`, `control_points[i]`, `weights[i]`, `degree`).
class NurbsCurve {
public:
  NurbsCurve() = default;
  /// `weights` empty means non-rational.
  NurbsCurve(int degree, std::vector<double> knots, std::vector<Vec3> controlPoints, std::vector<double> weights = {});
  /// From a validated knot vector and homogeneous control points.
  NurbsCurve(KnotVector knots, std::vector<Vec4> homogeneous);

  int degree() const { return knots_.degree(); }
  const KnotVector& knotVector() const { return knots_; }
  const std::vector<double>& knots() const { return knots_.knots(); }
  std::size_t controlPointCount() const { return cw_.size(); }
  Vec3 controlPoint(std::size_t i) const { return cw_[i].head<3>() / cw_[i].w(); }
  double weight(std::size_t i) const { return cw_[i].w(); }
  std::vector<Vec3> controlPoints() const;
  std::vector<double> weights() const;
  const std::vector<Vec4>& homogeneous() const { return cw_; }
  /// True when some weight differs from the first.
  bool isRational() const { return rational_; }

  double domainStart() const { return knots_.domainStart(); }
  double domainEnd() const { return knots_.domainEnd(); }
  /// Throws InputError(`item`) when u is outside the domain or not finite.
  void checkParameter(double u, const char* item = "u") const;

  /// C(u). Precondition: u in the domain (use checkParameter for user input).
  Vec3 point(double u) const;
  /// Homogeneous point Cw(u).
  Vec4 homogeneousPoint(double u) const;
  /// out[k] = d^k C / du^k for k = 0..order (rational: The NURBS Book A3.2 + A4.2).
  void derivatives(double u, int order, Vec3* out) const;
  std::vector<Vec3> derivatives(double u, int order) const;
  /// Unit tangent; zero vector where the derivative vanishes.
  Vec3 tangent(double u) const;
  /// Curvature |C' x C''| / |C'|^3 (1/length); 0 where C' vanishes.
  double curvature(double u) const;
  /// Curvature vector κ·N = (C' x C'') x C' / |C'|^4.
  Vec3 curvatureVector(double u) const;
  /// Torsion (C' x C'')·C''' / |C' x C''|^2 (1/length); 0 where undefined.
  double torsion(double u) const;

  /// Arc length over [a, b] by adaptive Gauss-Legendre quadrature per knot
  /// span; relative accuracy `relTol`.
  double arcLength(double a, double b, double relTol = 1e-12) const;
  double arcLength() const { return arcLength(domainStart(), domainEnd()); }

  /// Closest point: dense initial sampling per knot span, then Newton
  /// iteration clamped to the domain. Robust for any point.
  CurveClosestPoint closestPoint(const Vec3& p) const;

  /// Knot insertion of u, `times` times (as a refinement, The NURBS Book A5.4). The shape is
  /// unchanged. Throws InputError when u is outside the domain or the
  /// multiplicity would exceed the degree.
  NurbsCurve withKnotInserted(double u, int times = 1) const;
  /// Knot refinement with the sorted knots X (The NURBS Book A5.4).
  NurbsCurve refined(const std::vector<double>& X) const;
  /// Splits at u (strictly inside the domain) into two clamped curves.
  std::pair<NurbsCurve, NurbsCurve> split(double u) const;
  /// The sub-curve over [a, b], clamped.
  NurbsCurve segment(double a, double b) const;
  /// The same curve with clamped knots over the same domain (unclamped
  /// periodic curves become clamped; shape unchanged).
  NurbsCurve clamped() const;
  /// Same shape, parameter running the other way, domain kept.
  NurbsCurve reversed() const;
  /// Same shape, domain mapped affinely to [a, b].
  NurbsCurve reparameterised(double a, double b) const;
  /// Degree raised by t >= 0, shape unchanged (clamped curves only; solved by
  /// collocation in the exactly-containing spline space).
  NurbsCurve degreeElevated(int t) const;
  /// Rigid or affine transform of the control points (exact for NURBS).
  NurbsCurve transformed(const Eigen::Affine3d& T) const;

  /// |C(start) - C(end)| <= tol.
  bool isClosed(double tol) const;
  /// Bounding box of the control points (contains the curve).
  Box3 controlBounds() const;
  /// Size of the control polygon's bounding box diagonal.
  double scale() const { return controlBounds().diagonal(); }

private:
  void validate(const char* pointsItem);

  KnotVector knots_;
  std::vector<Vec4> cw_;
  bool rational_ = false;
};

/// Binomial coefficient as double (small arguments).
double binomial(int n, int k);

} // namespace semform::nurbs
