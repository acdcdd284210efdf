#include "semform/kernel/point_solver.h"

#include "semform/nurbs/error.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>

namespace semform {

const char* statusName(PointSolveStatus s) {
  switch (s) {
  case PointSolveStatus::Solved: return "solved";
  case PointSolveStatus::Conflicting: return "conflicting";
  case PointSolveStatus::NotConverged: return "not_converged";
  case PointSolveStatus::MirrorFlip: return "mirror_flip";
  }
  return "?";
}

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using Kind = PointConstraint::Kind;

Vec3 P(const VectorXd& x, int i) {
  return x.segment<3>(3 * i);
}

int equationCount(const PointConstraint& c) {
  switch (c.kind) {
  case Kind::Fix: return 3;
  case Kind::Plane:
    if (c.hasNormal)
      return static_cast<int>(c.points.size()) - (c.hasThrough ? 0 : 1);
    return std::max(0, static_cast<int>(c.points.size()) - 3);
  default: return 1;
  }
}

/// Residuals of one constraint (length units), appended at out[0..].
void residuals(const PointConstraint& c, const VectorXd& x, double value, double* out) {
  const auto& p = c.points;
  switch (c.kind) {
  case Kind::Fix: {
    const Vec3 d = P(x, p[0]) - c.at;
    out[0] = d.x(), out[1] = d.y(), out[2] = d.z();
    return;
  }
  case Kind::Distance: out[0] = (P(x, p[0]) - P(x, p[1])).norm() - value; return;
  case Kind::Angle: {
    const Vec3 a = P(x, p[0]) - P(x, p[1]), b = P(x, p[2]) - P(x, p[1]);
    const double na = a.norm(), nb = b.norm();
    // cos form: smooth everywhere, scaled to length units by the arm lengths.
    out[0] = (na > 0 && nb > 0) ? (a.dot(b) / (na * nb) - std::cos(value * std::numbers::pi / 180)) * std::sqrt(na * nb)
                                : 0.0;
    return;
  }
  case Kind::DistanceToLine: {
    const Vec3 ab = P(x, p[2]) - P(x, p[1]);
    const double l = ab.norm();
    out[0] = (l > 0 ? (P(x, p[0]) - P(x, p[1])).cross(ab).norm() / l : (P(x, p[0]) - P(x, p[1])).norm()) - value;
    return;
  }
  case Kind::EqualDistance: out[0] = (P(x, p[0]) - P(x, p[1])).norm() - (P(x, p[2]) - P(x, p[3])).norm(); return;
  case Kind::Plane: {
    int k = 0;
    if (c.hasNormal) {
      const Vec3 o = c.hasThrough ? c.through : P(x, p[0]);
      for (std::size_t i = c.hasThrough ? 0 : 1; i < p.size(); ++i)
        out[k++] = c.normal.dot(P(x, p[i]) - o);
    } else {
      const Vec3 o = P(x, p[0]), e1 = P(x, p[1]) - o, e2 = P(x, p[2]) - o;
      const double s = std::max(e1.norm() * e2.norm(), 1e-300);
      for (std::size_t i = 3; i < p.size(); ++i)
        out[k++] = e1.cross(e2).dot(P(x, p[i]) - o) / s;
    }
    return;
  }
  }
}

/// A residual a designer reads: angles in degrees, the rest in length units.
double reportedResidual(const PointConstraint& c, const VectorXd& x, double value) {
  if (c.kind == Kind::Angle) {
    const Vec3 a = P(x, c.points[0]) - P(x, c.points[1]), b = P(x, c.points[2]) - P(x, c.points[1]);
    return std::atan2(a.cross(b).norm(), a.dot(b)) * 180 / std::numbers::pi - value;
  }
  double r[64];
  const int n = equationCount(c);
  std::vector<double> big;
  double* out = r;
  if (n > 64) {
    big.resize(static_cast<std::size_t>(n));
    out = big.data();
  }
  residuals(c, x, value, out);
  double m = 0;
  for (int i = 0; i < n; ++i)
    m = std::max(m, std::abs(out[i]));
  return m;
}

/// Exact Jacobian rows for the constraints whose gradients are simple
/// (fix, distance, equal distance, plane with a normal); false for the rest,
/// which take central differences.
bool analyticJacobian(const PointConstraint& c, const VectorXd& x, MatrixXd& J, int row) {
  const auto& p = c.points;
  const auto put = [&](int r, int point, const Vec3& g) { J.block<1, 3>(r, 3 * point) += g.transpose(); };
  switch (c.kind) {
  case Kind::Fix: J.block<3, 3>(row, 3 * p[0]).setIdentity(); return true;
  case Kind::Distance: {
    const Vec3 d = P(x, p[0]) - P(x, p[1]);
    const double l = d.norm();
    if (l == 0)
      return false;
    put(row, p[0], d / l);
    put(row, p[1], -d / l);
    return true;
  }
  case Kind::EqualDistance: {
    const Vec3 d1 = P(x, p[0]) - P(x, p[1]), d2 = P(x, p[2]) - P(x, p[3]);
    const double l1 = d1.norm(), l2 = d2.norm();
    if (l1 == 0 || l2 == 0)
      return false;
    put(row, p[0], d1 / l1);
    put(row, p[1], -d1 / l1);
    put(row, p[2], -d2 / l2);
    put(row, p[3], d2 / l2);
    return true;
  }
  case Kind::Plane: {
    if (!c.hasNormal)
      return false;
    int r = row;
    for (std::size_t i = c.hasThrough ? 0 : 1; i < p.size(); ++i, ++r) {
      put(r, p[i], c.normal);
      if (!c.hasThrough)
        put(r, p[0], -c.normal);
    }
    return true;
  }
  default: return false;
  }
}

struct Assembled {
  VectorXd r;
  MatrixXd J;
  std::vector<int> rowOwner; // constraint index of each row
};

Assembled assemble(const PointSystem& sys, const std::vector<double>& values, const VectorXd& x, double h) {
  int m = 0;
  for (const auto& c : sys.constraints)
    m += equationCount(c);
  Assembled A;
  A.r.resize(m);
  A.J = MatrixXd::Zero(m, x.size());
  A.rowOwner.resize(static_cast<std::size_t>(m));
  int row = 0;
  std::vector<double> plus, minus;
  for (std::size_t ci = 0; ci < sys.constraints.size(); ++ci) {
    const auto& c = sys.constraints[ci];
    const int n = equationCount(c);
    if (n == 0)
      continue;
    residuals(c, x, values[ci], A.r.data() + row);
    plus.resize(static_cast<std::size_t>(n));
    minus.resize(static_cast<std::size_t>(n));
    if (analyticJacobian(c, x, A.J, row)) {
      for (int e = 0; e < n; ++e)
        A.rowOwner[static_cast<std::size_t>(row + e)] = static_cast<int>(ci);
      row += n;
      continue;
    }
    // Central differences over the constraint's own points only.
    VectorXd xx = x;
    std::vector<int> pts = c.points;
    std::sort(pts.begin(), pts.end());
    pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
    for (int pi : pts)
      for (int k = 0; k < 3; ++k) {
        const int col = 3 * pi + k;
        const double x0 = xx[col];
        xx[col] = x0 + h;
        residuals(c, xx, values[ci], plus.data());
        xx[col] = x0 - h;
        residuals(c, xx, values[ci], minus.data());
        xx[col] = x0;
        for (int e = 0; e < n; ++e)
          A.J(row + e, col) = (plus[static_cast<std::size_t>(e)] - minus[static_cast<std::size_t>(e)]) / (2 * h);
      }
    for (int e = 0; e < n; ++e)
      A.rowOwner[static_cast<std::size_t>(row + e)] = static_cast<int>(ci);
    row += n;
  }
  return A;
}

/// Residuals only (no Jacobian): for line searches.
double residualNorm(const PointSystem& sys, const std::vector<double>& values, const VectorXd& x,
                    bool infinity = false) {
  double sum = 0, mx = 0;
  double buf[64];
  std::vector<double> big;
  for (std::size_t ci = 0; ci < sys.constraints.size(); ++ci) {
    const auto& c = sys.constraints[ci];
    const int n = equationCount(c);
    double* out = buf;
    if (n > 64) {
      big.resize(static_cast<std::size_t>(n));
      out = big.data();
    }
    residuals(c, x, values[ci], out);
    for (int e = 0; e < n; ++e) {
      sum += out[e] * out[e];
      mx = std::max(mx, std::abs(out[e]));
    }
  }
  return infinity ? mx : std::sqrt(sum);
}

/// Rows that depend linearly on earlier rows (greedy Gram–Schmidt on the
/// normalised rows), and the rank.
std::vector<char> dependentRows(const MatrixXd& J, int& rank) {
  std::vector<VectorXd> basis;
  std::vector<char> dep(static_cast<std::size_t>(J.rows()), 0);
  for (int i = 0; i < J.rows(); ++i) {
    VectorXd v = J.row(i).transpose();
    const double n0 = v.norm();
    if (n0 == 0) {
      dep[static_cast<std::size_t>(i)] = 1;
      continue;
    }
    v /= n0;
    for (int pass = 0; pass < 2; ++pass)
      for (const auto& b : basis)
        v -= v.dot(b) * b;
    if (v.norm() < 1e-6) {
      dep[static_cast<std::size_t>(i)] = 1;
      continue;
    }
    basis.push_back(v.normalized());
  }
  rank = static_cast<int>(basis.size());
  return dep;
}

struct Triple {
  int a, b, c;
};

/// Orientation sign of a constrained triangle about the reference normal.
int orientation(const VectorXd& x, const Triple& t, const Vec3& N, double eps) {
  const double s = (P(x, t.b) - P(x, t.a)).cross(P(x, t.c) - P(x, t.a)).dot(N);
  return s > eps ? 1 : s < -eps ? -1 : 0;
}

} // namespace

