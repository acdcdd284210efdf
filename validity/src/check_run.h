#pragma once

// Internal to semform::validity: one check run over a solved model — the
// checks of DESIGN.md §1 steps 3–9 (parameters and constraints, geometric
// properties on the exact NURBS, sampling and the cellular model, boundary
// constraints and the nine interactions: voxel candidates, then exact
// confirmation). The class is declared here; its members are defined one
// concern per file:
//   check_run.cpp         the run itself, the exact solids, cells at points
//   material_oracle.cpp   material at a point: from the voxels or exactly
//   class_checks.cpp      parameters, model constraints, curvature, continuity, self-intersection
//   boundary_status.cpp   boundary status of faces; boundary, transmutation, absorption,
//                         boundary clearance and topologic interactions
//   volume_clearance.cpp  volume clearance (and thin layers)
//   closure.cpp           closure (voids open to the outside)
//   disconnection.cpp     disconnection (material cut off from the base)
//   splitting.cpp         splitting
//   geometric.cpp         geometric interaction (a blind feature not as deep as it says)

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
#include <tbb/parallel_invoke.h>
#include <tbb/task_arena.h>

namespace semform::validity::detail {

inline std::string fmt(double v) {
  return formatNumber(v, 4);
}
inline std::string fmtPoint(const Vec3& p) {
  return "(" + fmt(p.x()) + ", " + fmt(p.y()) + ", " + fmt(p.z()) + ")";
}

/// What examining faces by regions cost and left open.
struct RegionStats {
  std::size_t cells = 0;     ///< parameter cells looked at
  double unresolvedArea = 0; ///< area of cells still crossed at the depth limit
};
/// How much of a face (all B-rep faces of one class face) lies on the model boundary.
struct RoleStatus {
  int on = 0, off = 0;
  double onArea = 0, offArea = 0; ///< the samples' areas: fractions are of area
  /// Percentage of the face's area on the boundary.
  double onPercent() const { return onArea + offArea > 0 ? 100.0 * onArea / (onArea + offArea) : 0.0; }
  int decidedExactly = 0;
  bool byRegions = false; ///< examined by regions (faceRegions), not the fixed grid
  RegionStats regions;
  nurbs::Box3 onBox, offBox;
  std::vector<Vec3> onPoints, offPoints; // a few, for cells and messages
};

/// n x n samples at the parameter cells' centres, with their areas and
/// regions (boundary status reads them; the probes of other checks only
/// the points and normals of the same samples, kept per face between runs).
std::vector<Sample> faceSamples(const nurbs::BrepFace& bf, int n);

/// Quadtree depth below the n x n start grid (2^-24 of a start cell: far
/// below any tolerance; a guard, not a resolution).
constexpr int kMaxRegionDepth = 24;
/// Whether a face's status meets a boundary constraint.
bool boundaryHolds(BoundaryKind kind, const RoleStatus& s);
/// What a boundary constraint asks, in words for messages.
std::string boundaryWords(BoundaryKind kind);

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
    h_ = doc_.sampling.effectiveVoxelSize(o_.voxelSize);
    tol_ = doc_.sampling.effectiveTolerance();
    eps_ = o_.tolerances.probeOffsetOfTolerance * tol_;
    near_.resize(fs.size());
    tbb::parallel_for(std::size_t{0}, fs.size(), [&](std::size_t i) {
      for (std::size_t g = 0; g < fs.size(); ++g)
        if (bounds_[i].meets(bounds_[g], o_.tolerances.neighbourVoxels * h_))
          near_[i].push_back(g);
    });
  }

  Report run();

