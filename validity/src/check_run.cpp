// One check run: the order of the checks, the exact solids near the scope, cells at points.

#include "check_run.h"

#include "semform/nurbs/hash.h"

namespace semform::validity::detail {

Report Run::run() {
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
  // The cells and the exact solids are independent: made side by side
  // (each parallel inside; a large freeform's sampling and its exact
  // solid are each one long task). Every cache entry exists first, so
  // that neither inserts into the map the other reads.
  for (const auto& f : model_.features())
    impl_.cache[f.id];
  tbb::parallel_invoke(
      [&] {
        if (!o_.geometryOnly) {
          sampleAndBuildCells();
          groupCells();
        }
      },
      [&] { prepareExact(); });
  {
    ProgressStage progress("checking self-intersection", scope_.size());
    tbb::parallel_for(std::size_t{0}, scope_.size(), [&](std::size_t k) {
      selfIntersection(scope_[k], geo[k]);
      progress.step();
    });
  }
  std::vector<std::vector<Violation>> inter(scope_.size());
  if (!o_.geometryOnly) {
    // Each feature in the scope gets its judged probes (made here, so the
    // parallel checks below only read the map); what the run before the
    // last one judged for it is let go.
    const std::uint64_t runId = ++impl_.runs;
    judged_.assign(model_.features().size(), nullptr);
    for (std::size_t i : scope_) {
      JudgedPoints& jp = impl_.judged[feat(i).id];
      if (jp.run != runId) {
        jp.previous = std::move(jp.current);
        jp.current.clear();
        jp.run = runId;
      }
      judged_[i] = &jp;
    }
    // Removed features' probes go too, once they could outnumber the
    // features (a lookup per entry and run would be quadratic in them).
    if (impl_.judged.size() > model_.features().size()) {
      std::set<std::string> ids;
      for (const auto& f : model_.features())
        ids.insert(f.id);
      for (auto it = impl_.judged.begin(); it != impl_.judged.end();)
        it = ids.count(it->first) ? std::next(it) : impl_.judged.erase(it);
    }
    prepareGrids();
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

Violation Run::base(std::size_t i, ViolationKind kind, Stage stage, Verdict verdict) const {
  Violation v = makeViolation(kind, stage, std::move(verdict));
  v.feature = feat(i).id;
  v.className = feat(i).className;
  return v;
}

void Run::sampleAndBuildCells() {
  impl_.prepareCells(model_);
  inputs_ = impl_.inputs;
  cm_ = &*impl_.cells;
}

void Run::prepareExact() {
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
  std::vector<std::uint64_t> fingerprint(fs.size(), 0); // of the features near the scope, once each
  const double tessTol = o_.tolerances.exactTessellationOfTolerance * tol_;
  for (std::size_t i = 0; i < fs.size(); ++i) {
    if (!bounds_[i].meets(region, o_.tolerances.neighbourVoxels * h_))
      continue;
    const CachedFeature& c = impl_.cache.at(fs[i].id);
    fingerprint[i] = brepFingerprint(fs[i].brep);
    if (!c.exact || c.exactTolerance != tessTol || c.exactFingerprint != fingerprint[i])
      stale.push_back(i);
  }
  std::vector<std::shared_ptr<const ExactSolid>> made(stale.size());
  tbb::parallel_for(std::size_t{0}, stale.size(),
                    [&](std::size_t k) { made[k] = std::make_shared<ExactSolid>(fs[stale[k]].brep, tessTol); });
  for (std::size_t k = 0; k < stale.size(); ++k) {
    CachedFeature& c = impl_.cache.at(fs[stale[k]].id);
    c.exact = made[k];
    c.exactTolerance = tessTol;
    c.exactFingerprint = fingerprint[stale[k]];
  }
  for (std::size_t i = 0; i < fs.size(); ++i)
    if (bounds_[i].meets(region, o_.tolerances.neighbourVoxels * h_))
      exact_[i] = impl_.cache.at(fs[i].id).exact.get();
  exactFingerprint_ = std::move(fingerprint);
  judgedSeed_ = nurbs::Hasher().number(tessTol).number(tol_).value();
}

void Run::prepareGrids() {
  const auto& fs = model_.features();
  grid_.assign(fs.size(), nullptr);
  std::vector<char> probed(fs.size(), 0);
  for (std::size_t i : scope_)
    probed[i] = 1;
  for (std::size_t i = 0; i < fs.size(); ++i)
    probed[i] = probed[i] || (i < exact_.size() && exact_[i]);
  std::vector<std::size_t> stale;
  std::vector<std::uint64_t> fingerprint(fs.size(), 0);
  for (std::size_t i = 0; i < fs.size(); ++i) {
    if (!probed[i])
      continue;
    fingerprint[i] =
        i < exactFingerprint_.size() && exactFingerprint_[i] ? exactFingerprint_[i] : brepFingerprint(fs[i].brep);
    const CachedFeature& c = impl_.cache.at(fs[i].id);
    if (c.gridFingerprint != fingerprint[i] || c.gridN != o_.samplesPerFace ||
        c.grid.size() != fs[i].brep.faces().size())
      stale.push_back(i);
  }
  std::vector<std::vector<SampleList>> made(stale.size());
  tbb::parallel_for(std::size_t{0}, stale.size(), [&](std::size_t k) {
    for (const auto& bf : fs[stale[k]].brep.faces())
      made[k].push_back(std::make_shared<const std::vector<Sample>>(faceSamples(bf, o_.samplesPerFace)));
  });
  for (std::size_t k = 0; k < stale.size(); ++k) {
    CachedFeature& c = impl_.cache.at(fs[stale[k]].id);
    c.grid = std::move(made[k]);
    c.gridFingerprint = fingerprint[stale[k]];
    c.gridN = o_.samplesPerFace;
  }
  for (std::size_t i = 0; i < fs.size(); ++i)
    if (probed[i])
      grid_[i] = &impl_.cache.at(fs[i].id).grid;
}

std::vector<int> Run::cellsAt(const std::vector<Vec3>& pts) const {
  std::set<int> c;
  for (const auto& p : pts)
    if (const int id = cm_->cellAt(p); id >= 0)
      c.insert(id);
  return {c.begin(), c.end()};
}

bool Run::forbids(std::size_t i, Interaction kind) const {
  return cls_[i]->validity.forbids(kind);
}

std::vector<Vec3> Run::pointsInCell(int cell, int n) const {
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

} // namespace semform::validity::detail
