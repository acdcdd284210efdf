#include "semform/nurbs/construction.h"

#include "fit_internal.h"
#include "semform/nurbs/error.h"
#include "semform/nurbs/primitives.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

namespace semform::nurbs {

namespace {

double rad(double deg) {
  return deg * std::numbers::pi / 180.0;
}

std::string num(double v) {
  return formatNumber(v, 6);
}

/// Samples of a curve: per knot span, enough for planarity and shape tests.
std::vector<double> sampleParams(const NurbsCurve& c, int perSpan = 32) {
  const auto ks = c.knotVector().distinctInDomain();
  const int per = std::max(4, std::min(perSpan, 2048 / static_cast<int>(ks.size())));
  std::vector<double> ts;
  for (std::size_t i = 0; i + 1 < ks.size(); ++i)
    for (int s = 0; s < per; ++s)
      ts.push_back(ks[i] + (ks[i + 1] - ks[i]) * s / per);
  ts.push_back(ks.back());
  return ts;
}

void checkTol(double tol) {
  if (!(std::isfinite(tol) && tol > 0))
    throw InputError("tolerance", "tolerance must be a positive finite number");
}

Vec3 unitVector(const Vec3& v, const char* item) {
  if (!v.allFinite() || v.norm() < 1e-300)
    throw InputError(item, "must be a finite non-zero vector");
  return v.normalized();
}

/// Star-shapedness about the centroid: the fan cap's Jacobian keeps its sign.
void checkStarShaped(const NurbsCurve& c, const CurvePlane& pl, const char* item) {
  const double scale = c.scale();
  for (double t : sampleParams(c, 48)) {
    Vec3 d[2];
    c.derivatives(t, 1, d);
    const double s = (d[0] - pl.centroid).cross(d[1]).dot(pl.normal);
    if (s < -1e-12 * scale * d[1].norm())
      throw InputError(
          item, "the closed profile is not star-shaped about its centroid (at u = " + num(t) +
                    "): its planar cap cannot be built without trimming; split the profile or make it convex there");
  }
}

/// Interpolates the sections' control points along v (homogeneous, per
/// column) at the given parameters with degree q: the lateral surface of a
/// loft. Sections must be compatible.
NurbsSurface loftSurface(const std::vector<NurbsCurve>& secs, const std::vector<double>& vparams, int q) {
  const std::size_t K = secs.size();
  // Knots by averaging (The NURBS Book eq. 9.8).
  std::vector<double> V(static_cast<std::size_t>(q + 1), 0.0);
  for (std::size_t j = 1; j + static_cast<std::size_t>(q) < K; ++j) {
    double s = 0;
    for (std::size_t i = j; i < j + static_cast<std::size_t>(q); ++i)
      s += vparams[i];
    V.push_back(s / q);
  }
  V.insert(V.end(), static_cast<std::size_t>(q + 1), 1.0);
  const KnotVector kv(std::move(V), q);
  const std::size_t nu = secs[0].controlPointCount();
  std::vector<Vec4> cw(nu * K);
  std::vector<Vec4> col(K);
  for (std::size_t i = 0; i < nu; ++i) {
    for (std::size_t s = 0; s < K; ++s)
      col[s] = secs[s].homogeneous()[i];
    const auto X = detail::solveCollocation(kv, vparams, col, "sections");
    for (std::size_t s = 0; s < K; ++s) {
      if (!(X[s].w() > 0))
        throw InputError(
            "sections", "lofting these rational sections gives a non-positive weight; use sections with equal weights");
      cw[i * K + s] = X[s];
    }
  }
  return NurbsSurface(secs[0].knotVector(), kv, std::move(cw));
}

Brep assemble(std::vector<BrepFace> faces, double tol) {
  return Brep::fromFaces(std::move(faces), tol);
}

} // namespace

CurvePlane planeOfClosedCurve(const NurbsCurve& c, double tol, const char* item) {
  checkTol(tol);
  const double gap = (c.point(c.domainStart()) - c.point(c.domainEnd())).norm();
  if (gap > tol)
    throw InputError(item,
                     "the profile is not closed: its ends are " + num(gap) + " apart (tolerance " + num(tol) + ")");
  const auto ts = sampleParams(c);
  std::vector<Vec3> P;
  for (double t : ts)
    P.push_back(c.point(t));
  // Newell's method: normal and twice the area; area centroid of the polygon.
  Vec3 n = Vec3::Zero();
  for (std::size_t i = 0; i + 1 < P.size(); ++i)
    n += P[i].cross(P[i + 1]);
  const double twiceArea = n.norm();
  if (twiceArea <= 1e-12 * c.scale() * c.scale())
    throw InputError(item, "the closed profile encloses no area (it is degenerate or folds onto itself)");
  n /= twiceArea;
  const Vec3 o = P[0];
  Vec3 cen = Vec3::Zero();
  double a = 0;
  for (std::size_t i = 1; i + 2 < P.size(); ++i) {
    const double ai = (P[i] - o).cross(P[i + 1] - o).dot(n);
    cen += ai * (o + P[i] + P[i + 1]) / 3.0;
    a += ai;
  }
  cen /= a;
  double dev = 0, at = 0;
  for (std::size_t i = 0; i < P.size(); ++i) {
    const double d = std::abs((P[i] - cen).dot(n));
    if (d > dev) {
      dev = d;
      at = ts[i];
    }
  }
  if (dev > tol)
    throw InputError(item, "the profile is not planar: it leaves its best plane by " + num(dev) + " at u = " + num(at) +
                               " (tolerance " + num(tol) + ")");
  return {n, cen, 0.5 * a};
}

NurbsSurface makePlanarCap(const NurbsCurve& c, double tol, const char* item) {
  const CurvePlane pl = planeOfClosedCurve(c, tol, item);
  checkStarShaped(c, pl, item);
  const std::size_t nu = c.controlPointCount();
  std::vector<Vec4> cw(nu * 2);
  for (std::size_t i = 0; i < nu; ++i) {
    const double w = c.weight(i);
    cw[i * 2] = c.homogeneous()[i];
    cw[i * 2 + 1] << w * pl.centroid, w;
  }
  return NurbsSurface(c.knotVector(), KnotVector({0, 0, 1, 1}, 1), std::move(cw));
}

Brep extrude(const NurbsCurve& profile, const Vec3& direction, double distance, double taperDeg, double tol) {
  const CurvePlane pl = planeOfClosedCurve(profile, tol, "profile");
  const Vec3 dir = unitVector(direction, "direction");
  if (std::abs(dir.dot(pl.normal)) < 1e-6)
    throw InputError("direction", "the extrusion direction lies in the profile's plane");
  if (!(std::isfinite(distance) && distance > 0))
    throw InputError("distance", "extrusion distance must be a positive finite number");
  if (!(std::isfinite(taperDeg) && std::abs(taperDeg) < 89.0))
    throw InputError("taper", "taper must be a finite angle in (-89, 89) degrees");
  const Vec3 shift = distance * dir;
  NurbsCurve endCurve = profile.transformed(Eigen::Affine3d(Eigen::Translation3d(shift)));
  if (taperDeg != 0) {
    const double delta = distance * std::tan(rad(taperDeg)); // inward offset in the plane
    const std::size_t n = profile.controlPointCount();
    std::vector<Vec4> cw(n);
    if (profile.degree() == 1) {
      // Polygon: exact mitred offset of every vertex (closed: first == last).
      const auto P = profile.controlPoints();
      const auto edgeNormal = [&](std::size_t i) { // inward normal of edge i -> i+1
        return Vec3(pl.normal.cross(P[i + 1] - P[i]).normalized());
      };
      for (std::size_t i = 0; i < n; ++i) {
        const std::size_t prev = (i == 0) ? n - 2 : i - 1;
        const std::size_t next = (i == n - 1) ? 0 : i;
        const Vec3 n0 = edgeNormal(prev), n1 = edgeNormal(next);
        const double c = 1.0 + n0.dot(n1);
        if (c < 1e-6)
          throw InputError("taper", "the profile folds back on itself at a vertex; taper is undefined there");
        const Vec3 q = P[i] + delta * (n0 + n1) / c + shift;
        cw[i] << profile.weight(i) * q, profile.weight(i);
      }
    } else {
      // Smooth profile: collocate C(u) + delta·inward normal at the Greville
      // abscissae in the profile's own spline space with its weights kept
      // (exact for circles: the offset is in that space).
      const auto g = profile.knotVector().greville();
      std::vector<Vec4> vals(n);
      for (std::size_t i = 0; i < n; ++i) {
        Vec3 d[2];
        profile.derivatives(g[i], 1, d);
        const Vec3 inward = pl.normal.cross(d[1]).normalized();
        const Vec4 h = profile.homogeneousPoint(g[i]);
        vals[i] << h.w() * (d[0] + delta * inward + shift), h.w();
      }
      cw = detail::solveCollocation(profile.knotVector(), g, vals, "taper");
      for (std::size_t i = 0; i < n; ++i)
        cw[i].w() = profile.weight(i);
    }
    endCurve = NurbsCurve(profile.knotVector(), std::move(cw));
    // The offset must not turn the profile inside out: tangents keep their
    // direction everywhere (a sign change means the offset passed a centre
    // of curvature or the polygon's inradius).
    for (double t : sampleParams(profile, 16)) {
      Vec3 a[2], b[2];
      profile.derivatives(t, 1, a);
      endCurve.derivatives(t, 1, b);
      if (b[1].dot(a[1]) <= 0 && a[1].norm() > 0)
        throw InputError("taper", "the taper turns the end profile inside out at u = " + num(t) + " (offset " +
                                      num(delta) + " is too large for the profile)");
    }
    planeOfClosedCurve(endCurve, tol, "taper");
  }
  std::vector<BrepFace> faces;
  faces.push_back({makePlanarCap(profile, tol, "profile"), "start", false});
  faces.push_back({makePlanarCap(endCurve, tol, "taper"), "end", false});
  faces.push_back({makeRuledSurface(profile, endCurve), "lateral", false});
  return assemble(std::move(faces), tol);
}

namespace {

/// Checks a meridian (an open profile with both ends on the axis): every
/// sample lies in the plane through the axis and the profile's point
/// farthest from it, on one side of the axis.
void checkMeridian(const NurbsCurve& profile, const Vec3& axisPoint, const Vec3& a, double tol) {
  const auto offAxis = [&](const Vec3& p) {
    const Vec3 d = p - axisPoint;
    return Vec3(d - d.dot(a) * a);
  };
  const Vec3 e0 = profile.point(profile.domainStart()), e1 = profile.point(profile.domainEnd());
  for (const auto& [p, which] : {std::pair{e0, "first"}, std::pair{e1, "last"}})
    if (const double off = offAxis(p).norm(); off > tol)
      throw InputError("profile", std::string("the profile is open, and its ") + which + " point is " + num(off) +
                                      " from the axis: an open profile (a meridian) must start and end on the axis "
                                      "(tolerance " +
                                      num(tol) + "); otherwise close it");
  const auto ts = sampleParams(profile);
  Vec3 far = Vec3::Zero();
  for (double t : ts) {
    const Vec3 r = offAxis(profile.point(t));
    if (r.norm() > far.norm())
      far = r;
  }
  if (far.norm() <= tol)
    throw InputError("profile", "the meridian lies on the axis: its revolution encloses no volume");
  const Vec3 radial = far.normalized();
  const Vec3 n = a.cross(radial);
  for (double t : ts) {
    const Vec3 d = profile.point(t) - axisPoint;
    if (std::abs(d.dot(n)) > tol)
      throw InputError("axis", "the meridian leaves the plane through the axis by " + num(std::abs(d.dot(n))) +
                                   " at u = " + num(t) + " (tolerance " + num(tol) + ")");
    if (d.dot(radial) < -tol)
      throw InputError("profile", "the profile crosses the axis of revolution (at u = " + num(t) + ")");
  }
}

/// The planar region between a meridian and the axis: the ruled surface from
/// the meridian's projection onto the axis (an affine map, so exact on the
/// homogeneous control points) to the meridian. One-to-one when the meridian
/// advances along the axis monotonically, which is checked.
NurbsSurface meridianCap(const NurbsCurve& m, const Vec3& axisPoint, const Vec3& a) {
  std::vector<Vec4> cw(m.controlPointCount());
  for (std::size_t i = 0; i < cw.size(); ++i) {
    const Vec3 P = m.controlPoint(i);
    cw[i] << m.weight(i) * (axisPoint + (P - axisPoint).dot(a) * a), m.weight(i);
  }
  const NurbsCurve axisCurve(m.knotVector(), std::move(cw));
  const double dir = (m.point(m.domainEnd()) - m.point(m.domainStart())).dot(a);
  for (double t : sampleParams(m, 48)) {
    Vec3 d[2];
    m.derivatives(t, 1, d);
    if (d[1].dot(a) * (dir > 0 ? 1.0 : -1.0) < -1e-9 * d[1].norm()) // folds back along the axis
      throw InputError(
          "profile", "a partial revolution of a meridian needs a profile that advances along the axis without turning "
                     "back (it turns back at u = " +
                         num(t) + "); revolve it through 360 degrees or close the profile");
  }
  return makeRuledSurface(axisCurve, m);
}

} // namespace

Brep revolve(const NurbsCurve& profile, const Vec3& axisPoint, const Vec3& axisDirection, double angleDeg, double tol) {
  checkTol(tol);
  const Vec3 a = unitVector(axisDirection, "axis");
  if (!axisPoint.allFinite())
    throw InputError("axis", "axis point must be finite");
  if (!(std::isfinite(angleDeg) && angleDeg > 0 && angleDeg <= 360))
    throw InputError("angle", "revolution angle must be in (0, 360] degrees");
  const double theta = rad(angleDeg);
  const Eigen::Affine3d R =
      Eigen::Translation3d(axisPoint) * Eigen::AngleAxisd(theta, a) * Eigen::Translation3d(-axisPoint);
  std::vector<BrepFace> faces;
  if (!profile.isClosed(tol)) {
    checkMeridian(profile, axisPoint, a, tol);
    faces.push_back({makeRevolvedSurface(profile, axisPoint, a, theta), "lateral", false});
    if (angleDeg < 360) {
      faces.push_back({meridianCap(profile, axisPoint, a), "start", false});
      faces.push_back({meridianCap(profile.transformed(R), axisPoint, a), "end", false});
    }
    return assemble(std::move(faces), tol);
  }
  const CurvePlane pl = planeOfClosedCurve(profile, tol, "profile");
  if (std::abs(a.dot(pl.normal)) > 1e-6 || std::abs((axisPoint - pl.centroid).dot(pl.normal)) > tol)
    throw InputError("axis", "the axis must lie in the profile's plane");
  const Vec3 radial = pl.normal.cross(a);
  double lo = 0, hi = 0;
  for (double t : sampleParams(profile)) {
    const double s = (profile.point(t) - axisPoint).dot(radial);
    lo = std::min(lo, s);
    hi = std::max(hi, s);
  }
  if (lo < -tol && hi > tol)
    throw InputError("profile", "the profile crosses the axis of revolution");
  faces.push_back({makeRevolvedSurface(profile, axisPoint, a, theta), "lateral", false});
  if (angleDeg < 360) {
    faces.push_back({makePlanarCap(profile, tol, "profile"), "start", false});
    faces.push_back({makePlanarCap(profile.transformed(R), tol, "profile"), "end", false});
  }
  return assemble(std::move(faces), tol);
}

std::vector<Eigen::Matrix3d> rotationMinimisingFrames(const NurbsCurve& c, const std::vector<double>& ts) {
  std::vector<Eigen::Matrix3d> out;
  if (ts.empty())
    return out;
  const auto frameAt = [&](double t, Vec3& x, Vec3& tan) {
    Vec3 d[2];
    c.derivatives(t, 1, d);
    x = d[0];
    if (d[1].norm() == 0)
      throw InputError("path", "the path has a zero tangent at u = " + num(t));
    tan = d[1].normalized();
  };
  Vec3 x, t;
  frameAt(ts[0], x, t);
  Vec3 r = anyPerpendicular(t);
  const auto push = [&]() {
    Eigen::Matrix3d F;
    F.col(0) = t;
    F.col(1) = r;
    F.col(2) = t.cross(r);
    out.push_back(F);
  };
  push();
  constexpr int kSub = 32; // double-reflection steps between requested parameters
  for (std::size_t k = 1; k < ts.size(); ++k) {
    for (int s = 1; s <= kSub; ++s) {
      const double tn = ts[k - 1] + (ts[k] - ts[k - 1]) * s / kSub;
      Vec3 x1, t1;
      frameAt(tn, x1, t1);
      const Vec3 v1 = x1 - x;
      const double c1 = v1.dot(v1);
      Vec3 rL = r, tL = t;
      if (c1 > 0) {
        rL = r - (2.0 / c1) * v1.dot(r) * v1;
        tL = t - (2.0 / c1) * v1.dot(t) * v1;
      }
      const Vec3 v2 = t1 - tL;
      const double c2 = v2.dot(v2);
      r = c2 > 0 ? Vec3(rL - (2.0 / c2) * v2.dot(rL) * v2) : rL;
      r = (r - r.dot(t1) * t1).normalized();
      x = x1;
      t = t1;
    }
    push();
  }
  return out;
}

Brep sweep(const NurbsCurve& profile, const NurbsCurve& path, double twistDeg, double tol) {
  planeOfClosedCurve(profile, tol, "profile");
  checkTol(tol);
  if (path.isClosed(tol))
    throw InputError("path", "sweeping along a closed path is not supported; use an open path");
  if (!std::isfinite(twistDeg))
    throw InputError("twist", "twist must be a finite angle");
  const int spans = static_cast<int>(path.knotVector().distinctInDomain().size()) - 1;
  const int K = std::clamp(4 * spans * path.degree() + 1, 9, 97);
  std::vector<double> ts(static_cast<std::size_t>(K));
  for (int s = 0; s < K; ++s)
    ts[static_cast<std::size_t>(s)] = path.domainStart() + (path.domainEnd() - path.domainStart()) * s / (K - 1);
  const auto F = rotationMinimisingFrames(path, ts);
  const double total = path.arcLength();
  std::vector<double> frac(static_cast<std::size_t>(K), 0.0);
  for (int s = 1; s < K; ++s)
    frac[static_cast<std::size_t>(s)] = path.arcLength(path.domainStart(), ts[static_cast<std::size_t>(s)]) / total;
  frac.back() = 1.0;
  const Vec3 x0 = path.point(ts[0]);
  std::vector<NurbsCurve> secs;
  for (int s = 0; s < K; ++s) {
    const auto S = static_cast<std::size_t>(s);
    const Eigen::Matrix3d twist = Eigen::AngleAxisd(rad(twistDeg) * frac[S], Vec3::UnitX()).toRotationMatrix();
    Eigen::Affine3d M = Eigen::Affine3d::Identity();
    M.linear() = F[S] * twist * F[0].transpose();
    M.translation() = path.point(ts[S]) - M.linear() * x0;
    secs.push_back(profile.transformed(M));
  }
  std::vector<BrepFace> faces;
  faces.push_back({makePlanarCap(secs.front(), tol, "profile"), "start", false});
  faces.push_back({makePlanarCap(secs.back(), tol, "profile"), "end", false});
  faces.push_back({loftSurface(secs, frac, 3), "lateral", false});
  return assemble(std::move(faces), tol);
}

Brep skin(const std::vector<NurbsCurve>& sections, int degree, double tol) {
  if (sections.size() < 2)
    throw InputError("sections", "a loft needs at least 2 sections (got " + std::to_string(sections.size()) + ")");
  if (degree < 1 || degree > 5)
    throw InputError("degree", "loft degree must be 1 to 5");
  for (std::size_t i = 0; i < sections.size(); ++i) {
    const std::string item = "sections[" + std::to_string(i) + "]";
    planeOfClosedCurve(sections[i], tol, item.c_str());
  }
  const auto secs = makeCompatible(sections);
  const std::size_t K = secs.size();
  // Section parameters: chord lengths between corresponding control points,
  // averaged over the columns (The NURBS Book §10.3).
  std::vector<double> v(K, 0.0);
  const std::size_t nu = secs[0].controlPointCount();
  for (std::size_t i = 0; i < nu; ++i) {
    std::vector<double> d(K, 0.0);
    for (std::size_t s = 1; s < K; ++s)
      d[s] = d[s - 1] + (secs[s].controlPoint(i) - secs[s - 1].controlPoint(i)).norm();
    if (d.back() <= 0)
      throw InputError("sections", "two consecutive sections coincide");
    for (std::size_t s = 0; s < K; ++s)
      v[s] += d[s] / d.back() / static_cast<double>(nu);
  }
  v.front() = 0.0;
  v.back() = 1.0;
  for (std::size_t s = 1; s < K; ++s)
    if (!(v[s] > v[s - 1]))
      throw InputError("sections[" + std::to_string(s) + "]", "section coincides with the previous one");
  const int q = std::min(degree, static_cast<int>(K) - 1);
  std::vector<BrepFace> faces;
  faces.push_back({makePlanarCap(secs.front(), tol, "sections[0]"), "first", false});
  faces.push_back(
      {makePlanarCap(secs.back(), tol, ("sections[" + std::to_string(K - 1) + "]").c_str()), "last", false});
  faces.push_back({loftSurface(secs, v, q), "lateral", false});
  return assemble(std::move(faces), tol);
}

Brep ruledSolid(const NurbsCurve& c0, const NurbsCurve& c1, double tol) {
  return skin({c0, c1}, 1, tol);
}

NurbsSurface coonsPatch(const NurbsCurve& c0in, const NurbsCurve& c1in, const NurbsCurve& d0in, const NurbsCurve& d1in,
                        double tol) {
  checkTol(tol);
  const NurbsCurve* in[4] = {&c0in, &c1in, &d0in, &d1in};
  const char* names[4] = {"c0", "c1", "d0", "d1"};
  for (int i = 0; i < 4; ++i)
    if (in[i]->isRational())
      throw InputError(names[i], "Coons patches need non-rational boundary curves");
  const auto cs = makeCompatible({c0in, c1in});
  const auto ds = makeCompatible({d0in, d1in});
  const Vec3 P00 = cs[0].point(0), P10 = cs[0].point(1), P01 = cs[1].point(0), P11 = cs[1].point(1);
  const auto corner = [&](const Vec3& a, const Vec3& b, const char* what) {
    if ((a - b).norm() > tol)
      throw InputError("corners", std::string("boundary curves do not meet at corner ") + what + " (gap " +
                                      num((a - b).norm()) + ")");
  };
  corner(P00, ds[0].point(0), "(0,0)");
  corner(P10, ds[1].point(0), "(1,0)");
  corner(P01, ds[0].point(1), "(0,1)");
  corner(P11, ds[1].point(1), "(1,1)");
  // Every term lives in the tensor space of the c-knots (u) and d-knots (v):
  // linear functions are represented exactly with Greville coefficients.
  const auto gu = cs[0].knotVector().greville(), gv = ds[0].knotVector().greville();
  const std::size_t nu = gu.size(), nv = gv.size();
  std::vector<Vec4> cw(nu * nv);
  for (std::size_t i = 0; i < nu; ++i)
    for (std::size_t j = 0; j < nv; ++j) {
      const double s = gu[i], t = gv[j];
      const Vec3 r1 = (1 - t) * cs[0].controlPoint(i) + t * cs[1].controlPoint(i);
      const Vec3 r2 = (1 - s) * ds[0].controlPoint(j) + s * ds[1].controlPoint(j);
      const Vec3 b = (1 - s) * (1 - t) * P00 + s * (1 - t) * P10 + (1 - s) * t * P01 + s * t * P11;
      cw[i * nv + j] << r1 + r2 - b, 1.0;
    }
  return NurbsSurface(cs[0].knotVector(), ds[0].knotVector(), std::move(cw));
}

Brep makeBox(const Vec3& size, double tol) {
  if (!size.allFinite() || !(size.minCoeff() > 0))
    throw InputError("size", "box dimensions must be positive");
  const NurbsCurve rect(
      1, {0, 0, 0.25, 0.5, 0.75, 1, 1},
      {Vec3(0, 0, 0), Vec3(size.x(), 0, 0), Vec3(size.x(), size.y(), 0), Vec3(0, size.y(), 0), Vec3(0, 0, 0)});
  return extrude(rect, Vec3::UnitZ(), size.z(), 0.0, tol);
}

Brep makeCylinder(double radius, double height, double tol) {
  return extrude(makeCircle(Vec3::Zero(), Vec3::UnitZ(), radius), Vec3::UnitZ(), height, 0.0, tol);
}

Brep makeCone(double r0, double r1, double h, double tol) {
  // Lateral quadric plus planar caps (no degenerate strip on the axis).
  const NurbsSurface lateral = makeConeSurface(Vec3::Zero(), Vec3::UnitZ(), r0, r1, h);
  std::vector<BrepFace> faces{
      {makePlanarCap(makeCircle(Vec3::Zero(), Vec3::UnitZ(), r0), tol, "base_radius"), "start", false}};
  if (r1 > 0)
    faces.push_back({makePlanarCap(makeCircle(Vec3(0, 0, h), Vec3::UnitZ(), r1), tol, "top_radius"), "end", false});
  faces.push_back({lateral, "lateral", false});
  return Brep::fromFaces(std::move(faces), tol);
}

Brep makeSphere(double radius, double tol) {
  return Brep::fromFaces({{makeSphereSurface(Vec3::Zero(), radius), "lateral", false}}, tol);
}

Brep makeTorus(double R, double r, double tol) {
  return Brep::fromFaces({{makeTorusSurface(Vec3::Zero(), Vec3::UnitZ(), R, r), "lateral", false}}, tol);
}

} // namespace semform::nurbs
