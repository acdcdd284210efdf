#include "semform/nurbs/primitives.h"

#include "semform/nurbs/error.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace semform::nurbs {

namespace {

void checkRadius(double r, const char* item) {
  if (!std::isfinite(r) || !(r > 0))
    throw InputError(item, "radius must be a positive finite number");
}
Vec3 unitAxis(const Vec3& a, const char* item) {
  if (!a.allFinite() || a.norm() < 1e-300)
    throw InputError(item, "axis must be a finite non-zero vector");
  return a.normalized();
}
} // namespace

Vec3 anyPerpendicular(const Vec3& n) {
  const Vec3 a = std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  return (a - a.dot(n) * n).normalized();
}

NurbsCurve makeArc(const Vec3& O, const Vec3& X, const Vec3& Y, double r, double ths, double the) {
  checkRadius(r, "radius");
  if (!(std::isfinite(ths) && std::isfinite(the) && the > ths && the - ths <= 2 * std::numbers::pi + 1e-12))
    throw InputError("angle", "arc needs start < end and a sweep of at most 360 degrees");
  // The NURBS Book A7.1.
  const double theta = the - ths;
  const int narcs = theta <= std::numbers::pi / 2 + 1e-12     ? 1
                    : theta <= std::numbers::pi + 1e-12       ? 2
                    : theta <= 1.5 * std::numbers::pi + 1e-12 ? 3
                                                              : 4;
  const double dtheta = theta / narcs;
  const int n = 2 * narcs;
  const double w1 = std::cos(dtheta / 2.0);
  std::vector<Vec3> P(static_cast<std::size_t>(n + 1));
  std::vector<double> W(static_cast<std::size_t>(n + 1), 1.0);
  Vec3 P0 = O + r * std::cos(ths) * X + r * std::sin(ths) * Y;
  Vec3 T0 = -std::sin(ths) * X + std::cos(ths) * Y;
  P[0] = P0;
  int index = 0;
  double angle = ths;
  for (int i = 1; i <= narcs; ++i) {
    angle += dtheta;
    const Vec3 P2 = O + r * std::cos(angle) * X + r * std::sin(angle) * Y;
    P[static_cast<std::size_t>(index + 2)] = P2;
    const Vec3 T2 = -std::sin(angle) * X + std::cos(angle) * Y;
    // Intersection of the tangent lines P0 + s T0 and P2 + t T2 (symmetric: midpoint rule).
    const Vec3 mid = 0.5 * (P0 + P2);
    const Vec3 dir = (mid - O).normalized();
    P[static_cast<std::size_t>(index + 1)] = O + dir * (r / w1);
    W[static_cast<std::size_t>(index + 1)] = w1;
    index += 2;
    P0 = P2;
    T0 = T2;
  }
  std::vector<double> U(static_cast<std::size_t>(n + 4));
  for (int k = 0; k < 3; ++k) {
    U[static_cast<std::size_t>(k)] = 0.0;
    U[static_cast<std::size_t>(n + 1 + k)] = 1.0;
  }
  for (int i = 1; i < narcs; ++i) {
    U[static_cast<std::size_t>(2 * i + 1)] = static_cast<double>(i) / narcs;
    U[static_cast<std::size_t>(2 * i + 2)] = static_cast<double>(i) / narcs;
  }
  return NurbsCurve(2, std::move(U), std::move(P), std::move(W));
}

NurbsCurve makeCircle(const Vec3& center, const Vec3& normal, double radius, const Vec3& xAxis) {
  const Vec3 n = unitAxis(normal, "normal");
  Vec3 x = xAxis - xAxis.dot(n) * n;
  x = x.norm() > 1e-12 ? Vec3(x.normalized()) : anyPerpendicular(n);
  const Vec3 y = n.cross(x);
  return makeArc(center, x, y, radius, 0.0, 2 * std::numbers::pi);
}

NurbsSurface makeRevolvedSurface(const NurbsCurve& profile, const Vec3& S, const Vec3& axis, double theta) {
  const Vec3 T = unitAxis(axis, "axis");
  if (!(std::isfinite(theta) && theta > 0 && theta <= 2 * std::numbers::pi + 1e-12))
    throw InputError("angle", "revolution angle must be in (0, 2π] radians");
  // The NURBS Book A8.1: each profile control point sweeps a circular arc
  // whose weights multiply the profile weight.
  const int narcs = theta <= std::numbers::pi / 2 + 1e-12     ? 1
                    : theta <= std::numbers::pi + 1e-12       ? 2
                    : theta <= 1.5 * std::numbers::pi + 1e-12 ? 3
                                                              : 4;
  const double dtheta = theta / narcs;
  const double wm = std::cos(dtheta / 2.0);
  const std::size_t nv = static_cast<std::size_t>(2 * narcs + 1);
  std::vector<double> V(nv + 3);
  for (int k = 0; k < 3; ++k) {
    V[static_cast<std::size_t>(k)] = 0.0;
    V[nv + static_cast<std::size_t>(k)] = 1.0;
  }
  for (int i = 1; i < narcs; ++i) {
    V[static_cast<std::size_t>(2 * i + 1)] = static_cast<double>(i) / narcs;
    V[static_cast<std::size_t>(2 * i + 2)] = static_cast<double>(i) / narcs;
  }
  const std::size_t nu = profile.controlPointCount();
  std::vector<Vec4> cw(nu * nv);
  for (std::size_t i = 0; i < nu; ++i) {
    const Vec3 P = profile.controlPoint(i);
    const double w = profile.weight(i);
    const Vec3 O = S + (P - S).dot(T) * T;
    Vec3 X = P - O;
    const double r = X.norm();
    const Vec3 Xu = r > 0 ? Vec3(X / r) : anyPerpendicular(T);
    const Vec3 Y = T.cross(Xu);
    for (std::size_t j = 0; j < nv; ++j) {
      const int arc = static_cast<int>(j) / 2;
      Vec3 Q;
      double wj = 1.0;
      if (j % 2 == 0) {
        const double a = dtheta * static_cast<double>(j / 2);
        Q = O + r * (std::cos(a) * Xu + std::sin(a) * Y);
      } else {
        const double a = dtheta * (arc + 0.5);
        Q = O + (r / wm) * (std::cos(a) * Xu + std::sin(a) * Y);
        wj = wm;
      }
      cw[i * nv + j] << w * wj * Q, w * wj;
    }
  }
  return NurbsSurface(profile.knotVector(), KnotVector(std::move(V), 2), std::move(cw));
}

