// The checks of DESIGN.md §1 steps 3–9: parameters and constraints,
// geometric properties on the exact NURBS, sampling and the cellular model,
// boundary constraints and the nine interactions (voxel candidates, then
// exact confirmation).

#include "checker_internal.h"
#include "semform/nurbs/continuity.h"
#include "semform/nurbs/progress.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>
#include <numeric>
#include <set>
#include <sstream>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace semform::validity {

namespace {

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}
std::string fmtPoint(const Vec3& p) {
  return "(" + fmt(p.x()) + ", " + fmt(p.y()) + ", " + fmt(p.z()) + ")";
}

bool inBox(const nurbs::Box3& b, const Vec3& p, double grow = 0) {
  return !b.empty() && (p.array() >= b.lo.array() - grow).all() && (p.array() <= b.hi.array() + grow).all();
}
bool boxesMeet(const nurbs::Box3& a, const nurbs::Box3& b, double grow = 0) {
  return !a.empty() && !b.empty() && (a.lo.array() <= b.hi.array() + grow).all() &&
         (b.lo.array() <= a.hi.array() + grow).all();
}

/// A point on a feature face with its outward normal.
/// A point of a face with its outward normal and, when measured, the area
/// of the parameter cell it stands for (|Su x Sv| du dv, the midpoint rule)
/// and that cell's box (its corners): boundary fractions are fractions of
/// area and boxes cover the region, not only the sample points.
struct Sample {
  Vec3 p, n;
  double area = 0;
  nurbs::Box3 region;
};

/// n x n samples at the parameter cells' centres; `measured` adds the
/// areas and regions (only boundary status needs them).
std::vector<Sample> faceSamples(const nurbs::BrepFace& bf, int n, bool measured = false) {
  std::vector<Sample> out;
  const auto& s = bf.surface;
  const double du = (s.uEnd() - s.uStart()) / n, dv = (s.vEnd() - s.vStart()) / n;
  // The grid's corners, shared by neighbouring cells.
  std::vector<double> us, vs;
  std::vector<Vec3> corner;
  if (measured) {
    for (int k = 0; k <= n; ++k) {
      us.push_back(k == n ? s.uEnd() : s.uStart() + k * du);
      vs.push_back(k == n ? s.vEnd() : s.vStart() + k * dv);
    }
    corner.resize(us.size() * vs.size());
    s.evaluateGrid(us, vs, corner.data());
  }
  const auto at = [&](int i, int j) {
    return corner[static_cast<std::size_t>(i) * vs.size() + static_cast<std::size_t>(j)];
  };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double u = s.uStart() + (i + 0.5) / n * (s.uEnd() - s.uStart());
      const double v = s.vStart() + (j + 0.5) / n * (s.vEnd() - s.vStart());
      const Vec3 nn = bf.outwardNormal(u, v);
      if (!nn.allFinite() || nn.squaredNorm() < 0.25)
        continue; // a degenerate point (pole, collapsed side)
      // The point as S(u, v) itself (not the derivatives' d[0], which differs in the last bits).
      Sample smp{s.point(u, v), nn, 0, {}};
      if (measured) {
        Vec3 d[4];
        s.derivatives(u, v, 1, d);
        smp.area = d[2].cross(d[1]).norm() * du * dv; // d[1] = Sv, d[2] = Su
        for (const auto& [a, b] : {std::pair{i, j}, std::pair{i + 1, j}, std::pair{i, j + 1}, std::pair{i + 1, j + 1}})
          smp.region.extend(at(a, b));
      }
      out.push_back(smp);
    }
  return out;
}

/// How much of a face (all B-rep faces of one class face) lies on the model boundary.
struct RoleStatus {
  int on = 0, off = 0;
  double onArea = 0, offArea = 0; ///< the samples' areas: fractions are of area
  /// Percentage of the face's area on the boundary.
  double onPercent() const { return onArea + offArea > 0 ? 100.0 * onArea / (onArea + offArea) : 0.0; }
  int decidedExactly = 0;
  nurbs::Box3 onBox, offBox;
  std::vector<Vec3> onPoints, offPoints; // a few, for cells and messages
};

bool boundaryHolds(const std::string& kind, const RoleStatus& s) {
  if (s.on + s.off == 0)
    return true; // nothing to judge (a fully degenerate face)
  if (kind == "on_boundary")
    return s.off == 0;
  if (kind == "partly_on_boundary")
    return s.on > 0;
  if (kind == "not_on_boundary")
    return s.on == 0;
  return s.off > 0; // partly_not_on_boundary
}

std::string boundaryWords(const std::string& kind) {
  if (kind == "on_boundary")
    return "must lie entirely on the model boundary";
  if (kind == "partly_on_boundary")
    return "must lie at least partly on the model boundary";
  if (kind == "not_on_boundary")
    return "must not lie on the model boundary";
  return "must lie at least partly off the model boundary";
}

/// One check run over a solved model.
class Run {
public:
  Run(Checker::Impl& impl, const FeatureModel& model, std::vector<std::size_t> scope)
      : impl_(impl), o_(impl.options), model_(model), doc_(model.document()), scope_(std::move(scope)) {
    const auto& fs = model_.features();
    for (const auto& f : fs) {
      const FeatureClass* c = doc_.findClass(f.className);
      cls_.push_back(c);
      additive_.push_back(c->nature == Nature::Additive);
      nurbs::Box3 b = f.brep.controlBounds();
      bounds_.push_back(b);
    }
    h_ = o_.voxelSize > 0 ? o_.voxelSize : doc_.sampling.voxelSize;
    tol_ = doc_.sampling.effectiveTolerance();
    eps_ = o_.tolerances.probeOffsetOfTolerance * tol_;
    near_.resize(fs.size());
    tbb::parallel_for(std::size_t{0}, fs.size(), [&](std::size_t i) {
      for (std::size_t g = 0; g < fs.size(); ++g)
        if (boxesMeet(bounds_[i], bounds_[g], o_.tolerances.neighbourVoxels * h_))
          near_[i].push_back(g);
    });
  }

