#include "semform/session/session.h"

#include "semform/cells/clearance.h"
#include "semform/cells/export.h"
#include "semform/cells/volume_mesh.h"
#include "semform/io/step.h"
#include "semform/kernel/json_reader.h"
#include "semform/kernel/json_writer.h"
#include "semform/nurbs/atomic_write.h"
#include "semform/nurbs/hash.h"
#include "semform/validity/document_check.h"
#include "semform/validity/report.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>

namespace semform::session {

namespace {

/// One state of the session: the document, and its solved model when it solves.
struct State {
  std::shared_ptr<const ModelDocument> doc;
  std::shared_ptr<const FeatureModel> model;   ///< null when the document does not solve
  std::shared_ptr<const FeatureError> failure; ///< why not
  /// Every check on this state, once known (kept through undo and redo).
  std::shared_ptr<const validity::Report> report;
};

State stateOf(ModelDocument doc) {
  State s;
  try {
    s.model = std::make_shared<const FeatureModel>(doc);
    s.doc = std::shared_ptr<const ModelDocument>(s.model, &s.model->document());
  } catch (const FeatureError& e) {
    s.doc = std::make_shared<const ModelDocument>(std::move(doc));
    s.failure = std::make_shared<const FeatureError>(e);
  }
  return s;
}

/// Whether an InputError is a sampling refusal (the memory budget, the voxel
/// size), which the session names by where the voxel size came from.
bool isSamplingError(const InputError& e) {
  const std::string& m = e.message();
  return e.item() == "memory" || e.item() == "voxel_size" || m.rfind("memory: ", 0) == 0 ||
         m.rfind("voxel_size: ", 0) == 0;
}

/// Where an operation was read: its file (the model's when it has none) and pointer.
std::string operationItem(const Operation& op, const ModelDocument& doc) {
  return operationFile(op, doc) + "#" + (op.pointer.empty() ? "/" : op.pointer);
}

/// Runs one operation's work, naming the operation (file, pointer, feature)
/// in an InputError found deep inside it — a degenerate curve of a
/// feature's geometry says which operation made it so.
template <class F> auto inOperation(const Operation& op, const ModelDocument& doc, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const DocumentError&) {
    throw;
  } catch (const Cancelled&) {
    throw;
  } catch (const InputError& e) {
    if (isSamplingError(e))
      throw;
    const std::string subject = !op.feature.empty() ? "feature '" + op.feature + "'"
                                : op.added          ? "feature '" + op.added->id + "'"
                                : op.constraint     ? "model constraint '" + op.constraint->id + "'"
                                                    : "operation";
    throw DocumentError(operationFile(op, doc), op.pointer, subject + ": " + e.what());
  }
}

State stateOf(std::shared_ptr<const FeatureModel> model) {
  State s;
  s.model = std::move(model);
  s.doc = std::shared_ptr<const ModelDocument>(s.model, &s.model->document());
  return s;
}

} // namespace

std::vector<std::vector<std::string>> faceNames(const FeatureModel& model) {
  std::vector<std::vector<std::string>> out;
  for (const auto& f : model.features()) {
    out.emplace_back();
    for (const auto& face : f.brep.faces())
      out.back().push_back(face.role);
  }
  return out;
}

struct Session::Impl {
  SessionOptions options;
  validity::Checker checker;
  State state;
  std::vector<State> undo, redo;
  int revision = 0;

  // What the pipeline keeps for the current state (keyed by the model it was made from).
  // The sampled features and cellular model are the checker's (one
  // sampling for checks, cells and overlaps).
  std::vector<cells::FeatureInput> inputs; ///< the current model's, in order
  std::vector<std::uint64_t> inputFingerprints;
  const cells::CellularModel* cells = nullptr;
  std::shared_ptr<const FeatureModel> sampledModel; ///< the model `inputs` and `cells` were fetched for
  std::uint64_t sampledGeneration = 0;              ///< the checker's samplingGeneration() then
  std::vector<cells::ExactOverlap> overlaps;
  std::vector<std::string> overlapIds;
  std::vector<std::uint64_t> overlapFingerprints;
  bool overlapsValid = false;

