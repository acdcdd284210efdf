// The Checker: what it keeps between calls (sampled features, exact solids,
// the cellular model, updated incrementally) and its entry points; the checks
// themselves are detail::Run's (check_run.h).

#include "check_run.h"
#include "semform/nurbs/hash.h"

#include <algorithm>

namespace semform::validity {

std::uint64_t brepFingerprint(const nurbs::Brep& brep) {
  nurbs::Hasher h;
  for (const auto& f : brep.faces()) {
    h.text(f.role).word(f.reversed ? 1 : 2);
    for (const auto& c : f.surface.homogeneous())
      for (int k = 0; k < 4; ++k)
        h.number(c[k]);
    for (double k : f.surface.knotsU().knots())
      h.number(k);
    h.word(3);
    for (double k : f.surface.knotsV().knots())
      h.number(k);
    h.word(4);
  }
  return h.value();
}

std::size_t PointKeyHash::operator()(const PointKey& k) const {
  return static_cast<std::size_t>(nurbs::Hasher().number(k.x).number(k.y).number(k.z).value());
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
  const double h = doc.sampling.effectiveVoxelSize(options.voxelSize);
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
      c.fingerprint = fp[i];
      c.voxelSize = h;
      c.levelSet.reset();
      c.peakBytes = static_cast<double>(implicit::estimatePeakBytes(
          fs[i].brep, h, implicit::MemoryStage::Cells, doc.sampling.narrowBand, options.tessellationTolerance));
      c.contact = implicit::contactFigure(fs[i].brep, h);
      stale.push_back(i);
    }
  }
  // The whole model's peak against the budget (what is cached counts too,
  // each feature's estimate kept with it), before anything is sampled; then
  // only the stale features are.
  double need = 0;
  std::vector<const implicit::ContactFigure*> contacts;
  for (const auto& f : fs) {
    const CachedFeature& c = cache[f.id];
    need += c.peakBytes;
    contacts.push_back(&c.contact);
  }
  const double transient =
      options.exactOverlaps ? implicit::exactTierTransientBytesOf(contacts, h, builtOnFaces(model)) : 0.0;
  implicit::checkMemoryBudget(need, fs.size(), h, implicit::MemoryStage::Cells, options.memoryBudget, transient);
  std::vector<implicit::SampleItem> items;
  for (std::size_t i : stale)
    items.push_back({&fs[i].brep, fs[i].id});
  implicit::SamplingOptions so;
  so.voxelSize = h;
  so.narrowBand = doc.sampling.narrowBand;
  so.tessellationTolerance = options.tessellationTolerance;
  so.distanceTolerance = options.distanceTolerance;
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
  if (!incremental)
    cells = cells::CellularModel::build(inputs);
  else if (!changed.empty())
    cells = std::move(*cells).updated(inputs, changed); // the old model goes: its kept parts are moved
  cellIds = std::move(ids);
  cellFingerprints = std::move(fp);
  cellNatures = std::move(natures);
  ++generation;
}

const std::vector<cells::FeatureInput>& Checker::sampled(const FeatureModel& model) {
  impl_->prepareCells(model);
  return impl_->inputs;
}

const cells::CellularModel& Checker::lastCellularModel() const {
  if (!impl_->cells)
    throw std::logic_error("the checker has sampled nothing yet");
  return *impl_->cells;
}
const std::vector<std::uint64_t>& Checker::lastFingerprints() const {
  return impl_->cellFingerprints;
}
std::uint64_t Checker::samplingGeneration() const {
  return impl_->generation;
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
  return detail::Run(*impl_, model, idx).run();
}

} // namespace semform::validity
