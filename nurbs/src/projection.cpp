#include "semform/nurbs/projection.h"

#include "fit_internal.h"
#include "semform/nurbs/error.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace semform::nurbs {

bool detail::lineSurfaceNewton(const NurbsSurface& S, const Vec3& p, const Vec3& d, double& u, double& v, double& t,
                               int maxIt, double scale) {
  Vec3 D[4];
  for (int it = 0; it < maxIt; ++it) {
    S.derivatives(u, v, 1, D);
    const Vec3 F = D[0] - p - t * d;
    if (F.norm() <= 1e-13 * scale)
      return true;
    Eigen::Matrix3d J;
    J.col(0) = D[2];
    J.col(1) = D[1];
    J.col(2) = -d;
    const Eigen::FullPivLU<Eigen::Matrix3d> lu(J);
    if (!lu.isInvertible())
      return false;
    const Vec3 step = lu.solve(F);
    u = std::clamp(u - step.x(), S.uStart(), S.uEnd());
    v = std::clamp(v - step.y(), S.vStart(), S.vEnd());
    t -= step.z();
  }
  S.derivatives(u, v, 1, D);
  return (D[0] - p - t * d).norm() <= 1e-13 * scale;
}

std::optional<LineHit> intersectLine(const NurbsSurface& S, const Vec3& p, const Vec3& dirIn, double tol) {
  const Vec3 d = dirIn.normalized();
  const auto cp = S.closestPoint(p);
  double u = cp.u, v = cp.v, t = (cp.point - p).dot(d);
  detail::lineSurfaceNewton(S, p, d, u, v, t, 60, std::max(1.0, S.controlBounds().diagonal()));
  const Vec3 q = S.point(u, v);
  // A hit is a surface point on the line (clamping to the domain leaves a
  // gap when the line passes outside the face).
  const Vec3 onLine = p + (q - p).dot(d) * d;
  if ((q - onLine).norm() > tol)
    return std::nullopt;
  return LineHit{u, v, (q - p).dot(d), q};
}

namespace {

/// When S is planar (every control point on one plane): the affine map
/// projecting along dir onto that plane, which carries NURBS exactly.
std::optional<Eigen::Affine3d> planarProjection(const NurbsSurface& S, const Vec3& dirIn) {
  Vec3 c = Vec3::Zero();
  const double n = static_cast<double>(S.countU() * S.countV());
  for (std::size_t i = 0; i < S.countU(); ++i)
    for (std::size_t j = 0; j < S.countV(); ++j)
      c += S.controlPoint(i, j) / n;
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < S.countU(); ++i)
    for (std::size_t j = 0; j < S.countV(); ++j)
      C += (S.controlPoint(i, j) - c) * (S.controlPoint(i, j) - c).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  const Vec3 nrm = es.eigenvectors().col(0);
  const double scale = std::max(1.0, S.controlBounds().diagonal());
  for (std::size_t i = 0; i < S.countU(); ++i)
    for (std::size_t j = 0; j < S.countV(); ++j)
      if (std::abs((S.controlPoint(i, j) - c).dot(nrm)) > 1e-12 * scale)
        return std::nullopt;
  const Vec3 d = dirIn.normalized();
  if (std::abs(d.dot(nrm)) < 1e-9)
    return std::nullopt;
  // x' = x - ((x - c)·n / (d·n)) d
  Eigen::Affine3d T = Eigen::Affine3d::Identity();
  T.linear() -= d * nrm.transpose() / d.dot(nrm);
  T.translation() = d * (c.dot(nrm) / d.dot(nrm));
  return T;
}

/// Every sample of a curve lies on the (bounded) face: no overhang.
void checkInside(const NurbsCurve& c, const NurbsSurface& S, const Vec3& dir, double tol) {
  const auto ks = c.knotVector().distinctInDomain();
  for (std::size_t i = 0; i + 1 < ks.size(); ++i)
    for (int k = 0; k < 8; ++k) {
      const double u = ks[i] + (ks[i + 1] - ks[i]) * k / 8.0;
      if (!intersectLine(S, c.point(u), dir, tol))
        throw InputError("projection", "the curve overhangs the surface near curve parameter " + formatNumber(u));
    }
}

/// Knot vector with every non-empty span halved.
KnotVector halved(const KnotVector& kv) {
  std::vector<double> k = kv.knots();
  const auto ks = kv.distinctInDomain();
  for (std::size_t i = 0; i + 1 < ks.size(); ++i)
    k.push_back(0.5 * (ks[i] + ks[i + 1]));
  std::sort(k.begin(), k.end());
  return KnotVector(std::move(k), kv.degree());
}

/// Test parameters between consecutive Greville abscissae.
std::vector<double> midSites(const KnotVector& kv) {
  const auto g = kv.greville();
  std::vector<double> m;
  for (std::size_t i = 0; i + 1 < g.size(); ++i)
    m.push_back(0.5 * (g[i] + g[i + 1]));
  return m;
}

} // namespace