  Impl(State s, SessionOptions o) : options(o), checker(checkOptions(o, *s.doc)), state(std::move(s)) {}

  static validity::CheckOptions checkOptions(const SessionOptions& o, const ModelDocument& doc) {
    validity::CheckOptions c;
    c.voxelSize = o.voxelSize;
    c.memoryBudget = o.memoryBudget;
    c.hints = o.hints;
    c.exact = o.exact;
    // The sampling is the checks' own (h / 20): the exact overlap tier
    // refines each pair's meshes where the two can meet (overlapOptions),
    // and level sets (export, level_set()) are made from the B-reps at the
    // exact tier's tolerance.
    if (o.exactTier) {
      c.distanceTolerance = doc.sampling.effectiveVoxelSize(o.voxelSize) * implicit::kExactTierTolerance;
      c.exactOverlaps = true;
    }
    return c;
  }

  /// The solved model; for a document that does not solve, the solver's
  /// error as a document error at the failing feature (file and pointer,
  /// the stage kept in the message).
  const FeatureModel& model() const {
    if (!state.model)
      throw unsolved(*state.doc, *state.failure);
    return *state.model;
  }

  double voxelSize() const { return state.doc->sampling.effectiveVoxelSize(options.voxelSize); }
  /// The sampling's certified tessellation error (0: the checks' own, h / 20).
  double tessellationTolerance() const { return 0; }
  /// The exact tier refines to kExactTierTolerance·h where features meet;
  /// without it overlaps are measured on the sampling's meshes.
  cells::OverlapOptions overlapOptions() const {
    cells::OverlapOptions o;
    if (!options.exactTier)
      o.finestTolerance = voxelSize() / 20;
    return o;
  }
  /// The current model's B-reps, for the memory estimates.
  std::vector<const nurbs::Brep*> breps() const {
    std::vector<const nurbs::Brep*> out;
    for (const auto& f : model().features())
      out.push_back(&f.brep);
    return out;
  }

  /// Runs f, naming where the voxel size came from in a sampling refusal
  /// (memory budget, voxel size): the document's `#/sampling/voxel_size`,
  /// or the `--voxel-size` the session was given.
  template <class F> auto naming(F&& f) -> decltype(f()) {
    try {
      return f();
    } catch (const DocumentError&) {
      throw;
    } catch (const InputError& e) {
      if (!isSamplingError(e))
        throw;
      if (options.voxelSize > 0)
        throw InputError("--voxel-size " + formatNumber(options.voxelSize), e.what());
      throw DocumentError(state.doc->path, "/sampling/voxel_size", e.what());
    }
  }

  /// The features whose inputs differ between (ids, fingerprints) and the
  /// current inputs, when the cellular model can be updated rather than
  /// rebuilt (same features in the same order, or one added at the end).
  std::optional<std::vector<std::size_t>> changedSince(const std::vector<std::string>& ids,
                                                       const std::vector<std::uint64_t>& fps) const {
    if (inputs.size() != ids.size() && inputs.size() != ids.size() + 1)
      return std::nullopt;
    std::vector<std::size_t> changed;
    for (std::size_t i = 0; i < inputs.size(); ++i) {
      if (i >= ids.size()) {
        changed.push_back(i);
        continue;
      }
      if (inputs[i].id != ids[i])
        return std::nullopt;
      if (inputFingerprints[i] != fps[i])
        changed.push_back(i);
    }
    return changed;
  }

