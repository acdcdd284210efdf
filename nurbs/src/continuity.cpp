#include "semform/nurbs/continuity.h"

#include "semform/nurbs/error.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace semform::nurbs {

const char* continuityName(Continuity c) {
  switch (c) {
  case Continuity::None: return "none";
  case Continuity::G0: return "G0";
  case Continuity::G1: return "G1";
  case Continuity::G2: return "G2";
  }
  return "?";
}

namespace {

double angleBetween(const Vec3& a, const Vec3& b) {
  const double na = a.norm(), nb = b.norm();
  if (na == 0 || nb == 0)
    return 0;
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

void classify(ContinuityReport& r, const ContinuityTolerances& tol, double curvScale) {
  if (r.maxGap > tol.position)
    r.achieved = Continuity::None;
  else if (r.maxAngle > tol.angle)
    r.achieved = Continuity::G0;
  else if (r.maxCurvatureDiff > tol.curvature * std::max(1.0, curvScale))
    r.achieved = Continuity::G1;
  else
    r.achieved = Continuity::G2;
}

/// Derivatives of c at u taken from the left (fromLeft) or right of u.
void sidedDerivatives(const NurbsCurve& c, double u, bool fromLeft, Vec3* d) {
  // Evaluate on the sub-curve so that the knot at u is an end: the one-sided limit.
  if (fromLeft && u > c.domainStart()) {
    const NurbsCurve left = c.segment(c.domainStart(), u);
    left.derivatives(u, 2, d);
  } else if (!fromLeft && u < c.domainEnd()) {
    const NurbsCurve right = c.segment(u, c.domainEnd());
    right.derivatives(u, 2, d);
  } else {
    c.derivatives(u, 2, d);
  }
}

ContinuityReport compareCurveEnds(const Vec3* a, const Vec3* b, const ContinuityTolerances& tol) {
  ContinuityReport r;
  r.maxGap = (a[0] - b[0]).norm();
  r.maxAngle = angleBetween(a[1], b[1]);
  const auto kvec = [](const Vec3* d) {
    const double s2 = d[1].squaredNorm();
    return s2 == 0 ? Vec3::Zero() : Vec3(d[1].cross(d[2]).cross(d[1]) / (s2 * s2));
  };
  const Vec3 ka = kvec(a), kb = kvec(b);
  r.maxCurvatureDiff = (ka - kb).norm();
  r.gapPoint = r.anglePoint = r.curvaturePoint = a[0];
  classify(r, tol, std::max(ka.norm(), kb.norm()));
  return r;
}

/// Surface data at a point of a side: position, unit normal, edge tangent,
/// and the second fundamental form as a function of 3D tangent directions.
struct SidePoint {
  Vec3 p, n, along;
  Vec3 Su, Sv;
  double L = 0, M = 0, N = 0;
  /// II(w1, w2) for tangent vectors w1, w2 (w expressed in the Su, Sv basis).
  double second(const Vec3& w1, const Vec3& w2) const {
    Eigen::Matrix2d I;
    I << Su.dot(Su), Su.dot(Sv), Su.dot(Sv), Sv.dot(Sv);
    const Eigen::Vector2d a = I.ldlt().solve(Eigen::Vector2d(Su.dot(w1), Sv.dot(w1)));
    const Eigen::Vector2d b = I.ldlt().solve(Eigen::Vector2d(Su.dot(w2), Sv.dot(w2)));
    return a.x() * b.x() * L + (a.x() * b.y() + a.y() * b.x()) * M + a.y() * b.y() * N;
  }
};

SidePoint sidePointAt(const NurbsSurface& S, Side s, double t) {
  double u = (s == Side::UMin) ? S.uStart() : (s == Side::UMax) ? S.uEnd() : S.uStart() + t * (S.uEnd() - S.uStart());
  double v = (s == Side::VMin) ? S.vStart() : (s == Side::VMax) ? S.vEnd() : S.vStart() + t * (S.vEnd() - S.vStart());
  Vec3 d[9];
  S.derivatives(u, v, 2, d);
  SidePoint f;
  f.p = d[0];
  f.Su = d[3];
  f.Sv = d[1];
  f.n = S.normal(u, v);
  f.along = (s == Side::VMin || s == Side::VMax) ? d[3] : d[1];
  f.L = d[6].dot(f.n);
  f.M = d[4].dot(f.n);
  f.N = d[2].dot(f.n);
  return f;
}

} // namespace

ContinuityReport curveJoinContinuity(const NurbsCurve& a, const NurbsCurve& b, const ContinuityTolerances& tol) {
  Vec3 da[3], db[3];
  a.derivatives(a.domainEnd(), 2, da);
  b.derivatives(b.domainStart(), 2, db);
  return compareCurveEnds(da, db, tol);
}

ContinuityReport curveKnotContinuity(const NurbsCurve& c, double u, const ContinuityTolerances& tol) {
  c.checkParameter(u, "knot");
  Vec3 l[3], r[3];
  if (u == c.domainStart() || u == c.domainEnd()) {
    // Seam of a closed curve: end vs start.
    c.derivatives(c.domainEnd(), 2, l);
    c.derivatives(c.domainStart(), 2, r);
  } else {
    sidedDerivatives(c, u, true, l);
    sidedDerivatives(c, u, false, r);
  }
  return compareCurveEnds(l, r, tol);
}

ContinuityReport surfaceEdgeContinuity(const NurbsSurface& a, Side sa, const NurbsSurface& b, Side sb, bool same,
                                       int samples, const ContinuityTolerances& tol) {
  if (samples < 2)
    throw InputError("samples", "need at least 2 samples along an edge");
  ContinuityReport r;
  double kScale = 0;
  for (int k = 0; k < samples; ++k) {
    const double t = static_cast<double>(k) / (samples - 1);
    const SidePoint fa = sidePointAt(a, sa, t);
    const SidePoint fb = sidePointAt(b, sb, same ? t : 1.0 - t);
    const double gap = (fa.p - fb.p).norm();
    if (gap > r.maxGap) {
      r.maxGap = gap;
      r.gapAt = t;
      r.gapPoint = fa.p;
    }
    // Normals up to sign: orientation of the two parameterisations is arbitrary.
    double ang = angleBetween(fa.n, fb.n);
    ang = std::min(ang, 3.14159265358979323846 - ang);
    if (ang > r.maxAngle) {
      r.maxAngle = ang;
      r.angleAt = t;
      r.anglePoint = fa.p;
    }
    // Second fundamental forms in a common orthonormal tangent basis
    // (edge direction e1, e2 = n x e1), b's normal aligned with a's.
    double dk = 0;
    if (fa.along.norm() > 0 && fa.n.norm() > 0 && fb.n.norm() > 0) {
      const double sgn = fa.n.dot(fb.n) >= 0 ? 1.0 : -1.0;
      const Vec3 e1 = fa.along.normalized(), e2 = fa.n.cross(e1);
      const double a11 = fa.second(e1, e1), a12 = fa.second(e1, e2), a22 = fa.second(e2, e2);
      const double b11 = sgn * fb.second(e1, e1), b12 = sgn * fb.second(e1, e2), b22 = sgn * fb.second(e2, e2);
      dk = std::max({std::abs(a11 - b11), std::abs(a12 - b12), std::abs(a22 - b22)});
      kScale = std::max({kScale, std::abs(a22), std::abs(b22), std::abs(a11)});
    }
    if (dk > r.maxCurvatureDiff) {
      r.maxCurvatureDiff = dk;
      r.curvatureAt = t;
      r.curvaturePoint = fa.p;
    }
  }
  classify(r, tol, kScale);
  return r;
}

ContinuityReport edgeContinuity(const Brep& brep, const BrepEdge& e, int samples, const ContinuityTolerances& tol) {
  return surfaceEdgeContinuity(brep.faces()[static_cast<std::size_t>(e.face0)].surface, e.side0,
                               brep.faces()[static_cast<std::size_t>(e.face1)].surface, e.side1, e.sameDirection,
                               samples, tol);
}

} // namespace semform::nurbs