  Report run() {
    std::vector<std::vector<Violation>> per(scope_.size());
    tbb::parallel_for(std::size_t{0}, scope_.size(), [&](std::size_t k) { parameterChecks(scope_[k], per[k]); });
    std::vector<Violation> modelLevel;
    modelConstraintChecks(modelLevel);
    std::vector<std::vector<Violation>> geo(scope_.size());
    {
      ProgressStage progress("checking curvature and continuity", scope_.size());
      tbb::parallel_for(std::size_t{0}, scope_.size(), [&](std::size_t k) {
        geometryChecks(scope_[k], geo[k]);
        progress.step();
      });
    }
    if (!o_.geometryOnly) {
      sampleAndBuildCells();
      groupCells();
    }
    prepareExact();
    {
      ProgressStage progress("checking self-intersection", scope_.size());
      tbb::parallel_for(std::size_t{0}, scope_.size(), [&](std::size_t k) {
        selfIntersection(scope_[k], geo[k]);
        progress.step();
      });
    }
    std::vector<std::vector<Violation>> inter(scope_.size());
    if (!o_.geometryOnly) {
      ProgressStage progress("checking interactions", scope_.size());
      tbb::parallel_for(std::size_t{0}, scope_.size(), [&](std::size_t k) {
        interactionChecks(scope_[k], inter[k]);
        progress.step();
      });
    }
    Report r;
    for (std::size_t k = 0; k < scope_.size(); ++k)
      r.violations.insert(r.violations.end(), per[k].begin(), per[k].end());
    r.violations.insert(r.violations.end(), modelLevel.begin(), modelLevel.end());
    for (std::size_t k = 0; k < scope_.size(); ++k) {
      r.violations.insert(r.violations.end(), geo[k].begin(), geo[k].end());
      r.violations.insert(r.violations.end(), inter[k].begin(), inter[k].end());
    }
    return r;
  }

private:
  const SolvedFeature& feat(std::size_t i) const { return model_.features()[i]; }

  Violation base(std::size_t i, const std::string& kind, const std::string& stage) const {
    Violation v;
    v.kind = kind;
    v.feature = feat(i).id;
    v.className = feat(i).className;
    v.stage = stage;
    return v;
  }

  // ---- step 3: dimension and algebraic constraints ----
  void parameterChecks(std::size_t i, std::vector<Violation>& out) const {
    std::vector<double> values;
    for (const auto& [n, v] : feat(i).parameters)
      values.push_back(v);
    out = parameterViolations(*cls_[i], feat(i).id, values);
  }

  void modelConstraintChecks(std::vector<Violation>& out) const {
    for (const auto& mc : doc_.modelConstraints) {
      if (mc.kind != ModelConstraint::Kind::Relation)
        continue; // distance constraints are met by solving (or fail there)
      const auto r = model_.evaluateRelation(mc);
      if (r.holds)
        continue;
      Violation v;
      v.kind = "model_constraint";
      v.stage = "model_constraint";
      v.constraints = {mc.id};
      v.message =
          "model constraint '" + mc.id + "' (" + mc.relationText + ") fails: " + fmt(r.lhs) + " against " + fmt(r.rhs);
      // The first feature it names.
      const auto dot = mc.relationText.find('.');
      if (dot != std::string::npos) {
        std::size_t s = dot;
        while (s > 0 && (std::isalnum(static_cast<unsigned char>(mc.relationText[s - 1])) ||
                         mc.relationText[s - 1] == '_' || mc.relationText[s - 1] == '-'))
          --s;
        v.feature = mc.relationText.substr(s, dot - s);
        if (const SolvedFeature* sf = model_.find(v.feature))
          v.className = sf->className;
      }
      out.push_back(std::move(v));
    }
  }

  // ---- step 5: geometric properties on the exact NURBS ----
  void geometryChecks(std::size_t i, std::vector<Violation>& out) const {
    const auto& val = cls_[i]->validity;
    if (val.is_object() && val.contains("curvature"))
      for (const auto& [role, lim] : val["curvature"].items())
        curvatureCheck(i, role, lim, out);
    if (val.is_object() && val.contains("continuity"))
      for (const auto& [key, order] : val["continuity"].items()) {
        const std::string want = order.get<std::string>();
        const int required = want == "G2" ? 2 : want == "G1" ? 1 : 0;
        continuityCheck(i, key, required, out);
      }
  }