  /// Fetched from the checker on every use: its caches follow whichever
  /// model it last worked on (trial states included), and fetching the
  /// current one's again costs only fingerprints.
  void sample() {
    const FeatureModel& m = model();
    // The state sampled last, and the checker not moved on since: nothing to fetch.
    if (cells && sampledModel == state.model && sampledGeneration == checker.samplingGeneration())
      return;
    // `cells` and `export` refuse a voxel size larger than a feature (a
    // user's mistake there; the checks sample such features anyway).
    for (const auto& f : m.features())
      implicit::refuseCoarseVoxels(f.brep, voxelSize(), f.id);
    inputs = naming([&] { return checker.sampled(m); });
    cells = &checker.lastCellularModel();
    const std::vector<std::uint64_t>& fp = checker.lastFingerprints(); // of m's B-reps, in order
    inputFingerprints.clear();
    for (std::size_t i = 0; i < m.features().size(); ++i)
      inputFingerprints.push_back(
          nurbs::Hasher()
              .word(fp[i])
              .word(m.document().findClass(m.features()[i].className)->nature == Nature::Additive ? 1 : 2)
              .value());
    sampledModel = state.model;
    sampledGeneration = checker.samplingGeneration();
  }

  const cells::CellularModel& cellularModel() {
    sample();
    return *cells;
  }

  const std::vector<cells::ExactOverlap>& exactOverlaps() {
    sample();
    return overlapsOfSample();
  }

  /// The exact overlaps of what the last sample() sampled (updated for
  /// what changed since they were found).
  const std::vector<cells::ExactOverlap>& overlapsOfSample() {
    const auto changed = overlapsValid ? changedSince(overlapIds, overlapFingerprints) : std::nullopt;
    if (changed && changed->empty())
      return overlaps;
    overlaps = changed ? cells::updatedOverlaps(overlaps, inputs, *changed, overlapOptions())
                       : cells::exactOverlaps(inputs, overlapOptions());
    overlapIds.clear();
    for (const auto& in : inputs)
      overlapIds.push_back(in.id);
    overlapFingerprints = inputFingerprints;
    overlapsValid = true;
    return overlaps;
  }

  /// Undo or redo: the top of `from` becomes the state, the state goes on `to`.
  bool step(std::vector<State>& from, std::vector<State>& to, int delta) {
    if (from.empty())
      return false;
    to.push_back(state);
    State next = std::move(from.back());
    from.pop_back();
    revision += delta;
    moveTo(std::move(next));
    return true;
  }

  /// Drops the oldest undo states past SessionOptions::historyLimit.
  void trimHistory() {
    if (undo.size() > options.historyLimit)
      undo.erase(undo.begin(), undo.begin() + static_cast<std::ptrdiff_t>(undo.size() - options.historyLimit));
  }

  void moveTo(State s) {
    state = std::move(s);
    cells = nullptr;
  }
};

Session Session::load(const std::string& path, SessionOptions options) {
  return Session(readModel(path, documentLimits(options)), options);
}

Session Session::fromJson(const nlohmann::json& document, const std::string& name, SessionOptions options) {
  // Through the strict text reader, so that a dict is held to the file's rules.
  return Session(parseModel(document.dump(), name), options);
}

Session::Session(ModelDocument document, SessionOptions options)
    : impl_(std::make_unique<Impl>(stateOf(std::move(document)), options)) {}
Session::~Session() = default;
Session::Session(Session&&) noexcept = default;
Session& Session::operator=(Session&&) noexcept = default;

const SessionOptions& Session::options() const {
  return impl_->options;
}
const ModelDocument& Session::document() const {
  return *impl_->state.doc;
}
json Session::documentJson() const {
  return modelToJson(document());
}
std::vector<std::string> Session::featureIds() const {
  std::vector<std::string> ids;
  for (const auto& f : document().features)
    ids.push_back(f.id);
  return ids;
}
int Session::revision() const {
  return impl_->revision;
}
bool Session::solvable() const {
  return impl_->state.model != nullptr;
}
const FeatureModel& Session::model() const {
  return impl_->model();
}

json Session::solve() const {
  return solveDocument(impl_->model());
}