std::vector<NurbsCurve> makeCompatible(const std::vector<NurbsCurve>& curves) {
  if (curves.empty())
    return {};
  int p = 0;
  for (const auto& c : curves)
    p = std::max(p, c.degree());
  std::vector<NurbsCurve> cs;
  cs.reserve(curves.size());
  for (const auto& c : curves)
    cs.push_back(c.clamped().reparameterised(0.0, 1.0).degreeElevated(p - c.degree()));
  // Merged knot vector: every value with its largest multiplicity.
  std::vector<double> merged;
  for (const auto& c : cs) {
    std::vector<double> m;
    const auto& U = c.knots();
    std::size_t a = 0, b = 0;
    while (a < merged.size() || b < U.size()) {
      if (b >= U.size() || (a < merged.size() && merged[a] < U[b]))
        m.push_back(merged[a++]);
      else if (a >= merged.size() || U[b] < merged[a])
        m.push_back(U[b++]);
      else {
        m.push_back(U[b]);
        ++a;
        ++b;
      }
    }
    merged = std::move(m);
  }
  for (auto& c : cs) {
    std::vector<double> missing;
    std::set_difference(merged.begin(), merged.end(), c.knots().begin(), c.knots().end(), std::back_inserter(missing));
    c = c.refined(missing);
  }
  return cs;
}

NurbsSurface makeRuledSurface(const NurbsCurve& a, const NurbsCurve& b) {
  const auto cs = makeCompatible({a, b});
  const std::size_t nu = cs[0].controlPointCount();
  std::vector<Vec4> cw(nu * 2);
  for (std::size_t i = 0; i < nu; ++i) {
    cw[i * 2] = cs[0].homogeneous()[i];
    cw[i * 2 + 1] = cs[1].homogeneous()[i];
  }
  return NurbsSurface(cs[0].knotVector(), KnotVector({0, 0, 1, 1}, 1), std::move(cw));
}

NurbsSurface makeCylinderSurface(const Vec3& base, const Vec3& axis, double radius, double height) {
  return makeConeSurface(base, axis, radius, radius, height);
}

NurbsSurface makeConeSurface(const Vec3& base, const Vec3& axis, double r0, double r1, double h) {
  const Vec3 a = unitAxis(axis, "axis");
  checkRadius(r0, "base_radius");
  if (!std::isfinite(r1) || r1 < 0)
    throw InputError("top_radius", "radius must be a finite number >= 0");
  if (!std::isfinite(h) || !(h > 0))
    throw InputError("height", "height must be a positive finite number");
  const Vec3 x = anyPerpendicular(a);
  const NurbsCurve line(1, {0, 0, 1, 1}, {base + r0 * x, base + h * a + r1 * x});
  return makeRevolvedSurface(line, base, a, 2 * std::numbers::pi);
}

NurbsSurface makeSphereSurface(const Vec3& center, double radius) {
  checkRadius(radius, "radius");
  // Half circle from the south to the north pole in the xz plane, revolved about z.
  const NurbsCurve half = makeArc(center, Vec3::UnitZ(), -Vec3::UnitX(), radius, -std::numbers::pi, 0.0);
  return makeRevolvedSurface(half.reparameterised(0, 1), center, Vec3::UnitZ(), 2 * std::numbers::pi);
}

NurbsSurface makeTorusSurface(const Vec3& center, const Vec3& axis, double R, double r) {
  const Vec3 a = unitAxis(axis, "axis");
  checkRadius(R, "major_radius");
  checkRadius(r, "minor_radius");
  if (!(r < R))
    throw InputError("minor_radius", "the minor radius must be smaller than the major radius");
  const Vec3 x = anyPerpendicular(a);
  const NurbsCurve c = makeCircle(center + R * x, a.cross(x), r, x);
  return makeRevolvedSurface(c, center, a, 2 * std::numbers::pi);
}

} // namespace semform::nurbs