  void curvatureCheck(std::size_t i, const std::string& role, const nlohmann::json& lim,
                      std::vector<Violation>& out) const {
    const SolvedFeature& f = feat(i);
    const double maxK = lim.contains("max") ? lim["max"].get<double>() : std::numeric_limits<double>::infinity();
    const double minK = lim.contains("min") ? lim["min"].get<double>() : -1;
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
      Violation v = base(i, "curvature", "geometry");
      v.faces = {role};
      v.location = at;
      v.evidence = "curvature " + fmt(worst) + " at " + fmtPoint(at);
      v.message = f.id + " (" + f.className + "): face " + role + (hi ? " curves too sharply: " : " is too flat: ") +
                  fmt(worst) + " /" + doc_.units + " at " + fmtPoint(at) + (hi ? ", above" : ", below") +
                  " its limit " + fmt(limit) + " (radius " + fmt(worst > 0 ? 1 / worst : INFINITY) + ")";
      out.push_back(std::move(v));
    };
    if (worstHi > maxK * (1 + 1e-9))
      report(true, worstHi, atHi, maxK);
    if (minK >= 0 && std::isfinite(worstLo) && worstLo < minK * (1 - 1e-9))
      report(false, worstLo, atLo, minK);
  }

  nurbs::ContinuityTolerances continuityTolerances() const {
    nurbs::ContinuityTolerances t;
    t.position = tol_;
    t.angle = o_.tolerances.continuityAngle;
    t.curvature = o_.tolerances.continuityCurvature;
    return t;
  }

  void continuityCheck(std::size_t i, const std::string& key, int required, std::vector<Violation>& out) const {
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
      what = where + ": gap " + fmt(r.maxGap) + ", normal angle " + fmt(r.maxAngle * 180 / M_PI) +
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
    Violation v = base(i, "continuity", "geometry");
    v.faces = bar == std::string::npos ? std::vector<std::string>{a} : std::vector<std::string>{a, b};
    v.location = at;
    v.evidence = what;
    v.message = f.id + " (" + f.className + "): " + (bar == std::string::npos ? "face " + a : "faces " + a + "|" + b) +
                " must join with G" + std::to_string(required) + " continuity but reach only " +
                (worst < 0 ? std::string("a gap") : "G" + std::to_string(worst)) + " near " + fmtPoint(at) + " (" +
                what + ")";
    out.push_back(std::move(v));
  }

  /// A B-rep whose faces cut through each other (on the certified
  /// tessellation, CGAL's exact predicates).
  void selfIntersection(std::size_t i, std::vector<Violation>& out) const {
    if (!exact_[i])
      return;
    Vec3 at = Vec3::Zero();
    if (!exact_[i]->selfIntersects(&at))
      return;
    Violation v = base(i, "self_intersection", "geometry");
    v.location = at;
    v.bbox = bounds_[i];
    v.evidence = "exact: intersecting triangles of the certified tessellation (error bound " +
                 fmt(exact_[i]->errorBound()) + ")";
    v.message = sf(i) + ": its shape intersects itself near " + fmtPoint(at);
    out.push_back(std::move(v));
  }

  // ---- steps 6–7: sampling and the cellular model ----
  void sampleAndBuildCells() {
    impl_.prepareCells(model_);
    inputs_ = impl_.inputs;
    cm_ = &*impl_.cells;
  }

  /// Exact solids of the features near the scope (cached).
  void prepareExact() {
    const auto& fs = model_.features();
    exact_.assign(fs.size(), nullptr);
    if (!o_.exact)
      return;
    nurbs::Box3 region;
    for (std::size_t i : scope_) {
      region.extend(bounds_[i].lo);
      region.extend(bounds_[i].hi);
    }
    std::vector<std::size_t> stale;
    const double tessTol = o_.tolerances.exactTessellationOfTolerance * tol_;
    for (std::size_t i = 0; i < fs.size(); ++i) {
      if (!boxesMeet(bounds_[i], region, o_.tolerances.neighbourVoxels * h_))
        continue;
      CachedFeature& c = impl_.cache[fs[i].id];
      if (!c.exact || c.exactTolerance != tessTol)
        stale.push_back(i);
    }
    std::vector<std::shared_ptr<const ExactSolid>> made(stale.size());
    tbb::parallel_for(std::size_t{0}, stale.size(),
                      [&](std::size_t k) { made[k] = std::make_shared<ExactSolid>(fs[stale[k]].brep, tessTol); });
    for (std::size_t k = 0; k < stale.size(); ++k) {
      CachedFeature& c = impl_.cache[fs[stale[k]].id];
      c.exact = made[k];
      c.exactTolerance = tessTol;
    }
    for (std::size_t i = 0; i < fs.size(); ++i)
      if (boxesMeet(bounds_[i], region, o_.tolerances.neighbourVoxels * h_))
        exact_[i] = impl_.cache[fs[i].id].exact.get();
  }

  // ---- material: from the cells, or exactly ----
  bool materialVoxel(const Vec3& q) const {
    const int c = cm_->cellAt(q);
    return c >= 0 && cm_->cells()[static_cast<std::size_t>(c)].material;
  }
  /// Material at q on the exact solids: the last feature (in precedence
  /// order) containing q decides; `skip` is left out.
  /// q lies near feature `f` (within its bounds grown by 3h), so only f's
  /// neighbours can contain it.
  bool materialExact(const Vec3& q, std::size_t f, std::size_t skip = SIZE_MAX) const {
    bool m = false;
    for (std::size_t g : near_[f]) // in precedence order
      if (g != skip && exact_[g] && inBox(bounds_[g], q, tol_) && exact_[g]->contains(q))
        m = additive_[g];
    return m;
  }
  /// Inside some additive feature (exactly): not outside the stock.
  bool insideAnyAdditive(const Vec3& q, std::size_t f) const {
    for (std::size_t g : near_[f])
      if (additive_[g] && exact_[g] && inBox(bounds_[g], q, tol_) && exact_[g]->contains(q))
        return true;
    return false;
  }
  /// Another feature's surface passes close to p: the voxels cannot be
  /// trusted there (DESIGN.md §4: margin within the voxel size). On the
  /// exact solids where they are made (every feature near the scope when
  /// checking exactly: no distance grid is built for the query), else on
  /// the level sets.
  bool nearOtherSurface(const Vec3& p, std::size_t f) const {
    const double margin = o_.tolerances.nearSurfaceVoxels * h_;
    for (std::size_t g : near_[f])
      if (g != f && inBox(bounds_[g], p, margin) &&
          (exact_[g] ? exact_[g]->near(p, margin) : std::abs(inputs_[g].levelSet.distance(p)) < margin))
        return true;
    return false;
  }

  std::map<std::string, RoleStatus> boundaryStatus(std::size_t f, bool allExact) const {
    std::map<std::string, RoleStatus> st;
    const SolvedFeature& sf = feat(f);
    const double delta = o_.tolerances.probeVoxels * h_;
    for (const auto& bf : sf.brep.faces()) {
      RoleStatus& rs = st[bf.role];
      for (const Sample& s : faceSamples(bf, o_.samplesPerFace, true)) {
        bool on;
        const bool exact = o_.exact && exact_[f] && (allExact || nearOtherSurface(s.p, f));
        if (exact)
          on = materialExact(s.p + eps_ * s.n, f) != materialExact(s.p - eps_ * s.n, f);
        else
          on = materialVoxel(s.p + delta * s.n) != materialVoxel(s.p - delta * s.n);
        rs.decidedExactly += exact ? 1 : 0;
        (on ? rs.on : rs.off)++;
        (on ? rs.onArea : rs.offArea) += s.area;
        nurbs::Box3& box = on ? rs.onBox : rs.offBox;
        box.extend(s.region.lo);
        box.extend(s.region.hi);
        auto& pts = on ? rs.onPoints : rs.offPoints;
        if (pts.size() < 16)
          pts.push_back(s.p - delta * s.n);
      }
    }
    return st;
  }

  std::vector<int> cellsAt(const std::vector<Vec3>& pts) const {
    std::set<int> c;
    for (const auto& p : pts)
      if (const int id = cm_->cellAt(p); id >= 0)
        c.insert(id);
    return {c.begin(), c.end()};
  }

  bool forbids(std::size_t i, const std::string& kind) const {
    const auto& v = cls_[i]->validity;
    if (!v.is_object() || !v.contains("forbid"))
      return false;
    for (const auto& k : v["forbid"])
      if (k.get<std::string>() == kind)
        return true;
    return false;
  }

  /// Classes of the same nature and construction whose boundary
  /// constraints the feature's imprint satisfies (faces matched through
  /// their generic faces).
  std::vector<std::string> matchingClasses(std::size_t i, const std::map<std::string, RoleStatus>& st) const {
    const FeatureClass& own = *cls_[i];
    std::map<std::string, const RoleStatus*> byGeneric;
    for (const auto& [cf, g] : own.faces)
      if (auto it = st.find(cf); it != st.end())
        byGeneric[g] = &it->second;
    std::vector<std::string> out;
    for (const auto& [name, c] : doc_.classes) {
      if (name == own.name || c->nature != own.nature || c->shape.kind != own.shape.kind)
        continue;
      const auto& v = c->validity;
      if (!v.is_object() || !v.contains("boundary"))
        continue;
      // As specific as the feature's own class: it constrains (at least)
      // every generic face the own class constrains.
      const auto genericOf = [](const FeatureClass& k, const std::string& face) {
        for (const auto& [cf, gg] : k.faces)
          if (cf == face)
            return gg;
        return std::string();
      };
      bool covers = true;
      if (own.validity.is_object() && own.validity.contains("boundary"))
        for (const auto& [face, kind] : own.validity["boundary"].items()) {
          const std::string g = genericOf(own, face);
          bool found = false;
          for (const auto& [f2, k2] : v["boundary"].items())
            found = found || genericOf(*c, f2) == g;
          covers = covers && found;
        }
      if (!covers)
        continue;
      bool all = true, any = false;
      for (const auto& [face, kind] : v["boundary"].items()) {
        const std::string g = genericOf(*c, face);
        auto it = byGeneric.find(g);
        if (it == byGeneric.end()) {
          all = false;
          break;
        }
        any = true;
        all = all && boundaryHolds(kind.get<std::string>(), *it->second);
      }
      if (all && any)
        out.push_back(name);
    }
    return out;
  }

  // ---- steps 8–9: boundary constraints and interactions ----
  void interactionChecks(std::size_t i, std::vector<Violation>& out) const {
    const FeatureClass& c = *cls_[i];
    const SolvedFeature& sf = feat(i);
    const auto& val = c.validity;
    const std::string stage = "interaction";
    auto st = boundaryStatus(i, false);
    // Boundary constraints, read against the voxel (or near-surface exact) status.
    struct Broken {
      std::string face, kind;
    };
    const auto brokenOf = [&](const std::map<std::string, RoleStatus>& s) {
      std::vector<Broken> b;
      if (val.is_object() && val.contains("boundary"))
        for (const auto& [face, kind] : val["boundary"].items())
          if (auto it = s.find(face); it != s.end() && !boundaryHolds(kind.get<std::string>(), it->second))
            b.push_back({face, kind.get<std::string>()});
      return b;
    };
    const auto absorbedOf = [&](const std::map<std::string, RoleStatus>& s) {
      int on = 0, total = 0;
      for (const auto& [r, rs] : s)
        on += rs.on, total += rs.on + rs.off;
      return total > 0 && on == 0;
    };
    auto broken = brokenOf(st);
    bool absorbed = absorbedOf(st);
    std::string voxelEvidence;
    if ((!broken.empty() || (absorbed && forbids(i, "absorption"))) && o_.exact && exact_[i]) {
      // Candidates: decide every sample of this feature on the exact solids.
      std::ostringstream ev;
      ev << "voxels:";
      for (const auto& [r, rs] : st)
        ev << " " << r << " " << rs.on << "/" << rs.on + rs.off << " on the boundary;";
      voxelEvidence = ev.str();
      st = boundaryStatus(i, true);
      broken = brokenOf(st);
      absorbed = absorbedOf(st);
    }
    const std::string confirmed = o_.exact && exact_[i] ? "exact" : "voxel";
    const auto evidenceOf = [&](const std::vector<std::string>& faces) {
      std::ostringstream ev;
      for (const auto& r : faces)
        if (auto it = st.find(r); it != st.end())
          ev << r << ": " << it->second.on << " of " << it->second.on + it->second.off
             << " samples on the model boundary (" << it->second.decidedExactly << " decided exactly); ";
      std::string s = ev.str();
      if (!voxelEvidence.empty())
        s += voxelEvidence;
      return s;
    };
    const auto where = [&](const std::vector<std::string>& faces, bool onSide) {
      nurbs::Box3 b;
      std::vector<Vec3> pts;
      for (const auto& r : faces)
        if (auto it = st.find(r); it != st.end()) {
          const auto& bx = onSide ? it->second.onBox : it->second.offBox;
          if (!bx.empty()) {
            b.extend(bx.lo);
            b.extend(bx.hi);
          }
          const auto& p = onSide ? it->second.onPoints : it->second.offPoints;
          pts.insert(pts.end(), p.begin(), p.end());
        }
      return std::make_pair(b, pts);
    };
    if (absorbed && forbids(i, "absorption")) {
      Violation v = base(i, "absorption", stage);
      v.confirmed = confirmed;
      std::vector<std::string> all;
      for (const auto& [k, x] : st)
        all.push_back(k);
      v.evidence = evidenceOf(all);
      v.bbox = bounds_[i];
      v.message = sf.id + " (" + c.name +
                  ") no longer contributes to the model's shape: none of its faces lies on "
                  "the model boundary";
      v.hints.push_back({"remove_feature", sf.id, "", std::nullopt, "", {}});
      out.push_back(std::move(v));
    } else if (!broken.empty()) {
      const auto matches = matchingClasses(i, st);
      std::vector<Hint> replace;
      for (const auto& m : matches)
        replace.push_back({"replace_class", sf.id, "", std::nullopt, m, {}});
      std::vector<std::string> faces;
      for (const auto& b : broken)
        faces.push_back(b.face);
      if (!matches.empty() && forbids(i, "transmutation")) {
        Violation v = base(i, "transmutation", stage);
        v.faces = faces;
        v.confirmed = confirmed;
        v.evidence = evidenceOf(faces);
        std::string what;
        for (const auto& b : broken) {
          const auto& rs = st.at(b.face);
          what += (what.empty() ? "" : "; ") + b.face + " " + boundaryWords(b.kind) + ", " + fmt(rs.onPercent()) +
                  " % of it is";
        }
        v.message = sf.id + " (" + c.name + ") now has the boundary of a " + matches[0] + ": " + what;
        v.hints = replace;
        const auto [b, pts] = where(faces, true);
        if (!b.empty())
          v.bbox = b;
        v.cells = cellsAt(pts);
        out.push_back(std::move(v));
      } else {
        for (const auto& b : broken) {
          const bool offKind = b.kind == "not_on_boundary" || b.kind == "partly_not_on_boundary";
          const bool clearance = c.nature == Nature::Subtractive && offKind && forbids(i, "boundary_clearance");
          Violation v = base(i, "boundary", "boundary");
          if (clearance)
            v.kind = "boundary_clearance", v.stage = stage;
          else if (forbids(i, "topologic"))
            v.kind = "topologic", v.stage = stage;
          v.faces = {b.face};
          v.confirmed = confirmed;
          v.evidence = evidenceOf({b.face});
          const auto [bx, pts] = where({b.face}, offKind);
          if (!bx.empty())
            v.bbox = bx;
          v.cells = cellsAt(pts);
          const auto& rs = st.at(b.face);
          v.message = sf.id + " (" + c.name + "): face " + b.face + " " + boundaryWords(b.kind) + ", but " +
                      fmt(rs.onPercent()) + " % of it lies on the model boundary" +
                      (bx.empty() ? "" : " (around " + fmtPoint(0.5 * (bx.lo + bx.hi)) + ")");
          v.hints = replace;
          if (absorbed)
            v.hints.push_back({"remove_feature", sf.id, "", std::nullopt, "", {}});
          out.push_back(std::move(v));
        }
      }
    }
    if (c.nature == Nature::Subtractive && forbids(i, "volume_clearance"))
      volumeClearance(i, out);
    if (c.nature == Nature::Subtractive && forbids(i, "closure"))
      closure(i, out);
    if (c.nature == Nature::Additive && forbids(i, "disconnection"))
      disconnection(i, out);
    if (forbids(i, "splitting"))
      splitting(i, out);
    if (forbids(i, "geometric"))
      geometric(i, out);
  }

  /// Points spread over a cell's voxels (voxel centres on a coarse lattice
  /// of its bounding box that fall in the cell).
  std::vector<Vec3> pointsInCell(int cell, int n = 6) const {
    const auto& cb = cm_->cells()[static_cast<std::size_t>(cell)].bounds;
    std::vector<Vec3> pts;
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b)
        for (int d = 0; d < n; ++d) {
          const Vec3 t((a + 0.5) / n, (b + 0.5) / n, (d + 0.5) / n);
          Vec3 p = cb.lo + t.cwiseProduct(cb.hi - cb.lo);
          p = ((p / h_).array().floor() + 0.5).matrix() * h_; // the voxel centre
          if (cm_->cellAt(p) == cell)
            pts.push_back(p);
        }
    return pts;
  }

  void volumeClearance(std::size_t i, std::vector<Violation>& out) const {
    const int fi = static_cast<int>(i);
    double vol = 0;
    std::vector<int> cells;
    std::set<std::string> fillers;
    for (const auto& cell : cm_->cells())
      if (cell.material && std::binary_search(cell.owners.begin(), cell.owners.end(), fi)) {
        vol += cell.volume;
        cells.push_back(cell.id);
        fillers.insert(feat(static_cast<std::size_t>(cell.owners.back())).id);
      }
    if (cells.empty()) {
      thinVolumeClearance(i, out);
      return;
    }
    nurbs::Box3 box;
    bool confirmed = !o_.exact || !exact_[i];
    for (int c : cells) {
      const auto& b = cm_->cells()[static_cast<std::size_t>(c)].bounds;
      box.extend(b.lo);
      box.extend(b.hi);
      if (!confirmed)
        for (const Vec3& p : pointsInCell(c))
          if (exact_[i]->contains(p) && materialExact(p, i)) {
            confirmed = true;
            break;
          }
    }
    if (!confirmed)
      return; // the voxels overlapped, the exact solids do not
    Violation v = base(i, "volume_clearance", "interaction");
    v.cells = cells;
    v.bbox = box;
    v.confirmed = o_.exact && exact_[i] ? "exact" : "voxel";
    std::string by;
    for (const auto& s : fillers)
      by += (by.empty() ? "" : ", ") + s;
    v.evidence = fmt(vol) + " " + doc_.units + "³ of material in " + std::to_string(cells.size()) + " cell(s)";
    v.message =
        sf(i) + ": part of its volume (" + fmt(vol) + " " + doc_.units + "³) is filled with material again by " + by;
    out.push_back(std::move(v));
  }
  /// Material inside the subtractive feature that no voxel centre sees (an
  /// overlap thinner than h): probed on the exact solids just inside the
  /// faces of the later additive features near it, and of the feature itself.
  void thinVolumeClearance(std::size_t i, std::vector<Violation>& out) const {
    if (!o_.exact || !exact_[i])
      return;
    nurbs::Box3 box;
    std::set<std::string> fillers;
    for (std::size_t g : near_[i]) {
      if (g <= i || !additive_[g] || !exact_[g] || !boxesMeet(bounds_[g], bounds_[i], tol_))
        continue;
      for (auto [x, y] : {std::pair{g, i}, std::pair{i, g}})
        for (const auto& bf : feat(x).brep.faces())
          for (const Sample& s : faceSamples(bf, o_.samplesPerFace)) {
            const Vec3 q = s.p - eps_ * s.n; // just inside x
            if (exact_[y]->contains(q) && materialExact(q, i)) {
              box.extend(q);
              fillers.insert(feat(g).id);
            }
          }
    }
    if (box.empty())
      return;
    Violation v = base(i, "volume_clearance", "interaction");
    v.bbox = box;
    v.confirmed = "exact";
    std::string by;
    for (const auto& f : fillers)
      by += (by.empty() ? "" : ", ") + f;
    v.evidence = "voxels: no material cell in it; exact: material inside it near " + fmtPoint(0.5 * (box.lo + box.hi));
    v.message = sf(i) + ": part of its volume is filled with material again by " + by +
                " (a layer thinner than the voxels, around " + fmtPoint(0.5 * (box.lo + box.hi)) + ")";
    out.push_back(std::move(v));
  }

  std::string sf(std::size_t i) const { return feat(i).id + " (" + feat(i).className + ")"; }

  /// Once per run: the connected groups of material cells (and which hold
  /// base material) and of non-material cells (and which touch unowned space).
  void groupCells() {
    voidGroup_ = cellGroups(false, &voidOpen_);
    std::vector<char> unused;
    materialGroup_ = cellGroups(true, &unused);
    baseGroup_.assign(unused.size(), 0);
    for (const auto& cell : cm_->cells())
      if (cell.material && cell.owners.front() == 0)
        baseGroup_[static_cast<std::size_t>(materialGroup_[static_cast<std::size_t>(cell.id)])] = 1;
  }

  /// Connected groups of cells of one kind (material or not), with whether
  /// a group touches unowned space.
  std::vector<int> cellGroups(bool material, std::vector<char>* open) const {
    const auto& cs = cm_->cells();
    std::vector<int> g(cs.size(), -1);
    int next = 0;
    for (std::size_t s = 0; s < cs.size(); ++s) {
      if (cs[s].material != material || g[s] >= 0)
        continue;
      std::vector<std::size_t> stack{s};
      g[s] = next;
      bool touches = false;
      while (!stack.empty()) {
        const std::size_t c = stack.back();
        stack.pop_back();
        touches = touches || cs[c].touchesOutside;
        for (int n : cs[c].neighbours) {
          const auto ni = static_cast<std::size_t>(n);
          if (cs[ni].material == material && g[ni] < 0) {
            g[ni] = next;
            stack.push_back(ni);
          }
        }
      }
      open->push_back(touches ? 1 : 0);
      ++next;
    }
    return g;
  }

  /// Subtractive features whose void reaches the outside, exactly: one of
  /// its faces has no material-bearing feature beyond it, or it overlaps or
  /// touches such a feature. Computed once per run, for all of them.
  bool voidOpenExactly(std::size_t f) const {
    std::call_once(openOnce_, [&] {
      const std::size_t n = exact_.size();
      std::vector<char> opens(n, 0);
      // Called from inside the interaction loop: isolated, so that a thread
      // waiting here cannot pick up another outer iteration and re-enter
      // this call_once (a deadlock oneTBB's work-isolation guide warns of).
      tbb::this_task_arena::isolate([&] {
        tbb::parallel_for(std::size_t{0}, n, [&](std::size_t g) {
          if (additive_[g] || !exact_[g])
            return;
          for (const auto& bf : feat(g).brep.faces())
            for (const Sample& s : faceSamples(bf, o_.samplesPerFace))
              if (!insideAnyAdditive(s.p + eps_ * s.n, g)) {
                opens[g] = 1;
                return;
              }
        });
      });
      const auto overlap = [&](std::size_t a, std::size_t b) {
        if (!boxesMeet(bounds_[a], bounds_[b], tol_))
          return false;
        for (auto [x, y] : {std::pair{a, b}, std::pair{b, a}})
          for (const auto& bf : feat(x).brep.faces())
            for (const Sample& s : faceSamples(bf, o_.samplesPerFace))
              if (exact_[y]->contains(s.p - eps_ * s.n) || exact_[y]->contains(s.p + eps_ * s.n))
                return true; // overlapping, or touching along a face
        return false;
      };
      openVoid_.assign(n, 0);
      std::vector<char> seen(n, 0);
      for (std::size_t start = 0; start < n; ++start) {
        if (seen[start] || additive_[start] || !exact_[start])
          continue;
        std::vector<std::size_t> comp, stack{start};
        seen[start] = 1;
        bool open = false;
        while (!stack.empty()) {
          const std::size_t g = stack.back();
          stack.pop_back();
          comp.push_back(g);
          open = open || opens[g];
          for (std::size_t k : near_[g])
            if (!seen[k] && !additive_[k] && exact_[k] && overlap(g, k)) {
              seen[k] = 1;
              stack.push_back(k);
            }
        }
        for (std::size_t g : comp)
          openVoid_[g] = open ? 1 : 0;
      }
    });
    return openVoid_[f] != 0;
  }

  void closure(std::size_t i, std::vector<Violation>& out) const {
    const int fi = static_cast<int>(i);
    std::vector<int> closed;
    double vol = 0;
    nurbs::Box3 box;
    for (const auto& cell : cm_->cells())
      if (!cell.material && std::binary_search(cell.owners.begin(), cell.owners.end(), fi) &&
          !voidOpen_[static_cast<std::size_t>(voidGroup_[static_cast<std::size_t>(cell.id)])]) {
        closed.push_back(cell.id);
        vol += cell.volume;
        box.extend(cell.bounds.lo);
        box.extend(cell.bounds.hi);
      }
    if (closed.empty())
      return;
    const bool exact = o_.exact && exact_[i];
    if (exact && voidOpenExactly(i))
      return; // a passage thinner than the voxels keeps it open
    Violation v = base(i, "closure", "interaction");
    v.cells = closed;
    v.bbox = box;
    v.confirmed = exact ? "exact" : "voxel";
    v.evidence = fmt(vol) + " " + doc_.units + "³ of void in " + std::to_string(closed.size()) +
                 " cell(s) not connected to the outside";
    v.message = sf(i) + ": its void is closed inside the model (" + fmt(vol) + " " + doc_.units +
                "³ not connected to the outside)";
    out.push_back(std::move(v));
  }

  /// Additive features connected to the base, exactly: overlapping or
  /// touching (within the model tolerance) where material remains on both
  /// sides of the contact (a later subtractive feature may have cut it),
  /// through additive features only.
  /// Computed once per run.
  /// Whether p lies within r of the solid's mesh: the cube query first (it
  /// stops at the first triangle; no triangle in the cube, none within r),
  /// the distance only when it hits.
  static bool within(const ExactSolid& s, const Vec3& p, double r) { return s.near(p, r) && s.distance(p) <= r; }

  /// Whether feature f reaches the base through a chain of touching or
  /// overlapping additive features (exact contact tests). Searched from f,
  /// depth-first in precedence order, ending at the first contact with the
  /// base: a feature usually touches the base or a neighbour that does, so
  /// a few contacts decide it (a search from the base tested the base's
  /// faces against every feature near it). Contact is symmetric, so the
  /// answer is the same either way.
  bool connectedToBaseExactly(std::size_t f) const {
    if (f == 0)
      return true;
    if (exact_.empty() || !exact_[0] || !exact_[f] || !additive_[f])
      return false;
    const auto touch = [&](std::size_t a, std::size_t b) {
      if (!boxesMeet(bounds_[a], bounds_[b], tol_))
        return false;
      // The smaller feature's samples first: its contact is a larger share of its faces.
      if ((bounds_[b].hi - bounds_[b].lo).norm() < (bounds_[a].hi - bounds_[a].lo).norm())
        std::swap(a, b);
      for (auto [x, y] : {std::pair{a, b}, std::pair{b, a}})
        for (const auto& bf : feat(x).brep.faces())
          for (const Sample& s : faceSamples(bf, o_.samplesPerFace))
            if ((exact_[y]->contains(s.p) || within(*exact_[y], s.p, tol_ + exact_[y]->errorBound())) &&
                materialExact(s.p - eps_ * s.n, x) && materialExact(s.p + eps_ * s.n, x))
              return true; // a contact with material on both sides (no later cut removed it)
      return false;
    };
    std::vector<char> reached(exact_.size(), 0);
    std::vector<std::size_t> stack{f};
    reached[f] = 1;
    while (!stack.empty()) {
      const std::size_t g = stack.back();
      stack.pop_back();
      for (std::size_t k : near_[g]) {
        if (reached[k] || !exact_[k] || (k != 0 && !additive_[k]) || !touch(g, k))
          continue;
        if (k == 0)
          return true;
        reached[k] = 1;
        stack.push_back(k);
      }
    }
    return false;
  }

  void disconnection(std::size_t i, std::vector<Violation>& out) const {
    if (i == 0)
      return; // the base itself
    const int fi = static_cast<int>(i);
    std::vector<int> loose;
    nurbs::Box3 box;
    for (const auto& cell : cm_->cells())
      if (cell.material && std::binary_search(cell.owners.begin(), cell.owners.end(), fi) &&
          !baseGroup_[static_cast<std::size_t>(materialGroup_[static_cast<std::size_t>(cell.id)])]) {
        loose.push_back(cell.id);
        box.extend(cell.bounds.lo);
        box.extend(cell.bounds.hi);
      }
    const bool voxelSays = !loose.empty();
    std::string confirmed = "voxel";
    bool report = voxelSays;
    std::string evidence = voxelSays
                               ? "voxels: " + std::to_string(loose.size()) + " material cell(s) apart from the base"
                               : "voxels: connected to the base";
    if (o_.exact && exact_[i] && exact_[0]) {
      const bool linked = connectedToBaseExactly(i);
      evidence += linked ? "; exact: it touches or overlaps features connected to the base"
                         : "; exact: no chain of touching or overlapping features reaches the base";
      report = !linked;
      confirmed = "exact";
    }
    if (!report)
      return;
    Violation v = base(i, "disconnection", "interaction");
    v.cells = loose;
    if (!box.empty())
      v.bbox = box;
    else
      v.bbox = bounds_[i];
    v.confirmed = confirmed;
    v.evidence = evidence;
    v.message = sf(i) + " is not connected to the material of the base feature " + feat(0).id;
    out.push_back(std::move(v));
  }

  void splitting(std::size_t i, std::vector<Violation>& out) const {
    // The feature's own material (cells it owns that are material) in
    // several pieces, connected only through its own cells.
    const int fi = static_cast<int>(i);
    const auto& cs = cm_->cells();
    std::vector<int> mine;
    for (const auto& c : cs)
      if (c.material && std::binary_search(c.owners.begin(), c.owners.end(), fi))
        mine.push_back(c.id);
    if (mine.size() < 2)
      return;
    std::map<int, int> pieceOf;
    int pieces = 0;
    for (int s : mine) {
      if (pieceOf.count(s))
        continue;
      std::vector<int> stack{s};
      pieceOf[s] = pieces;
      while (!stack.empty()) {
        const int c = stack.back();
        stack.pop_back();
        for (int n : cs[static_cast<std::size_t>(c)].neighbours)
          if (!pieceOf.count(n) && std::binary_search(mine.begin(), mine.end(), n)) {
            pieceOf[n] = pieces;
            stack.push_back(n);
          }
      }
      ++pieces;
    }
    if (pieces < 2)
      return;
    // Exactly: only later subtractive features can cut the feature apart
    // (its own B-rep is one solid, and additive features add material).
    // Look just beyond their faces for the feature's material that no voxel
    // of its pieces is near (a layer thinner than h that may still join
    // them). None of its material against any cutter (or no cutter near):
    // nothing cuts it, the pieces are the voxels' (a neck thinner than h).
    // "exact" only when every cutter was examined on its exact solid.
    std::string confirmed = "voxel";
    if (o_.exact && exact_[i]) {
      bool allExact = true;
      std::size_t examined = 0;
      const auto inMine = [&](const Vec3& q) {
        const int c = cm_->cellAt(q);
        return c >= 0 && std::binary_search(mine.begin(), mine.end(), c);
      };
      for (std::size_t g : near_[i]) {
        if (g <= i || additive_[g])
          continue;
        if (!exact_[g]) {
          allExact = false;
          continue;
        }
        for (const auto& bf : feat(g).brep.faces())
          for (const Sample& s : faceSamples(bf, o_.samplesPerFace)) {
            const Vec3 q = s.p + eps_ * s.n;
            if (!inBox(bounds_[i], q) || !exact_[i]->contains(q) || !materialExact(q, i))
              continue;
            ++examined;
            // Next to one of its pieces (within a voxel, any direction)?
            bool attached = false;
            for (int dx = -1; dx <= 1 && !attached; ++dx)
              for (int dy = -1; dy <= 1 && !attached; ++dy)
                for (int dz = -1; dz <= 1 && !attached; ++dz)
                  attached = inMine(q + h_ * Vec3(dx, dy, dz));
            if (!attached)
              return; // a layer of it the voxels do not see, away from the pieces: it may join them
          }
      }
      if (allExact && examined == 0)
        return;
      confirmed = allExact ? "exact" : "voxel";
    }
    Violation v = base(i, "splitting", "interaction");
    v.cells = mine;
    v.bbox = bounds_[i];
    v.confirmed = confirmed;
    v.evidence = "voxels: its material falls into " + std::to_string(pieces) + " pieces" +
                 (confirmed == "exact" ? "; exact: no layer of it thinner than the voxels joins them" : "");
    v.message = sf(i) + " has been split into " + std::to_string(pieces) + " separate pieces";
    out.push_back(std::move(v));
  }

  /// Nominal depth against the measured one, for subtractive extrusions
  /// whose distance is a parameter (a hole's or a pocket's depth).
  void geometric(std::size_t i, std::vector<Violation>& out) const {
    const FeatureClass& c = *cls_[i];
    const SolvedFeature& f = feat(i);
    if (c.nature != Nature::Subtractive || c.shape.kind != ShapeDef::Kind::Extrude || !c.shape.distance || !o_.exact ||
        !exact_[i])
      return;
    const std::string param = c.shape.distance->text();
    double depth = -1;
    for (const auto& [n, v] : f.parameters)
      if (n == param)
        depth = v;
    if (depth <= 0)
      return;
    const Vec3 o = f.frame.translation();
    const Vec3 d = (f.frame.linear() * c.shape.direction).normalized();
    // Where the material (without this feature) begins along the axis.
    const int steps = std::max(16, static_cast<int>(std::ceil(depth / (2 * tol_))));
    double t0 = -1;
    for (int k = 0; k <= steps; ++k) {
      const double t = depth * k / steps;
      if (materialExact(o + t * d + eps_ * d, i, i)) {
        t0 = t;
        break;
      }
    }
    if (t0 < 0)
      return; // no material at all along the axis: another interaction's business
    if (t0 <= tol_)
      return;
    Violation v = base(i, "geometric", "interaction");
    v.confirmed = "exact";
    v.location = o + t0 * d;
    v.evidence = "exact: the material starts " + fmt(t0) + " along the axis";
    v.message = sf(i) + ": its " + param + " is " + fmt(depth) + " but it is only " + fmt(depth - t0) +
                " deep in the material (the material starts " + fmt(t0) + " below its entrance)";
    out.push_back(std::move(v));
  }

  Checker::Impl& impl_;
  const CheckOptions& o_;
  const FeatureModel& model_;
  const ModelDocument& doc_;
  std::vector<std::size_t> scope_;
  std::vector<const FeatureClass*> cls_;
  std::vector<bool> additive_;
  std::vector<nurbs::Box3> bounds_;
  double h_ = 0, tol_ = 0, eps_ = 0;
  std::vector<cells::FeatureInput> inputs_;
  const cells::CellularModel* cm_ = nullptr;
  std::vector<const ExactSolid*> exact_;
  std::vector<std::vector<std::size_t>>
      near_; ///< per feature: features whose bounds meet its own (grown by 3h), in order
  std::vector<int> voidGroup_, materialGroup_; ///< per cell: its group (-1: other kind)
  std::vector<char> voidOpen_,
      baseGroup_; ///< per void group: touches unowned space; per material group: holds the base
  mutable std::once_flag openOnce_;
  mutable std::vector<char> openVoid_;
};

} // namespace