const validity::Report& Session::checkReport() {
  Impl& s = *impl_;
  if (!s.state.report)
    s.state.report = std::make_shared<const validity::Report>(s.naming([&] {
      return s.state.model ? s.checker.check(*s.state.model) : validity::checkDocument(*s.state.doc, s.checker);
    }));
  return *s.state.report;
}

json Session::check() {
  return validity::toJson(checkReport());
}

const std::vector<cells::FeatureInput>& Session::sampled() {
  impl_->sample();
  return impl_->inputs;
}

const cells::CellularModel& Session::cellularModel() {
  return impl_->cellularModel();
}

const implicit::LevelSet& Session::levelSet(const std::string& featureId) {
  const auto& in = sampled();
  for (const auto& f : in)
    if (f.id == featureId)
      return f.levelSet;
  throw InputError(featureId, "no feature '" + featureId + "' in the model");
}

json Session::cells(const CellsOptions& options) {
  return json::parse(cellsText(options));
}

std::string Session::cellsText(const CellsOptions& options, int indent) {
  // Written straight to text: built as a document and dumped, this was a
  // third of an edit's cells() on a 100-rod model.
  JsonWriter w(indent);
  writeCells(w, options);
  if (!w.nonFinite().empty())
    throw nonFiniteResult(w.nonFinite());
  return w.take();
}

void Session::prepareCells(const CellsOptions& options) {
  checkGap(options);
  cellularModel();
  if (!options.voxelOnly)
    impl_->overlapsOfSample();
}

namespace {

/// `feature.face` for face `id` of input feature f (the face's index where
/// the B-rep has no such face), into `out` (reused: the cells document
/// names a face per cell face).
void featureFaceName(std::string& out, const FeatureModel& model, const std::vector<cells::FeatureInput>& inputs, int f,
                     int id) {
  const auto& brep = model.features()[static_cast<std::size_t>(f)].brep;
  out.assign(inputs[static_cast<std::size_t>(f)].id).append(".");
  if (id >= 0 && static_cast<std::size_t>(id) < brep.faces().size())
    out.append(brep.faces()[static_cast<std::size_t>(id)].role);
  else
    out.append(std::to_string(id));
}

/// `"features": [a's id, b's id]`, for a pair of the cells document.
void writeFeaturePair(DocumentSink& w, const std::vector<cells::FeatureInput>& inputs, int a, int b) {
  w.key("features").beginArray();
  w.value(inputs[static_cast<std::size_t>(a)].id).value(inputs[static_cast<std::size_t>(b)].id);
  w.endArray();
}

} // namespace

