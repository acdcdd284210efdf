#pragma once

// One modelling session in memory (PYTHON.md, SERVE.md): a model, its
// history, and the incremental pipeline behind it. The command line runs
// each sub-command as a one-shot session; the Python module and
// `semform serve` keep one alive, so that an edit re-solves, re-samples and
// re-checks only what it touches.

#include "semform/cells/cellular_model.h"
#include "semform/cells/overlaps.h"
#include "semform/kernel/feature_model.h"
#include "semform/kernel/json_reader.h"
#include "semform/kernel/json_writer.h"
#include "semform/validity/checker.h"

#include <atomic>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace semform::session {

using json = nlohmann::ordered_json;

struct SessionOptions {
  double voxelSize = 0; ///< 0: the document's `sampling.voxel_size`
  bool hints = true;    ///< refused edits carry recovery hints (interval search)
  bool exact = true;    ///< checks confirm on the exact geometry (off: `check --voxel-only`)
  /// Overlap volumes at the exact tier: every feature is sampled at the
  /// checks' h / 20, and the exact overlap tier tessellates each pair again
  /// where the two can meet, down to kExactTierTolerance·h as the pair's
  /// volume bound needs (cells::exactOverlaps). Off: overlaps measured on
  /// the sampling's meshes (what `semform check` and `edit` use: they report
  /// no overlaps).
  bool exactTier = true;
  /// Bytes the session's work may take; 0: implicit::memoryBudget(0)
  /// ($SEMFORM_MEMORY_MIB, else a quarter of physical memory).
  std::size_t memoryBudget = 0;
  /// Undo states kept (the oldest are dropped past it): each holds a model,
  /// about 15 kB on a small model, so an all-day session stays bounded.
  /// One-shot commands keep none.
  std::size_t historyLimit = 1000;
};

/// What `cells` reports besides the cells themselves.
struct CellsOptions {
  bool voxelOnly = false; ///< overlaps from the voxels alone (no exact tier, no bound)
  bool measures = false;  ///< level-set volume and area of each feature and of the model
  /// > 0: also the contacts and the clearances below this gap (model units),
  /// decided on the exact B-reps (`cells --gap G`; cells::gapAnalysis).
  double gap = 0;
};

/// Where `export` writes and what it adds.
struct ExportRequest {
  std::string dir;
  char slicesAxis = 0; ///< 'x', 'y', 'z' or 0
};

/// Where `mesh` writes and how finely (cells::VolumeMeshOptions).
struct MeshRequest {
  std::string path;           ///< .msh (Gmsh 4.1) or .vtu (VTK XML)
  std::optional<double> size; ///< target edge length; none: 2·h
  double minAngle = 25;       ///< degrees, (0, 30]
};

/// What `Session::edit` does after an operation that leaves the model invalid.
struct EditOptions {
  /// Keep the invalid (but solvable) state and go on (`semform edit --accept`).
  bool accept = false;
  /// Leave the model at its last valid state and go on with the next
  /// operation (`semform edit --keep-going`); without it the list stops.
  bool keepGoing = false;
  /// Set (by another thread) to stop the list at the next operation: the
  /// whole list is then rolled back and edit() throws Cancelled. Also read
  /// between the probes of a refused edit's interval search.
  const std::atomic<bool>* cancel = nullptr;
  /// Where edit() counts the operations it has finished (for progress).
  std::atomic<int>* progress = nullptr;
};

/// An edit stopped through EditOptions::cancel (the session is as it was before the list).
class Cancelled : public InputError {
public:
  explicit Cancelled(const std::string& item) : InputError(item, "cancelled: nothing of the list was applied") {}
};

/// What became of one operation of an edit.
struct OperationResult {
  enum class Status {
    Committed,        ///< the model is valid after it
    CommittedInvalid, ///< kept although invalid (EditOptions::accept)
    Refused,          ///< rolled back: the model stayed at its last valid state
    NotTried          ///< after a refusal, without keepGoing
  };
  Status status = Status::NotTried;
  validity::Report report; ///< its violations (none when committed valid or not tried)
};

/// An edit run: the reported operation (the first refused one; with accept
/// the last invalid one) as `report`, and every operation's result.
struct EditRun {
  validity::Report report;
  std::vector<OperationResult> operations;
};

/// A modelling session: the current state, the undo and redo stacks, and
/// what the pipeline keeps between calls (level sets and exact solids of
/// unchanged features, the cellular model, the overlap pairs). Every
/// document it returns is the CLI's `--json` document for the same request,
/// made by the same code. Not thread-safe: one caller at a time (its work
/// runs in parallel inside).
class Session {
public:
  /// Reads the model (DocumentError naming the file and pointer).
  static Session load(const std::string& path, SessionOptions options = {});
  /// A document already in memory; `name` stands for its file in messages
  /// and includes resolve against `name`'s folder.
  static Session fromJson(const nlohmann::json& document, const std::string& name, SessionOptions options = {});
  explicit Session(ModelDocument document, SessionOptions options = {});
  ~Session();
  Session(Session&&) noexcept;
  Session& operator=(Session&&) noexcept;