private:
  const SolvedFeature& feat(std::size_t i) const { return model_.features()[i]; }

  /// A violation of feature i, decided as `verdict` says (the one place a
  /// check's decision becomes `confirmed`).
  Violation base(std::size_t i, ViolationKind kind, Stage stage, Verdict verdict) const;

  /// The decision of a check that needs the exact stage: exact when it
  /// decided exactly, voxel when the exact stage is off (--voxel-only),
  /// undecided when it is on but could not decide (a solid without an exact
  /// form), so the voxels' candidate stands.
  Verdict verdictOf(bool decidedExactly, std::string evidence) const {
    if (!o_.exact)
      return Verdict::voxel(std::move(evidence));
    return decidedExactly ? Verdict::exact(std::move(evidence)) : Verdict::undecided(std::move(evidence));
  }

  // ---- step 3: dimension and algebraic constraints ----
  void parameterChecks(std::size_t i, std::vector<Violation>& out) const;

  void modelConstraintChecks(std::vector<Violation>& out) const;

  // ---- step 5: geometric properties on the exact NURBS ----
  void geometryChecks(std::size_t i, std::vector<Violation>& out) const;

  void curvatureCheck(std::size_t i, const std::string& role, const CurvatureLimit& lim,
                      std::vector<Violation>& out) const;

  nurbs::ContinuityTolerances continuityTolerances() const;

  void continuityCheck(std::size_t i, const std::string& key, int required, std::vector<Violation>& out) const;

  /// A B-rep whose faces cut through each other (on the certified
  /// tessellation, CGAL's exact predicates).
  void selfIntersection(std::size_t i, std::vector<Violation>& out) const;

  // ---- steps 6–7: sampling and the cellular model ----
  void sampleAndBuildCells();

  /// Exact solids of the features near the scope (cached).
  void prepareExact();

  // ---- material: from the cells, or exactly ----
  bool materialVoxel(const Vec3& q) const;

  /// Material at q on the exact solids: the last feature (in precedence
  /// order) containing q decides; `skip` is left out.
  /// q lies near feature `f` (within its bounds grown by 3h), so only f's
  /// neighbours can contain it.
  bool materialExact(const Vec3& q, std::size_t f, std::size_t skip = SIZE_MAX) const;

  /// materialExact(q, f), remembered across runs for f's boundary-status
  /// probes (Checker::Impl::judged): looked up by the point and the
  /// signature of the solids whose boxes hold it, decided and kept when
  /// not found.
  bool judgedMaterial(const Vec3& q, std::size_t f) const;

  /// Inside some additive feature (exactly): not outside the stock.
  bool insideAnyAdditive(const Vec3& q, std::size_t f) const;

  /// Another feature's surface passes close to p: the voxels cannot be
  /// trusted there (DESIGN.md §4: margin within the voxel size). On the
  /// exact solids where they are made (every feature near the scope when
  /// checking exactly: no distance grid is built for the query), else on
  /// the level sets.
  bool nearOtherSurface(const Vec3& p, std::size_t f) const;

  /// A face of feature f examined by regions: the n x n grid of parameter
  /// cells, each split in four while the surface of another feature near
  /// it may cross the sheets ±eps off the cell (where the material on
  /// either side, and so the boundary status, can change inside the cell)
  /// and its radius exceeds max(regionRadiusOfTolerance · tol,
  /// regionRadiusOfVoxel · h).
  /// Every cell returned is one sample (centre, normal, area, region):
  /// uncrossed cells have one status throughout; crossed ones are at most
  /// that small. Needs the exact solids of f's neighbours. `against`: only
  /// these features' surfaces refine it (all of f's neighbours when null).
  std::vector<Sample> faceRegions(std::size_t f, const nurbs::BrepFace& bf, RegionStats* stats = nullptr,
                                  const std::vector<std::size_t>* against = nullptr) const;

  /// The probes of face bf of x for a search that stops at its first
  /// hit: pass 0 is the n x n grid (a contact or an overlap usually shows
  /// there at once); pass 1, in an exact run, the regions refined against
  /// `against` (all of x's neighbours when null: one thinner than the
  /// grid), and nothing otherwise.
  /// Hold the result in a local: a range-for over `*probes(...)` would
  /// outlive it.
  SampleList probes(std::size_t x, const nurbs::BrepFace& bf, int pass,
                    const std::vector<std::size_t>* against = nullptr) const {
    if (pass == 0)
      return gridSamples(x, bf);
    if (o_.exact && exact_[x])
      return std::make_shared<const std::vector<Sample>>(faceRegions(x, bf, nullptr, against));
    static const SampleList none = std::make_shared<const std::vector<Sample>>();
    return none;
  }

  /// faceSamples(bf, samplesPerFace) of face bf of feature x, kept
  /// between runs while x's B-rep is unchanged (CachedFeature::grid; made
  /// for the features a run can probe before its checks start).
  const SampleList& gridSamples(std::size_t x, const nurbs::BrepFace& bf) const {
    if (!grid_[x])
      throw std::logic_error("the grid samples of feature '" + feat(x).id + "' were not prepared for this run");
    return (*grid_[x])[static_cast<std::size_t>(&bf - feat(x).brep.faces().data())];
  }
  /// Fills grid_ for the scope and the features with exact solids.
  void prepareGrids();

  std::map<std::string, RoleStatus> boundaryStatus(std::size_t f, bool allExact) const;

  std::vector<int> cellsAt(const std::vector<Vec3>& pts) const;

  bool forbids(std::size_t i, Interaction kind) const;

  /// Classes of the same nature and construction whose boundary
  /// constraints the feature's imprint satisfies (faces matched through
  /// their generic faces).
  std::vector<std::string> matchingClasses(std::size_t i, const std::map<std::string, RoleStatus>& st) const;

  // ---- steps 8–9: boundary constraints and interactions ----
  void interactionChecks(std::size_t i, std::vector<Violation>& out) const;

  /// Points spread over a cell's voxels (voxel centres on a coarse lattice
  /// of its bounding box that fall in the cell).
  std::vector<Vec3> pointsInCell(int cell, int n = 6) const;

  void volumeClearance(std::size_t i, std::vector<Violation>& out) const;

  /// Material inside the subtractive feature that no voxel centre sees (an
  /// overlap thinner than h): probed on the exact solids just inside the
  /// faces of the later additive features near it, and of the feature itself.
  void thinVolumeClearance(std::size_t i, std::vector<Violation>& out) const;

  std::string sf(std::size_t i) const { return feat(i).id + " (" + feat(i).className + ")"; }

  /// Once per run: the connected groups of material cells (and which hold
  /// base material) and of non-material cells (and which touch unowned space).
  void groupCells();

  /// Connected groups of cells of one kind (material or not), with whether
  /// a group touches unowned space.
  std::vector<int> cellGroups(bool material, std::vector<char>* open) const;

  /// Subtractive features whose void reaches the outside, exactly: one of
  /// its faces has no material-bearing feature beyond it, or it overlaps or
  /// touches such a feature. Computed once per run, for all of them.
  bool voidOpenExactly(std::size_t f) const;

  void closure(std::size_t i, std::vector<Violation>& out) const;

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
  bool connectedToBaseExactly(std::size_t f) const;

  void disconnection(std::size_t i, std::vector<Violation>& out) const;

  void splitting(std::size_t i, std::vector<Violation>& out) const;

  /// Nominal depth against the measured one, for subtractive extrusions
  /// whose distance is a parameter (a hole's or a pocket's depth).
  void geometric(std::size_t i, std::vector<Violation>& out) const;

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
  std::vector<std::uint64_t> exactFingerprint_;      ///< B-rep fingerprints of the features with exact_ (else 0)
  std::vector<JudgedPoints*> judged_;                ///< per feature in the scope: its judged probes (else null)
  std::vector<const std::vector<SampleList>*> grid_; ///< per feature: its faces' grid samples (prepareGrids)
  std::uint64_t judgedSeed_ = 0;                     ///< the solids' tolerances, folded into every signature
  std::vector<std::vector<std::size_t>>
      near_; ///< per feature: features whose bounds meet its own (grown by 3h), in order
  std::vector<int> voidGroup_, materialGroup_; ///< per cell: its group (-1: other kind)
  std::vector<char> voidOpen_,
      baseGroup_; ///< per void group: touches unowned space; per material group: holds the base
  mutable std::once_flag openOnce_;
  mutable std::vector<char> openVoid_;
};

} // namespace semform::validity::detail