void Session::writeCells(DocumentSink& w, const CellsOptions& options) {
  checkGap(options);
  const cells::CellularModel& cm = cellularModel();
  const FeatureModel& model = impl_->model();
  const auto& inputs = impl_->inputs;
  w.beginObject();
  w.key("voxel_size").value(cm.voxelSize());
  const double h3 = cm.voxelSize() * cm.voxelSize() * cm.voxelSize();
  std::vector<double> boundaryFaces(cm.cells().size(), 0.0);
  for (const auto& cf : cm.cellFaces()) {
    boundaryFaces[static_cast<std::size_t>(cf.cellA)] += static_cast<double>(cf.voxelFaces);
    if (cf.cellB >= 0)
      boundaryFaces[static_cast<std::size_t>(cf.cellB)] += static_cast<double>(cf.voxelFaces);
  }
  w.key("cells").beginArray();
  for (const auto& c : cm.cells()) {
    w.beginObject();
    w.key("id").value(c.id);
    w.key("owners").beginArray();
    for (int o : c.owners)
      w.value(inputs[static_cast<std::size_t>(o)].id);
    w.endArray();
    w.key("material").value(c.material);
    w.key("volume").value(c.volume);
    w.key("volume_bound").value(boundaryFaces[static_cast<std::size_t>(c.id)] * h3);
    w.key("neighbours").beginArray();
    for (int n : c.neighbours)
      w.value(n);
    w.endArray();
    w.key("touches_outside").value(c.touchesOutside);
    w.endObject();
  }
  w.endArray();
  w.key("cell_faces").beginArray();
  std::string name;
  for (const auto& cf : cm.cellFaces()) {
    w.beginObject();
    w.key("cells").beginArray().value(cf.cellA);
    if (cf.cellB >= 0)
      w.value(cf.cellB);
    else
      w.null();
    w.endArray();
    w.key("area").value(cf.area);
    w.key("feature_faces").beginArray();
    for (const auto& [f, id] : cf.featureFaces) {
      featureFaceName(name, model, inputs, f, id);
      w.value(name);
    }
    w.endArray();
    w.key("model_boundary").value(cf.onModelBoundary);
    w.endObject();
  }
  w.endArray();
  w.key("features").beginArray();
  const auto fv = cm.featureVolumes();
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    w.beginObject();
    w.key("id").value(inputs[i].id);
    w.key("volume").value(fv[i].volume);
    w.key("contributed_volume").value(fv[i].contributed);
    if (options.measures) {
      w.key("level_set_volume").value(inputs[i].levelSet.volume());
      w.key("level_set_area").value(inputs[i].levelSet.area());
    }
    w.endObject();
  }
  w.endArray();
  double material = 0;
  for (const auto& c : cm.cells())
    material += c.material ? c.volume : 0.0;
  w.key("model").beginObject();
  w.key("material_volume").value(material);
  if (options.measures && std::any_of(inputs.begin(), inputs.end(), [](const auto& f) { return f.additive; })) {
    const cells::ModelMeasures mm = cells::measureModel(inputs);
    w.key("level_set_volume").value(mm.volume);
    w.key("level_set_area").value(mm.area);
  }
  w.endObject();
  w.key("overlaps").beginArray();
  // One pair: its features and volume, then its bound (null when the voxels
  // alone decide) and the exact tier's depth.
  const auto overlap = [&](int a, int b, double volume, const cells::ExactOverlap* exact) {
    w.beginObject();
    writeFeaturePair(w, inputs, a, b);
    w.key("volume").value(volume);
    if (exact) {
      w.key("volume_bound").value(exact->bound);
      w.key("depth").value(exact->depth);
    } else {
      w.key("volume_bound").null();
    }
    w.endObject();
  };
  if (options.voxelOnly) {
    for (const auto& o : cm.overlaps())
      overlap(o.a, o.b, o.volume, nullptr);
  } else {
    for (const auto& o : impl_->overlapsOfSample()) // sampled by cellularModel() above
      overlap(o.a, o.b, o.volume, &o);
  }
  w.endArray();
  if (options.gap > 0)
    writeGaps(w, options.gap);
  w.endObject();
}

void Session::checkGap(const CellsOptions& options) {
  if (options.gap != 0)
    cells::validateGap(options.gap);
  if (options.gap > 0 && options.voxelOnly)
    throw InputError("gap", "clearances and contacts are decided on the exact B-reps: leave out voxel-only");
}