std::string shortNumber(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

std::vector<Violation> parameterViolations(const FeatureClass& c, const std::string& featureId,
                                           const std::vector<double>& values) {
  std::vector<Violation> out;
  const auto violation = [&](const char* kind) {
    Violation v;
    v.kind = v.stage = kind;
    v.feature = featureId;
    v.className = c.name;
    return v;
  };
  for (std::size_t k = 0; k < c.parameters.size() && k < values.size(); ++k) {
    const auto& p = c.parameters[k];
    if (!p.range || (values[k] >= p.range->first && values[k] <= p.range->second))
      continue;
    Violation v = violation("dimension");
    v.message = featureId + " (" + c.name + "): " + p.name + " = " + shortNumber(values[k]) +
                " is outside its range [" + shortNumber(p.range->first) + ", " + shortNumber(p.range->second) + "]";
    v.hints.push_back({"set_parameter", featureId, p.name, *p.range, "", {}});
    out.push_back(std::move(v));
  }
  for (const Relation& r : c.algebraic) {
    if (r.holds(values.data(), 1e-9))
      continue;
    Violation v = violation("algebraic");
    v.message = featureId + " (" + c.name + "): the relation " + r.text() + " fails (" +
                shortNumber(r.lhs().evaluate(values.data())) + " against " +
                shortNumber(r.rhs().evaluate(values.data())) + ")";
    out.push_back(std::move(v));
  }
  return out;
}

std::uint64_t brepFingerprint(const nurbs::Brep& brep) {
  // Word by word (the doubles' bits), mixed with a multiply–xorshift: edits
  // fingerprint every feature several times, and byte-wise FNV was a few
  // per cent of an edit. In-memory cache keys only, never stored.
  std::uint64_t h = 0x9e3779b97f4a7c15ull;
  const auto word = [&](std::uint64_t w) {
    h ^= w + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
    h *= 0xff51afd7ed558ccdull;
    h ^= h >> 33;
  };
  const auto number = [&](double x) {
    std::uint64_t w;
    std::memcpy(&w, &x, sizeof w);
    word(w);
  };
  for (const auto& f : brep.faces()) {
    word(std::hash<std::string>{}(f.role));
    word(f.reversed ? 1 : 2);
    for (const auto& c : f.surface.homogeneous())
      for (int k = 0; k < 4; ++k)
        number(c[k]);
    for (double k : f.surface.knotsU().knots())
      number(k);
    word(3);
    for (double k : f.surface.knotsV().knots())
      number(k);
    word(4);
  }
  return h;
}

Checker::Checker(CheckOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
}
Checker::~Checker() = default;
Checker::Checker(Checker&&) noexcept = default;
Checker& Checker::operator=(Checker&&) noexcept = default;
const CheckOptions& Checker::options() const {
  return impl_->options;
}

void Checker::Impl::prepareCells(const FeatureModel& model) {
  const auto& fs = model.features();
  const ModelDocument& doc = model.document();
  const double h = options.voxelSize > 0 ? options.voxelSize : doc.sampling.voxelSize;
  std::vector<std::uint64_t> fp(fs.size());
  std::vector<bool> natures(fs.size());
  std::vector<std::string> ids;
  for (std::size_t i = 0; i < fs.size(); ++i) {
    fp[i] = brepFingerprint(fs[i].brep);
    natures[i] = doc.findClass(fs[i].className)->nature == Nature::Additive;
    ids.push_back(fs[i].id);
  }
  if (cells && cells->voxelSize() == h && ids == cellIds && fp == cellFingerprints && natures == cellNatures)
    return; // this model's cells already
  std::vector<std::size_t> stale;
  for (std::size_t i = 0; i < fs.size(); ++i) {
    auto it = cache.find(fs[i].id);
    if (it == cache.end() || it->second.fingerprint != fp[i] || it->second.voxelSize != h || !it->second.levelSet) {
      CachedFeature& c = cache[fs[i].id];
      if (c.fingerprint != fp[i])
        c.exact.reset();
      c.fingerprint = fp[i];
      c.voxelSize = h;
      c.levelSet.reset();
      c.peakBytes = static_cast<double>(implicit::estimatePeakBytes(
          fs[i].brep, h, implicit::MemoryStage::Cells, doc.sampling.narrowBand, options.tessellationTolerance));
      stale.push_back(i);
    }
  }
  // The whole model's peak against the budget (what is cached counts too,
  // each feature's estimate kept with it), before anything is sampled; then
  // only the stale features are.
  double need = 0;
  for (const auto& f : fs)
    need += cache[f.id].peakBytes;
  implicit::checkMemoryBudget(need, fs.size(), h, implicit::MemoryStage::Cells, options.memoryBudget);
  std::vector<implicit::SampleItem> items;
  for (std::size_t i : stale)
    items.push_back({&fs[i].brep, fs[i].id});
  implicit::SamplingOptions so;
  so.voxelSize = h;
  so.narrowBand = doc.sampling.narrowBand;
  so.tessellationTolerance = options.tessellationTolerance;
  so.refuseCoarse = false;
  so.checkBudget = false;
  const auto sets = implicit::sampleBreps(items, so);
  for (std::size_t k = 0; k < stale.size(); ++k)
    cache[fs[stale[k]].id].levelSet = sets[k];
  inputs.clear();
  for (std::size_t i = 0; i < fs.size(); ++i)
    inputs.push_back({fs[i].id, natures[i], *cache[fs[i].id].levelSet});
  // Incremental when the feature list is the same (or one longer) and
  // features kept their nature; a full build otherwise.
  bool incremental =
      cells && (ids.size() == cellIds.size() || ids.size() == cellIds.size() + 1) && cells->voxelSize() == h;
  std::vector<std::size_t> changed;
  for (std::size_t i = 0; incremental && i < ids.size(); ++i) {
    if (i >= cellIds.size()) {
      changed.push_back(i);
      continue;
    }
    if (ids[i] != cellIds[i] || natures[i] != cellNatures[i])
      incremental = false;
    else if (fp[i] != cellFingerprints[i])
      changed.push_back(i);
  }
  if (incremental)
    cells = changed.empty() ? *cells : cells->updated(inputs, changed);
  else
    cells = cells::CellularModel::build(inputs);
  cellIds = std::move(ids);
  cellFingerprints = std::move(fp);
  cellNatures = std::move(natures);
}

const std::vector<cells::FeatureInput>& Checker::sampled(const FeatureModel& model) {
  impl_->prepareCells(model);
  return impl_->inputs;
}

const cells::CellularModel& Checker::cellularModel(const FeatureModel& model) {
  impl_->prepareCells(model);
  return *impl_->cells;
}

Report Checker::check(const FeatureModel& model, const std::vector<std::string>& scope) {
  std::vector<std::size_t> idx;
  const auto& fs = model.features();
  if (scope.empty()) {
    idx.resize(fs.size());
    std::iota(idx.begin(), idx.end(), std::size_t{0});
  } else {
    for (std::size_t i = 0; i < fs.size(); ++i)
      if (std::find(scope.begin(), scope.end(), fs[i].id) != scope.end())
        idx.push_back(i);
  }
  if (fs.empty())
    return {};
  return Run(*impl_, model, idx).run();
}

} // namespace semform::validity