  const SessionOptions& options() const;
  /// The current document (MODEL_FORMAT).
  const ModelDocument& document() const;
  json documentJson() const;
  /// Feature ids in creation order.
  std::vector<std::string> featureIds() const;
  /// Committed operations in the current state's history (undo counts down).
  int revision() const;
  /// Whether the current document solves (a document that does not can be
  /// checked, and edited back to validity, but not solved or sampled).
  bool solvable() const;
  /// The solved model; throws the solver's FeatureError when it does not solve.
  const FeatureModel& model() const;

  /// `semform solve --json` (without a mesh).
  json solve() const;
  /// `semform check --json`: every check on the current state.
  json check();
  const validity::Report& checkReport();
  /// `semform cells --json`: cellsText() parsed.
  json cells(const CellsOptions& options = {});
  /// The same document as text, written directly (no document built first;
  /// dump(indent) of cells() is the same text): indent < 0 compact. Throws
  /// InputError (`result#` and the JSON pointer) when a number is not finite.
  std::string cellsText(const CellsOptions& options = {}, int indent = -1);
  /// The same document written to `sink` (the one code that makes it; the
  /// Python module writes it into dicts and lists). Numbers are passed as
  /// they are, non-finite ones included.
  void writeCells(DocumentSink& sink, const CellsOptions& options = {});
  /// Computes what writeCells reads (sampling, the cellular model, the
  /// exact overlap pairs), so that writing it does no heavy work: the
  /// module does this without the GIL and then writes with it.
  void prepareCells(const CellsOptions& options = {});
  /// The operations one by one with validity maintenance: each committed
  /// one advances the session (and clears the redo stack), a refused one
  /// leaves it exactly as it was and stops the list (see EditOptions for
  /// going on); what became of each. A list that is bad input is refused
  /// whole: it is validated against the document before anything is
  /// applied (validateOperations), and an InputError found later (deep in
  /// a feature's geometry, a sampling refusal) or a cancellation rolls
  /// back every operation of the list before it is thrown, named by the
  /// operation's file and pointer.
  EditRun edit(const std::vector<Operation>& ops, const EditOptions& options = {});
  /// `semform edit --json` of edit(): editDocument(edit(ops, options)).
  json apply(const std::vector<Operation>& ops, const EditOptions& options = {});
  bool canUndo() const;
  bool canRedo() const;
  /// One committed operation back / forward; false when there is none.
  bool undo();
  bool redo();
  /// Refuses (InputError at the voxel size's pointer, with the estimate)
  /// when the stage's estimated peak over the whole model exceeds the
  /// budget; cells, checks and edits check MemoryStage::Cells themselves,
  /// exportTo checks Export.
  void checkMemory(implicit::MemoryStage stage);
  /// Refuses (as checkMemory, naming `what`) a dense array of `voxels`
  /// voxels of `bytesPerVoxel` bytes made on top of the Cells stage: the
  /// Python module's labels() and level_set() ask before they allocate.
  void checkDenseMemory(std::size_t voxels, std::size_t bytesPerVoxel, const std::string& what);
  /// Writes the current document atomically.
  void save(const std::string& path) const;
  /// `semform export --json`: level sets, labels, boundary mesh, slices.
  json exportTo(const ExportRequest& request);
  /// `semform mesh`: the material cells as tetrahedra, written to
  /// request.path; its report (subdomains, patches, interfaces, quality).
  json mesh(const MeshRequest& request);

  /// The sampled features (exact tier: certified tessellation at
  /// kExactTierTolerance·h), re-sampling only features whose B-rep changed.
  const std::vector<cells::FeatureInput>& sampled();
  /// The cellular model of sampled(), updated incrementally.
  const cells::CellularModel& cellularModel();
  /// A feature's sampled level set (InputError naming the feature when unknown).
  const implicit::LevelSet& levelSet(const std::string& featureId);

private:
  /// InputError("gap") for a gap that is not a positive length, or with voxelOnly.
  static void checkGap(const CellsOptions& options);
  /// The `contacts` and `clearances` keys of the cells document.
  void writeGaps(DocumentSink& sink, double gap);

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The limits a document is read under within the memory budget: reading
/// JSON takes up to about 32 times the text's size, so a document may be at
/// most budget / 32 (and never more than JsonLimits' 64 MiB).
JsonLimits documentLimits(const SessionOptions& options);

/// `semform edit --json` of an edit run: the reported operation's report
/// with `committed`, `operations` (their count) and `results` (each
/// operation's status and violations); the CLI and Session::apply both write it here.
json editDocument(const EditRun& run);

/// `semform solve --json` (without a mesh) of a solved model: Session::solve.
json solveDocument(const FeatureModel& model);

/// A document that does not solve, as the error that names it: its file,
/// the feature's pointer, the solver's message and stage.
DocumentError unsolved(const ModelDocument& doc, const FeatureError& e);

/// The face names of every feature, by feature index (export labels).
std::vector<std::vector<std::string>> faceNames(const FeatureModel& model);

} // namespace semform::session