void Session::writeGaps(DocumentSink& w, double gap) {
  const FeatureModel& model = impl_->model();
  const auto& inputs = impl_->inputs;
  cells::GapOptions go;
  go.gap = gap;
  const cells::GapReport r = cells::gapAnalysis(inputs, impl_->overlapsOfSample(), go);
  std::string name;
  const auto face = [&](int f, int id) {
    featureFaceName(name, model, inputs, f, id);
    w.value(name);
  };
  const auto point = [&](const nurbs::Vec3& p) { w.beginArray().value(p.x()).value(p.y()).value(p.z()).endArray(); };
  w.key("contacts").beginArray();
  for (const auto& c : r.contacts) {
    w.beginObject();
    writeFeaturePair(w, inputs, c.a, c.b);
    w.key("area").value(c.area);
    w.key("area_bound").value(c.areaBound);
    w.key("faces").beginArray();
    for (int f : c.facesA)
      face(c.a, f);
    for (int f : c.facesB)
      face(c.b, f);
    w.endArray();
    w.key("point");
    point(c.point);
    w.endObject();
  }
  w.endArray();
  w.key("clearances").beginArray();
  for (const auto& c : r.clearances) {
    w.beginObject();
    writeFeaturePair(w, inputs, c.a, c.b);
    w.key("distance").value(c.distance);
    w.key("distance_bound").value(c.bound);
    w.key("points").beginArray();
    point(c.pointA);
    point(c.pointB);
    w.endArray();
    w.key("faces").beginArray();
    face(c.a, c.faceA);
    face(c.b, c.faceB);
    w.endArray();
    w.endObject();
  }
  w.endArray();
}

EditRun Session::edit(const std::vector<Operation>& ops, const EditOptions& options) {
  Impl& s = *impl_;
  EditRun run;
  run.operations.resize(ops.size());
  // All or nothing for bad input: names checked on the document first ...
  validateOperations(*s.state.doc, ops);
  if (!s.state.model) {
    // The starting state must be solvable; its own violations are reported,
    // unless the first operation is refused on the document alone (ranges
    // and relations come before solving, whatever the model).
    if (!ops.empty())
      if (auto refused = validity::refusedOnDocument(*s.state.doc, ops[0]); !refused.empty()) {
        OperationResult& first = run.operations[0];
        first.status = OperationResult::Status::Refused;
        first.report.violations = std::move(refused);
        validity::prefixWithOperation(first.report, *s.state.doc, ops[0]);
        first.report.operation = 0;
        run.report = first.report;
        return run;
      }
    run.report = checkReport();
    run.report.committed = 0;
    return run;
  }
  // ... and whatever is found later undoes the whole list. What the list
  // changes of the history is kept aside as it goes, not copied up front:
  // the redo stack when the first commit clears it, and the original undo
  // states only when the history limit would drop one.
  const State start = s.state;
  const int startRevision = s.revision;
  const std::size_t startUndo = s.undo.size();
  std::optional<std::vector<State>> startRedo, startUndoStates;
  const auto rollBack = [&] {
    if (startUndoStates)
      s.undo = std::move(*startUndoStates);
    else
      s.undo.erase(s.undo.begin() + static_cast<std::ptrdiff_t>(startUndo), s.undo.end());
    if (startRedo)
      s.redo = std::move(*startRedo);
    s.revision = startRevision;
    s.moveTo(start);
  };
  int committed = 0;
  bool reported = false;
  // A clean commit from a state known valid is known valid: the operation's
  // checks covered everything it could change (its interaction scope), so
  // the next check() need not run them all again.
  bool knownValid = s.state.report && s.state.report->valid();
  try {
    for (std::size_t k = 0; k < ops.size(); ++k) {
      if (options.cancel && options.cancel->load())
        throw Cancelled(operationItem(ops[k], *s.state.doc));
      validity::EditOutcome e = s.naming([&] {
        return inOperation(ops[k], *s.state.doc, [&] {
          try {
            return validity::applyOperation(s.state.model, ops[k], s.checker, options.accept, options.cancel);
          } catch (const validity::Stopped&) {
            throw Cancelled(operationItem(ops[k], *s.state.doc)); // cancelled during its hint search
          }
        });
      });
      OperationResult& result = run.operations[k];
      result.report = e.report;
      result.report.operation = static_cast<int>(k);
      result.status = !e.committed       ? OperationResult::Status::Refused
                      : e.report.valid() ? OperationResult::Status::Committed
                                         : OperationResult::Status::CommittedInvalid;
      // The reported one: the first refusal (the list's outcome), or with
      // accept the last invalid state (the model as it now stands).
      if (!e.report.valid() && (options.accept || !reported)) {
        run.report = result.report;
        reported = true;
      }
      if (e.committed) {
        s.undo.push_back(s.state);
        if (!startUndoStates && s.undo.size() > s.options.historyLimit && startUndo > 0)
          startUndoStates.emplace(s.undo.begin(), s.undo.begin() + static_cast<std::ptrdiff_t>(startUndo));
        s.trimHistory();
        if (!startRedo)
          startRedo = std::move(s.redo);
        s.redo.clear();
        ++s.revision;
        State next = stateOf(e.model);
        knownValid = knownValid && result.status == OperationResult::Status::Committed;
        if (knownValid)
          next.report = std::make_shared<const validity::Report>();
        s.moveTo(std::move(next));
        ++committed;
      }
      if (options.progress)
        options.progress->store(static_cast<int>(k + 1));
      if (!e.report.valid() && !options.accept && !options.keepGoing)
        break;
    }
  } catch (...) {
    rollBack();
    throw;
  }
  run.report.committed = committed;
  return run;
}