PointSolveReport solvePoints(const PointSystem& sys, const std::vector<double>& protoValues,
                             const PointSolveOptions& opt) {
  SEMFORM_ASSERT(protoValues.size() == sys.constraints.size());
  std::vector<double> target(sys.constraints.size());
  for (std::size_t i = 0; i < target.size(); ++i)
    target[i] = sys.constraints[i].value;
  return solvePoints(
      sys,
      [&](double t) {
        std::vector<double> v(target.size());
        for (std::size_t i = 0; i < v.size(); ++i)
          v[i] = (1 - t) * protoValues[i] + t * target[i];
        return v;
      },
      opt);
}

PointSolveReport solvePoints(const PointSystem& sys, const std::function<std::vector<double>(double)>& valuesAt,
                             const PointSolveOptions& opt) {
  const int n = static_cast<int>(sys.prototype.size());
  const std::vector<double> protoValues = valuesAt(0.0);
  PointSolveReport rep;
  VectorXd x0(3 * n);
  for (int i = 0; i < n; ++i)
    x0.segment<3>(3 * i) = sys.prototype[static_cast<std::size_t>(i)];
  nurbs::Box3 box;
  for (const auto& p : sys.prototype)
    box.extend(p);
  const double scale = std::max(1.0, box.diagonal());
  const double tol = opt.tolerance * scale;
  const double h = 1e-7 * scale;
  const std::vector<double> target = valuesAt(1.0);

  // Orientation reference: the prototype's plane when it is planar.
  std::vector<Triple> triples;
  for (const auto& c : sys.constraints) {
    if (c.kind == Kind::Angle)
      triples.push_back({c.points[1], c.points[0], c.points[2]});
    if (c.kind == Kind::DistanceToLine)
      triples.push_back({c.points[1], c.points[2], c.points[0]});
  }
  Vec3 N = Vec3::Zero();
  bool planar = false;
  if (n >= 3) {
    Vec3 cen = Vec3::Zero();
    for (const auto& p : sys.prototype)
      cen += p / n;
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
    for (const auto& p : sys.prototype)
      C += (p - cen) * (p - cen).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
    N = es.eigenvectors().col(0);
    planar = std::sqrt(std::max(0.0, es.eigenvalues()(0)) / n) <= 1e-9 * scale && es.eigenvalues()(1) > 0;
  }
  const double eps = 1e-9 * scale * scale;
  std::vector<int> protoSign;
  for (const auto& t : triples)
    protoSign.push_back(planar ? orientation(x0, t, N, eps) : 0);

  // Continuation schedule.
  int steps = opt.continuationSteps;
  if (steps <= 0) {
    double move = 0;
    for (std::size_t i = 0; i < target.size(); ++i) {
      const auto k = sys.constraints[i].kind;
      const double d = std::abs(target[i] - protoValues[i]);
      move = std::max(move, k == Kind::Angle ? d / 30.0 : d / std::max(0.05 * scale, std::abs(protoValues[i])) / 0.5);
    }
    // Clamped before the conversion: an extreme target (a radius of 1e93
    // from the fuzzer) made `move` overflow int.
    steps = move < 32 ? std::max(1, static_cast<int>(std::ceil(move))) : 32;
  }

  // Gauss–Newton projection onto the constraints with minimum-norm steps:
  // directions the constraints leave open are not moved.
  // Damped minimum-norm Gauss–Newton (Levenberg–Marquardt in the row
  // space): dx = -J^T (J J^T + λ I)^-1 r stays in the span of the
  // constraint gradients, so directions the constraints leave open are not
  // moved, and the damping tames redundant or nearly dependent rows.
  const auto project = [&](VectorXd& x, const std::vector<double>& vals, int maxIt) {
    double lambda = 1e-12;
    for (int it = 0; it < maxIt; ++it) {
      ++rep.iterations;
      const Assembled A = assemble(sys, vals, x, h);
      if (A.r.size() == 0)
        return true;
      if (A.r.lpNorm<Eigen::Infinity>() <= tol)
        return true;
      const double res = A.r.norm();
      const MatrixXd JJt = A.J * A.J.transpose();
      const double scaleJ = std::max(JJt.trace() / static_cast<double>(JJt.rows()), 1e-300);
      bool moved = false;
      for (int tries = 0; tries < 40 && !moved; ++tries) {
        MatrixXd M = JJt;
        M.diagonal().array() += lambda * scaleJ;
        const VectorXd dx = -A.J.transpose() * M.ldlt().solve(A.r);
        const VectorXd xn = x + dx;
        if (dx.allFinite() && residualNorm(sys, vals, xn) < res) {
          x = xn;
          moved = true;
          lambda = std::max(1e-15, lambda * 0.1);
        } else {
          lambda = lambda < 1e-9 ? 1e-9 : lambda * 10;
        }
      }
      if (!moved)
        return false;
    }
    return residualNorm(sys, vals, x, true) <= tol;
  };

  if (opt.plainGaussNewton) {
    VectorXd x = x0;
    for (int it = 0; it < opt.maxIterations; ++it) {
      ++rep.iterations;
      const Assembled A = assemble(sys, target, x, h);
      if (A.r.size() == 0 || A.r.lpNorm<Eigen::Infinity>() <= tol)
        break;
      Eigen::CompleteOrthogonalDecomposition<MatrixXd> cod(A.J);
      x -= cod.solve(A.r);
    }
    rep.points.resize(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i)
      rep.points[static_cast<std::size_t>(i)] = P(x, i);
    const Assembled A = assemble(sys, target, x, h);
    rep.status = A.r.size() == 0 || A.r.lpNorm<Eigen::Infinity>() <= 10 * tol ? PointSolveStatus::Solved
                                                                              : PointSolveStatus::NotConverged;
    return rep;
  }

  VectorXd x = x0;
  std::vector<double> vals(target.size());
  for (int s = 1; s <= steps; ++s) {
    vals = valuesAt(static_cast<double>(s) / steps);
    // An intermediate step that cannot be met is passed over; the last decides.
    project(x, vals, opt.maxIterations);
  }
  // Polish: slide along the constraint manifold towards the prototype (its
  // tangent part of x0 - x, then re-project) while that brings it closer,
  // so open degrees of freedom end exactly at their prototype values.
  for (int k = 0; k < 20; ++k) {
    const Assembled A = assemble(sys, target, x, h);
    if (A.r.size() && A.r.lpNorm<Eigen::Infinity>() > tol)
      break;
    const VectorXd toProto = x0 - x;
    VectorXd tangent = toProto;
    if (A.r.size()) {
      Eigen::CompleteOrthogonalDecomposition<MatrixXd> cod(A.J);
      cod.setThreshold(1e-8);
      tangent -= cod.solve(A.J * toProto);
    }
    if (tangent.norm() <= 1e-10 * scale)
      break;
    VectorXd xn = x + tangent;
    if (!project(xn, target, 20) || (xn - x0).norm() >= (x - x0).norm() - 1e-12 * scale)
      break;
    x = xn;
  }

  // Diagnostics at the final configuration.
  const Assembled A = assemble(sys, target, x, h);
  int rank = 0;
  const std::vector<char> dep = dependentRows(A.J, rank);
  rep.degreesOfFreedom = 3 * n - rank;
  rep.points.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i)
    rep.points[static_cast<std::size_t>(i)] = P(x, i);
  std::vector<char> depConstraint(sys.constraints.size(), 0);
  for (std::size_t r = 0; r < dep.size(); ++r)
    if (dep[r])
      depConstraint[static_cast<std::size_t>(A.rowOwner[r])] = 1;
  double worst = 0;
  for (std::size_t i = 0; i < sys.constraints.size(); ++i) {
    const double r = reportedResidual(sys.constraints[i], x, target[i]);
    rep.residuals.push_back({sys.constraints[i].id, r});
    const double lim = sys.constraints[i].kind == Kind::Angle ? 1e-6 : 10 * tol;
    worst = std::max(worst, std::abs(r) / lim);
  }
  const bool satisfied = worst <= 1.0;
  for (std::size_t i = 0; i < sys.constraints.size(); ++i) {
    if (!depConstraint[i])
      continue;
    (satisfied ? rep.redundant : rep.conflicting).push_back(sys.constraints[i].id);
  }
  if (!satisfied) {
    std::string worstIds;
    for (std::size_t i = 0; i < rep.residuals.size(); ++i) {
      const double lim = sys.constraints[i].kind == Kind::Angle ? 1e-6 : 10 * tol;
      if (std::abs(rep.residuals[i].residual) > lim) {
        worstIds += (worstIds.empty() ? "" : ", ") + rep.residuals[i].id + " (off by " +
                    formatNumber(rep.residuals[i].residual) + ")";
        if (!depConstraint[i] && !rep.conflicting.empty())
          rep.conflicting.push_back(rep.residuals[i].id);
      }
    }
    if (!rep.conflicting.empty()) {
      rep.status = PointSolveStatus::Conflicting;
      std::string ids;
      for (const auto& c : rep.conflicting)
        ids += (ids.empty() ? "" : ", ") + c;
      rep.message = "the point constraints conflict: " + ids + " cannot hold together; unsatisfied: " + worstIds;
    } else {
      rep.status = PointSolveStatus::NotConverged;
      rep.message = "the point constraints could not be satisfied (no configuration found): " + worstIds;
    }
    return rep;
  }
  for (std::size_t k = 0; k < triples.size(); ++k) {
    if (protoSign[k] == 0)
      continue;
    const int s = orientation(x, triples[k], N, eps);
    if (s != 0 && s != protoSign[k]) {
      rep.status = PointSolveStatus::MirrorFlip;
      rep.message = "the solution flipped to the mirror configuration at points " +
                    sys.names[static_cast<std::size_t>(triples[k].a)] + ", " +
                    sys.names[static_cast<std::size_t>(triples[k].b)] + ", " +
                    sys.names[static_cast<std::size_t>(triples[k].c)] +
                    "; the parameters move too far from the prototype's";
      return rep;
    }
  }
  rep.status = PointSolveStatus::Solved;
  return rep;
}

} // namespace semform
