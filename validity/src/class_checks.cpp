// A feature against its own class: dimension and algebraic constraints, model constraints, curvature, continuity and
// self-intersection on the exact NURBS (DESIGN.md §1 steps 3 and 5).

#include "check_run.h"

#include <numbers>

namespace semform::validity::detail {

void Run::parameterChecks(std::size_t i, std::vector<Violation>& out) const {
  std::vector<double> values;
  for (const auto& [n, v] : feat(i).parameters)
    values.push_back(v);
  out = parameterViolations(*cls_[i], feat(i).id, values);
}

void Run::modelConstraintChecks(std::vector<Violation>& out) const {
  for (const auto& mc : doc_.modelConstraints) {
    if (mc.kind != ModelConstraint::Kind::Relation)
      continue; // distance constraints are met by solving (or fail there)
    const auto r = model_.evaluateRelation(mc);
    if (r.holds)
      continue;
    out.push_back(modelConstraintViolation(doc_, mc, r.lhs, r.rhs));
  }
}

void Run::geometryChecks(std::size_t i, std::vector<Violation>& out) const {
  const ValiditySpec& val = cls_[i]->validity;
  for (const auto& [role, lim] : val.curvature)
    curvatureCheck(i, role, lim, out);
  for (const auto& [key, required] : val.continuity)
    continuityCheck(i, key, required, out);
}

void Run::curvatureCheck(std::size_t i, const std::string& role, const CurvatureLimit& lim,
                         std::vector<Violation>& out) const {
  const SolvedFeature& f = feat(i);
  const double maxK = lim.max.value_or(std::numeric_limits<double>::infinity());
  const double minK = lim.min.value_or(-1); // the reader refuses a negative minimum: -1 stands for none
  double worstHi = -1, worstLo = std::numeric_limits<double>::infinity();
  Vec3 atHi = Vec3::Zero(), atLo = Vec3::Zero();
  for (const auto& bf : f.brep.faces()) {
    if (bf.role != role)
      continue;
    const auto& s = bf.surface;
    const auto kAt = [&](double u, double v) {
      const auto k = s.curvature(u, v);
      return std::max(std::abs(k.k1), std::abs(k.k2));
    };
    // A grid over the face, then two zooms around the worst point.
    const auto scan = [&](double u0, double u1, double v0, double v1, int n, bool hi, double& worst, Vec3& at,
                          double& bu, double& bv) {
      for (int a = 0; a <= n; ++a)
        for (int b = 0; b <= n; ++b) {
          const double u = u0 + (u1 - u0) * a / n, v = v0 + (v1 - v0) * b / n;
          const double k = kAt(u, v);
          if (!std::isfinite(k))
            continue;
          if (hi ? k > worst : k < worst) {
            worst = k;
            at = s.point(u, v);
            bu = u, bv = v;
          }
        }
    };
    for (bool hi : {true, false}) {
      if (hi && !std::isfinite(maxK))
        continue;
      if (!hi && minK < 0)
        continue;
      double& worst = hi ? worstHi : worstLo;
      Vec3& at = hi ? atHi : atLo;
      double bu = s.uStart(), bv = s.vStart();
      double du = s.uEnd() - s.uStart(), dv = s.vEnd() - s.vStart();
      scan(s.uStart(), s.uEnd(), s.vStart(), s.vEnd(), 32, hi, worst, at, bu, bv);
      for (int zoom = 0; zoom < 3; ++zoom) {
        du /= 16, dv /= 16;
        const double cu = bu, cv = bv;
        scan(std::max(s.uStart(), cu - du), std::min(s.uEnd(), cu + du), std::max(s.vStart(), cv - dv),
             std::min(s.vEnd(), cv + dv), 8, hi, worst, at, bu, bv);
      }
    }
  }
  const auto report = [&](bool hi, double worst, const Vec3& at, double limit) {
    Violation v = base(i, ViolationKind::Curvature, Stage::Geometry,
                       Verdict::exact("curvature " + fmt(worst) + " at " + fmtPoint(at))); // on the NURBS
    v.faces = {role};
    v.location = at;
    v.message = f.id + " (" + f.className + "): face " + role + (hi ? " curves too sharply: " : " is too flat: ") +
                fmt(worst) + " /" + doc_.units + " at " + fmtPoint(at) + (hi ? ", above" : ", below") + " its limit " +
                fmt(limit) + " (radius " + fmt(worst > 0 ? 1 / worst : INFINITY) + ")";
    out.push_back(std::move(v));
  };
  if (worstHi > maxK * (1 + 1e-9))
    report(true, worstHi, atHi, maxK);
  if (minK >= 0 && std::isfinite(worstLo) && worstLo < minK * (1 - 1e-9))
    report(false, worstLo, atLo, minK);
}

nurbs::ContinuityTolerances Run::continuityTolerances() const {
  nurbs::ContinuityTolerances t;
  t.position = tol_;
  t.angle = o_.tolerances.continuityAngle;
  t.curvature = o_.tolerances.continuityCurvature;
  return t;
}

void Run::continuityCheck(std::size_t i, const std::string& key, int required, std::vector<Violation>& out) const {
  const SolvedFeature& f = feat(i);
  const auto bar = key.find('|');
  const std::string a = key.substr(0, bar), b = bar == std::string::npos ? a : key.substr(bar + 1);
  const auto tol = continuityTolerances();
  int worst = 3;
  Vec3 at = Vec3::Zero();
  std::string what;
  const auto consider = [&](const nurbs::ContinuityReport& r, const std::string& where) {
    const int got = static_cast<int>(r.achieved);
    if (got >= required || got >= worst)
      return;
    worst = got;
    at = got < 0 ? r.gapPoint : got == 0 ? r.anglePoint : r.curvaturePoint;
    what = where + ": gap " + fmt(r.maxGap) + ", normal angle " + fmt(r.maxAngle * 180 / std::numbers::pi) +
           "°, curvature jump " + fmt(r.maxCurvatureDiff);
  };
  // Between faces (and between B-rep faces of one class face).
  for (const auto& e : f.brep.edges()) {
    const auto& r0 = f.brep.faces()[static_cast<std::size_t>(e.face0)].role;
    const auto& r1 = f.brep.faces()[static_cast<std::size_t>(e.face1)].role;
    if ((r0 == a && r1 == b) || (r0 == b && r1 == a))
      consider(nurbs::edgeContinuity(f.brep, e, 33, tol), "along the edge " + r0 + "|" + r1);
  }
  // Within a face: across interior knots and closed seams, on iso-curves.
  if (bar == std::string::npos)
    for (const auto& bf : f.brep.faces()) {
      if (bf.role != a)
        continue;
      const auto& s = bf.surface;
      for (int dir = 0; dir < 2; ++dir) {
        const auto& kv = dir == 0 ? s.knotsU() : s.knotsV();
        const int p = dir == 0 ? s.degreeU() : s.degreeV();
        auto knots = kv.distinctInDomain();
        for (int j = 0; j <= 8; ++j) {
          const double t = dir == 0 ? s.vStart() + (s.vEnd() - s.vStart()) * j / 8.0
                                    : s.uStart() + (s.uEnd() - s.uStart()) * j / 8.0;
          const nurbs::NurbsCurve iso = dir == 0 ? s.isoCurveAtV(t) : s.isoCurveAtU(t);
          if (iso.isClosed(tol.position))
            consider(nurbs::curveKnotContinuity(iso, knots.front(), tol), "across the seam of " + a);
          for (std::size_t k = 1; k + 1 < knots.size(); ++k)
            if (p - kv.multiplicity(knots[k]) < required)
              consider(nurbs::curveKnotContinuity(iso, knots[k], tol), "across a knot line of " + a);
        }
      }
    }
  if (worst == 3)
    return;
  Violation v = base(i, ViolationKind::Continuity, Stage::Geometry, Verdict::exact(what)); // on the NURBS
  v.faces = bar == std::string::npos ? std::vector<std::string>{a} : std::vector<std::string>{a, b};
  v.location = at;
  v.message = f.id + " (" + f.className + "): " + (bar == std::string::npos ? "face " + a : "faces " + a + "|" + b) +
              " must join with G" + std::to_string(required) + " continuity but reach only " +
              (worst < 0 ? std::string("a gap") : "G" + std::to_string(worst)) + " near " + fmtPoint(at) + " (" + what +
              ")";
  out.push_back(std::move(v));
}

void Run::selfIntersection(std::size_t i, std::vector<Violation>& out) const {
  if (!exact_[i])
    return;
  Vec3 at = Vec3::Zero();
  if (!exact_[i]->selfIntersects(&at))
    return;
  Violation v = base(i, ViolationKind::SelfIntersection, Stage::Geometry,
                     Verdict::exact("exact: intersecting triangles of the certified tessellation (error bound " +
                                    fmt(exact_[i]->errorBound()) + ")"));
  v.location = at;
  v.bbox = bounds_[i];
  v.message = sf(i) + ": its shape intersects itself near " + fmtPoint(at);
  out.push_back(std::move(v));
}

} // namespace semform::validity::detail