json Session::apply(const std::vector<Operation>& ops, const EditOptions& options) {
  return editDocument(edit(ops, options));
}

bool Session::canUndo() const {
  return !impl_->undo.empty();
}
bool Session::canRedo() const {
  return !impl_->redo.empty();
}
bool Session::undo() {
  return impl_->step(impl_->undo, impl_->redo, -1);
}
bool Session::redo() {
  return impl_->step(impl_->redo, impl_->undo, +1);
}

void Session::save(const std::string& path) const {
  writeModel(document(), path);
}

void Session::checkMemory(implicit::MemoryStage stage) {
  const std::vector<const nurbs::Brep*> breps = impl_->breps();
  impl_->naming([&] {
    implicit::checkMemoryBudget(breps, impl_->voxelSize(), stage, impl_->options.memoryBudget,
                                impl_->model().document().sampling.narrowBand, impl_->tessellationTolerance(),
                                impl_->options.exactTier, builtOnFaces(impl_->model()));
  });
}

void Session::checkDenseMemory(std::size_t voxels, std::size_t bytesPerVoxel, const std::string& what) {
  const std::vector<const nurbs::Brep*> breps = impl_->breps();
  impl_->naming([&] {
    implicit::checkDenseBudget(
        breps, impl_->voxelSize(), impl_->model().document().sampling.narrowBand, impl_->tessellationTolerance(),
        static_cast<double>(voxels) * static_cast<double>(bytesPerVoxel), what, impl_->options.memoryBudget);
  });
}

json Session::exportTo(const ExportRequest& request) {
  requireValidPath(request.dir, "the output folder");
  const std::string stepPath = (std::filesystem::path(request.dir) / "features.step").string();
  // The STEP writer is a plugin loaded on first use: without it the export is
  // refused before any of its files is written.
  if (std::string why; !io::stepWriterAvailable(&why))
    throw InputError(stepPath, "STEP export: " + why);
  checkMemory(implicit::MemoryStage::Export);
  const cells::CellularModel& cm = cellularModel();
  const FeatureModel& model = impl_->model();
  cells::ExportOptions eo;
  eo.units = model.document().units;
  eo.slicesAxis = request.slicesAxis;
  const auto sum = cells::exportModel(request.dir, impl_->inputs, cm, faceNames(model), eo);
  // The exact B-reps beside the sampled ones: one named solid per feature.
  std::vector<io::StepSolid> solids;
  for (const auto& f : model.features())
    solids.push_back({f.id, &f.brep});
  const io::StepSummary step = io::writeStep(stepPath, solids, model.document().units);
  json j;
  j["vdb"] = sum.vdbPath;
  j["labels"] = sum.labelsPath;
  j["nvdb"] = sum.nvdbPath;
  j["ply"] = sum.plyPath;
  j["grids"] = sum.grids;
  j["label_grids"] = sum.labelGrids;
  j["boundary_triangles"] = sum.boundaryTriangles;
  j["voxel_size"] = cm.voxelSize();
  j["slices"] = sum.slices;
  j["step"] = stepPath;
  j["step_solids"] = step.solids;
  return j;
}