NurbsCurve projectAlong(const NurbsCurve& c, const Vec3& dir, const NurbsSurface& S, double tol, double normalOffset) {
  if (!dir.allFinite() || dir.norm() == 0)
    throw InputError("direction", "projection direction must be a finite non-zero vector");
  const auto project = [&](double u) {
    const auto hit = intersectLine(S, c.point(u), dir, tol);
    if (!hit)
      throw InputError("projection", "the curve overhangs the surface near curve parameter " + formatNumber(u) +
                                         ": the line through " + formatNumber(c.point(u).x()) + ", " +
                                         formatNumber(c.point(u).y()) + ", " + formatNumber(c.point(u).z()) +
                                         " misses it");
    return normalOffset == 0 ? hit->point : Vec3(hit->point + normalOffset * S.normal(hit->u, hit->v));
  };
  if (const auto T = planarProjection(S, dir)) {
    const NurbsCurve onPlane = c.transformed(*T);
    checkInside(onPlane, S, dir, tol);
    if (normalOffset == 0)
      return onPlane;
    const Vec3 n = S.normal(0.5 * (S.uStart() + S.uEnd()), 0.5 * (S.vStart() + S.vEnd()));
    return onPlane.transformed(Eigen::Affine3d(Eigen::Translation3d(normalOffset * n)));
  }
  KnotVector kv = c.clamped().knotVector();
  NurbsCurve base = c.clamped();
  for (int round = 0; round < 8; ++round) {
    const auto g = kv.greville();
    std::vector<Vec4> vals(g.size());
    // Non-rational fit: a projection onto a curved surface is no conic
    // anyway, and the projected cap (non-rational) must share this edge exactly.
    for (std::size_t i = 0; i < g.size(); ++i)
      vals[i] << project(g[i]), 1.0;
    auto P = detail::solveCollocation(kv, g, vals, "projection");
    const NurbsCurve fitted(kv, std::move(P));
    double err = 0;
    for (double m : midSites(kv))
      err = std::max(err, (fitted.point(m) - project(m)).norm());
    if (err <= tol || round == 7)
      return fitted;
    kv = halved(kv);
    std::vector<double> missing;
    std::set_difference(kv.knots().begin(), kv.knots().end(), base.knots().begin(), base.knots().end(),
                        std::back_inserter(missing));
    base = base.refined(missing);
  }
  return base; // not reached
}

NurbsSurface projectAlong(const NurbsSurface& F, const NurbsCurve& uSpace, const Vec3& dir, const NurbsSurface& S,
                          double tol, double normalOffset) {
  if (const auto T = planarProjection(S, dir)) {
    const Vec3 n = S.normal(0.5 * (S.uStart() + S.uEnd()), 0.5 * (S.vStart() + S.vEnd()));
    return F.transformed(Eigen::Translation3d(normalOffset * n) * (*T));
  }
  const KnotVector ku = uSpace.knotVector();
  std::vector<double> vk{0, 0, 0, 0, 0.25, 0.5, 0.75, 1, 1, 1, 1};
  KnotVector kvv(vk, 3);
  const double f0 = F.vStart(), f1 = F.vEnd();
  const auto sample = [&](double u, double v) {
    // uSpace shares F's u parameterisation up to an affine map.
    const double uf =
        F.uStart() + (u - ku.domainStart()) / (ku.domainEnd() - ku.domainStart()) * (F.uEnd() - F.uStart());
    const Vec3 p = F.point(uf, f0 + v * (f1 - f0));
    const auto hit = intersectLine(S, p, dir, tol);
    if (!hit)
      throw InputError("projection",
                       "the surface overhangs the target near (" + formatNumber(uf) + ", " + formatNumber(v) + ")");
    return normalOffset == 0 ? hit->point : Vec3(hit->point + normalOffset * S.normal(hit->u, hit->v));
  };
  for (int round = 0; round < 6; ++round) {
    const auto gu = ku.greville(), gv = kvv.greville();
    // Separable tensor collocation: first along u for every v site, then along v.
    std::vector<std::vector<Vec4>> rows(gv.size());
    for (std::size_t j = 0; j < gv.size(); ++j) {
      std::vector<Vec4> vals(gu.size());
      for (std::size_t i = 0; i < gu.size(); ++i) {
        const Vec3 q = j == 0 ? uSpace.point(gu[i]) : sample(gu[i], gv[j]);
        vals[i] << q, 1.0;
      }
      if (j == 0) {
        // The boundary row is the projected curve itself (exact match of the shared edge).
        rows[j] = uSpace.homogeneous(); // non-rational: projectAlong on a curve fits with w = 1
      } else {
        rows[j] = detail::solveCollocation(ku, gu, vals, "projection");
      }
    }
    std::vector<Vec4> cw(gu.size() * gv.size());
    for (std::size_t i = 0; i < gu.size(); ++i) {
      std::vector<Vec4> col(gv.size());
      for (std::size_t j = 0; j < gv.size(); ++j)
        col[j] = rows[j][i];
      const auto X = detail::solveCollocation(kvv, gv, col, "projection");
      for (std::size_t j = 0; j < gv.size(); ++j)
        cw[i * gv.size() + j] = X[j];
    }
    // Keep the v = 0 row exactly the curve's control points.
    for (std::size_t i = 0; i < gu.size(); ++i)
      cw[i * gv.size()] = rows[0][i];
    const NurbsSurface fitted(ku, kvv, std::move(cw));
    double err = 0;
    for (double mu : midSites(ku))
      for (double mv : midSites(kvv))
        err = std::max(err, (fitted.point(mu, mv) - sample(mu, mv)).norm());
    if (err <= tol || round == 5)
      return fitted;
    kvv = halved(kvv);
  }
  throw InputError("projection", "could not fit the projected surface");
}

} // namespace semform::nurbs
