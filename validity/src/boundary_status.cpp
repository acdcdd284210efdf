// Boundary status of feature faces (sampled by area, decided on the voxels or exactly) and the interactions judged from
// it: boundary constraints, transmutation, absorption, boundary clearance, topologic.

#include "check_run.h"

namespace semform::validity::detail {

bool boundaryHolds(BoundaryKind kind, const RoleStatus& s) {
  if (s.on + s.off == 0)
    return true; // nothing to judge (a fully degenerate face)
  switch (kind) {
  case BoundaryKind::OnBoundary: return s.off == 0;
  case BoundaryKind::PartlyOnBoundary: return s.on > 0;
  case BoundaryKind::NotOnBoundary: return s.on == 0;
  case BoundaryKind::PartlyNotOnBoundary: return s.off > 0;
  }
  return true;
}

std::string boundaryWords(BoundaryKind kind) {
  switch (kind) {
  case BoundaryKind::OnBoundary: return "must lie entirely on the model boundary";
  case BoundaryKind::PartlyOnBoundary: return "must lie at least partly on the model boundary";
  case BoundaryKind::NotOnBoundary: return "must not lie on the model boundary";
  case BoundaryKind::PartlyNotOnBoundary: return "must lie at least partly off the model boundary";
  }
  return "";
}

std::map<std::string, RoleStatus> Run::boundaryStatus(std::size_t f, bool allExact) const {
  std::map<std::string, RoleStatus> st;
  const SolvedFeature& sf = feat(f);
  const double delta = o_.tolerances.probeVoxels * h_;
  const bool regions = o_.exact && exact_[f];
  const auto judge = [&](const std::vector<Sample>& samples, RoleStatus& rs) {
    for (const Sample& s : samples) {
      bool on;
      const bool exact = o_.exact && exact_[f] && (allExact || nearOtherSurface(s.p, f));
      if (exact)
        on = judgedMaterial(s.p + eps_ * s.n, f) != judgedMaterial(s.p - eps_ * s.n, f);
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
  };
  const auto byRegions = [&](const std::string& role, RoleStatus& rs) {
    rs = RoleStatus{};
    rs.byRegions = true;
    for (const auto& bf : sf.brep.faces())
      if (bf.role == role)
        judge(faceRegions(f, bf, &rs.regions), rs);
  };
  // A face that must lie wholly on (or off) the boundary is examined by
  // regions: a sliver of the other status anywhere on it breaks the
  // constraint. Other faces by the n x n grid (enough for "partly": any
  // sample either way), and by regions when that grid breaks a "partly"
  // constraint (the sliver that holds it may lie between the samples).
  const ValiditySpec& spec = cls_[f]->validity;
  const auto whole = [&](const std::string& role) {
    const BoundaryKind* k = spec.boundaryOf(role);
    return regions && k && (*k == BoundaryKind::OnBoundary || *k == BoundaryKind::NotOnBoundary);
  };
  for (const auto& bf : sf.brep.faces())
    if (!whole(bf.role))
      judge(*gridSamples(f, bf), st[bf.role]);
  for (const auto& [role, kind] : spec.boundary) {
    const auto it = st.find(role);
    if (whole(role) || (regions && it != st.end() && !boundaryHolds(kind, it->second)))
      byRegions(role, st[role]);
  }
  return st;
}

std::vector<std::string> Run::matchingClasses(std::size_t i, const std::map<std::string, RoleStatus>& st) const {
  const FeatureClass& own = *cls_[i];
  std::map<std::string, const RoleStatus*> byGeneric;
  for (const auto& [cf, g] : own.faces)
    if (auto it = st.find(cf); it != st.end())
      byGeneric[g] = &it->second;
  std::vector<std::string> out;
  for (const auto& [name, c] : doc_.classes) {
    if (name == own.name || c->nature != own.nature || c->shape.kind != own.shape.kind)
      continue;
    const ValiditySpec& v = c->validity;
    if (v.boundary.empty())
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
    for (const auto& [face, kind] : own.validity.boundary) {
      const std::string g = genericOf(own, face);
      bool found = false;
      for (const auto& [f2, k2] : v.boundary)
        found = found || genericOf(*c, f2) == g;
      covers = covers && found;
    }
    if (!covers)
      continue;
    bool all = true, any = false;
    for (const auto& [face, kind] : v.boundary) {
      const std::string g = genericOf(*c, face);
      auto it = byGeneric.find(g);
      if (it == byGeneric.end()) {
        all = false;
        break;
      }
      any = true;
      all = all && boundaryHolds(kind, *it->second);
    }
    if (all && any)
      out.push_back(name);
  }
  return out;
}

void Run::interactionChecks(std::size_t i, std::vector<Violation>& out) const {
  const FeatureClass& c = *cls_[i];
  const SolvedFeature& sf = feat(i);
  const Stage stage = Stage::Interaction;
  auto st = boundaryStatus(i, false);
  // Boundary constraints, read against the voxel (or near-surface exact) status.
  struct Broken {
    std::string face;
    BoundaryKind kind;
  };
  const auto brokenOf = [&](const std::map<std::string, RoleStatus>& s) {
    std::vector<Broken> b;
    for (const auto& [face, kind] : c.validity.boundary)
      if (auto it = s.find(face); it != s.end() && !boundaryHolds(kind, it->second))
        b.push_back({face, kind});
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
  if ((!broken.empty() || (absorbed && forbids(i, Interaction::Absorption))) && o_.exact && exact_[i]) {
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
  // Exact when the status was decided on the exact solids (every sample of
  // a candidate is, above); the voxels' status otherwise.
  const bool exactly = o_.exact && exact_[i];
  const auto evidenceOf = [&](const std::vector<std::string>& faces) {
    std::ostringstream ev;
    for (const auto& r : faces)
      if (auto it = st.find(r); it != st.end())
        ev << r << ": " << it->second.on << " of " << it->second.on + it->second.off
           << (it->second.byRegions ? " regions" : " samples") << " on the model boundary ("
           << it->second.decidedExactly << " decided exactly"
           << (it->second.regions.unresolvedArea > 0
                   ? ", " + fmt(it->second.regions.unresolvedArea) + " " + doc_.units + "² unresolved"
                   : "")
           << "); ";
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
  if (absorbed && forbids(i, Interaction::Absorption)) {
    std::vector<std::string> all;
    for (const auto& [k, x] : st)
      all.push_back(k);
    Violation v = base(i, ViolationKind::Absorption, stage, verdictOf(exactly, evidenceOf(all)));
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
    if (!matches.empty() && forbids(i, Interaction::Transmutation)) {
      Violation v = base(i, ViolationKind::Transmutation, stage, verdictOf(exactly, evidenceOf(faces)));
      v.faces = faces;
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
        const bool offKind = b.kind == BoundaryKind::NotOnBoundary || b.kind == BoundaryKind::PartlyNotOnBoundary;
        const bool clearance = c.nature == Nature::Subtractive && offKind && forbids(i, Interaction::BoundaryClearance);
        const ViolationKind kind = clearance                            ? ViolationKind::BoundaryClearance
                                   : forbids(i, Interaction::Topologic) ? ViolationKind::Topologic
                                                                        : ViolationKind::Boundary;
        Violation v = base(i, kind, kind == ViolationKind::Boundary ? Stage::Boundary : stage,
                           verdictOf(exactly, evidenceOf({b.face})));
        v.faces = {b.face};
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
  if (c.nature == Nature::Subtractive && forbids(i, Interaction::VolumeClearance))
    volumeClearance(i, out);
  if (c.nature == Nature::Subtractive && forbids(i, Interaction::Closure))
    closure(i, out);
  if (c.nature == Nature::Additive && forbids(i, Interaction::Disconnection))
    disconnection(i, out);
  if (forbids(i, Interaction::Splitting))
    splitting(i, out);
  if (forbids(i, Interaction::Geometric))
    geometric(i, out);
}

} // namespace semform::validity::detail