json Session::mesh(const MeshRequest& request) {
  const std::string& path = request.path;
  const cells::VolumeMeshFormat format = cells::volumeMeshFormat(path); // refused before any work
  cells::VolumeMeshOptions mo;
  if (request.size && !(*request.size > 0))
    throw InputError("size", "must be a positive length in model units");
  mo.size = request.size.value_or(0);
  mo.minAngle = request.minAngle;
  cells::validateMeshOptions(mo); // before the cells are built
  // Mesh_3 held about 2.5 kB a vertex at its peak (100 rods: 3.05 GB for
  // 1.22 M vertices): the budget caps the vertices.
  mo.maxVertices = std::max<std::size_t>(1000, implicit::memoryBudget(impl_->options.memoryBudget) / 2600);
  const cells::CellularModel& cm = cellularModel();
  // Before meshing: about one tetrahedron per 0.05·size³ of material
  // (Mesh_3's meshes of the examples: 0.06–0.09), each about 400 bytes
  // while the triangulation is refined.
  const double size = mo.size > 0 ? mo.size : 2 * cm.voxelSize();
  if (std::isfinite(size) && size > 0) {
    double material = 0;
    for (const auto& c : cm.cells())
      material += c.material ? c.volume : 0;
    const double tets = material / (0.05 * size * size * size);
    checkDenseMemory(static_cast<std::size_t>(std::min(tets, 1e15)), 400, "size");
  }
  const cells::VolumeMesh vm = cells::meshCells(impl_->inputs, cm, mo);
  const FeatureModel& model = impl_->model();
  cells::VolumeMeshNames names{featureIds(), faceNames(model)};
  cells::writeVolumeMesh(path, vm, cm, names);
  const cells::VolumeMeshMeasures mm = cells::measureMesh(vm);
  const auto ownersOf = [&](int cell) {
    json o = json::array();
    for (const int f : cm.cells()[static_cast<std::size_t>(cell)].owners)
      o.push_back(names.featureIds[static_cast<std::size_t>(f)]);
    return o;
  };
  json j;
  j["mesh"] = path;
  j["format"] = format == cells::VolumeMeshFormat::Gmsh41 ? "gmsh 4.1" : "vtu";
  j["size"] = vm.size;
  j["facet_distance"] = vm.distance;
  j["surface_error"] = vm.surfaceError;
  j["vertices"] = vm.vertices.size();
  j["tetrahedra"] = vm.tetrahedra.size();
  j["triangles"] = vm.triangles.size();
  j["subdomains"] = json::array();
  for (const auto& s : mm.subdomains)
    j["subdomains"].push_back({{"cell", s.cell},
                               {"owners", ownersOf(s.cell)},
                               {"tetrahedra", s.tetrahedra},
                               {"volume", s.volume},
                               {"volume_error", s.volumeError},
                               {"voxel_volume", cm.cells()[static_cast<std::size_t>(s.cell)].volume}});
  j["patches"] = json::array();
  for (const auto& p : mm.patches)
    j["patches"].push_back({{"name", names.patch(p.feature, p.face)},
                            {"triangles", p.triangles},
                            {"area", p.area},
                            {"area_error", p.areaError}});
  j["interfaces"] = json::array();
  for (const auto& i : mm.interfaces)
    j["interfaces"].push_back({{"cells", {i.cellA, i.cellB}}, {"triangles", i.triangles}, {"area", i.area}});
  j["quality"] = {{"min_dihedral_angle", mm.minDihedralDegrees},
                  {"max_radius_edge_ratio", mm.maxRadiusEdgeRatio},
                  {"min_surface_angle", mm.minSurfaceAngleDegrees}};
  return j;
}

} // namespace semform::session
