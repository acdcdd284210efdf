#include "semform/cells/overlaps.h"

#include "features_internal.h"
#include "occupancy.h"
#include "semform/implicit/level_set.h"
#include "semform/nurbs/error.h"
#include "semform/nurbs/hash.h"
#include "semform/nurbs/progress.h"
#include "semform/nurbs/tessellation.h"
#include "shared_volume.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <tbb/parallel_for.h>

// The exact tier of overlap analysis. Candidate pairs are the features
// whose boxes meet; a pair overlaps when some ray shares more than twice the
// tessellations' error with both (the scan conversion's z rays through the
// voxel centres, refined z rays where a sliver thinner than a voxel can
// hide, the x and y voxel-centre rays), or, failing those, when the meshes
// cross and their intersection is on average thicker than that; its volume
// is that of the two certified tessellations' intersection, computed on the
// meshes (shared_volume.h), with the tessellations' error over the surface
// near the other feature as its bound. No OpenVDB here: this file compiles in seconds.

namespace semform::cells {

namespace {

using implicit::Crossing;
using implicit::Occupancy;
using implicit::Segment2;

struct Sample {
  double depth = 0;      ///< the longest shared z interval
  std::uint64_t sig = 0; ///< which faces start and end them (0: none shared)
  bool hasA = false, hasB = false;
};

using nurbs::hashCombine;

Sample overlapOf(const Crossing* a, const Crossing* ae, const Crossing* b, const Crossing* be) {
  Sample s;
  s.hasA = a != ae;
  s.hasB = b != be;
  int wa = 0, wb = 0;
  bool in = false;
  double start = 0;
  std::uint64_t h = 0;
  while (a != ae || b != be) {
    // At equal t, exits first: faces that only touch share no length.
    const bool takeA = b == be || (a != ae && (a->t < b->t || (a->t == b->t && a->dir < b->dir)));
    const Crossing& c = takeA ? *a++ : *b++;
    (takeA ? wa : wb) += c.dir;
    const bool now = wa > 0 && wb > 0;
    if (now == in)
      continue;
    if (now) {
      start = c.t;
    } else {
      s.depth = std::max(s.depth, c.t - start);
    }
    hashCombine(h, (static_cast<std::uint64_t>(static_cast<std::uint32_t>(c.face)) << 2) | (takeA ? 1u : 2u));
    in = now;
  }
  s.sig = h;
  return s;
}

/// A feature as the exact tier sees it: its scan conversion (mesh, crossings, buckets, box).
using Feature = const Occupancy*;

bool boxesMeet(Feature a, Feature b) {
  return a->bounds.meets(b->bounds);
}

/// Whether the later feature b, displaced by the symbolic (−δ, −δ², +ε) of
/// the coincident-face rule, is certainly not listed with a: their boxes
/// only touch on a face it moves away from, so they share nothing — or b
/// rests on a's top with its box overlapping a's by a rounding error (a boss
/// attached to its base: its bottom at 20 − 4·10⁻¹⁵ where the base's top is at
/// 20). Then every shared point lies in that slab: z rays share less than
/// the slab, the mean thickness is below it, and no x or y ray through voxel
/// centres runs inside it (checked), so no listing rule can hold; the pair
/// is decided without a ray.
bool apartWhenDisplaced(Feature a, Feature b) {
  if (b->bounds.hi[0] <= a->bounds.lo[0] || b->bounds.hi[1] <= a->bounds.lo[1] || b->bounds.lo[2] >= a->bounds.hi[2])
    return true;
  const double top = a->bounds.hi[2], bottom = b->bounds.lo[2], h = a->h;
  const double rounding = 1e-9 * (1 + std::abs(top));
  return top - bottom < rounding && std::floor(bottom / h - 0.5) == std::floor(top / h - 0.5);
}

bool meets(const std::vector<Segment2>& folds, double x0, double y0, double x1, double y1) {
  for (const auto& f : folds)
    if (implicit::segmentMeetsBox(f, x0, y0, x1, y1))
      return true;
  return false;
}

/// A pair no ray certifies is decided first at this fraction of its sampled
/// meshes' error (then, if still undecided, at the finest tolerance).
constexpr double kFirstStep = 0.1;

/// A small feature's whole surface refined, made once per call for all its
/// pairs (a rod's is a thousand triangles at the finest tolerance:
/// tessellating it again for each of its pairs cost more than the pairs).
struct FineMesh {
  /// Two levels: kFirstStep of the sampling's error (most pairs need no
  /// finer), and the finest tolerance.
  std::once_flag once[2];
  std::shared_ptr<const Occupancy> occ[2];
};
/// Sampled meshes of at most this many triangles, of B-reps whose faces are
/// all planar or extrusions (cylinders: their fine mesh is a fan of strips,
/// about a thousand triangles), are refined whole, once.
constexpr std::size_t kSmallMesh = 2000;

/// Whether the face is planar, or an extrusion: degree 1 along one
/// direction with every ruling the same vector.
bool planarOrExtruded(const nurbs::NurbsSurface& s) {
  if (nurbs::isPlanar(s))
    return true;
  for (const bool alongU : {true, false}) {
    if ((alongU ? s.degreeU() : s.degreeV()) != 1 || (alongU ? s.countU() : s.countV()) != 2)
      continue;
    const std::size_t n = alongU ? s.countV() : s.countU();
    const auto ruling = [&](std::size_t i) {
      return alongU ? nurbs::Vec3(s.controlPoint(1, i) - s.controlPoint(0, i))
                    : nurbs::Vec3(s.controlPoint(i, 1) - s.controlPoint(i, 0));
    };
    const nurbs::Vec3 r0 = ruling(0);
    bool same = r0.norm() > 0;
    for (std::size_t i = 1; i < n && same; ++i)
      same = (ruling(i) - r0).norm() <= 1e-9 * r0.norm();
    if (same)
      return true;
  }
  return false;
}

bool smallFeature(const Occupancy& f) {
  if (!f.brep || f.mesh.triangles.size() > kSmallMesh)
    return false;
  for (const auto& face : f.brep->faces())
    if (!planarOrExtruded(face.surface))
      return false;
  return true;
}

/// One pair: decided on rays, measured on the meshes.
///
/// The decision looks for a ray that shares more than twice the
/// tessellations' error with both solids (a segment certainly inside both
/// exact solids): first the z rays through the voxel centres (their
/// crossings are the scan's), then, if none does, z rays refined by quadtree
/// down to h / 2^maxRefinement where the overlap's shape changes inside a
/// column square or a fold edge of either mesh crosses it — where a sliver
/// thinner than a voxel can hide — then the x and y voxel-centre rays, and
/// last the meshes' intersection (see run()). `depth` is the longest shared
/// z interval seen. The volume of a listed pair is that of the two meshes' intersection
/// (sharedVolume), whose error is bounded by the tessellations' bounds over
/// the triangles near the other feature.
class PairDecider {
public:
  PairDecider(Feature a, Feature b, const OverlapOptions& o, FineMesh* fineA, FineMesh* fineB)
      : A_(a), B_(b), fineA_(fineA), fineB_(fineB), smallA_(smallFeature(*a)), smallB_(smallFeature(*b)),
        maxDepth_(o.maxRefinement), options_(o),
        finest_(o.finestTolerance > 0 ? o.finestTolerance : a->h * implicit::kExactTierTolerance) {}

  ExactOverlap run() {
    const double h = A_->h;
    for (int k = 0; k < 3; ++k) {
      lo_[k] = std::max(A_->bounds.lo[k], B_->bounds.lo[k]);
      hi_[k] = std::min(A_->bounds.hi[k], B_->bounds.hi[k]);
    }
    eps_ = std::max(A_->mesh.errorBound, B_->mesh.errorBound);
    ExactOverlap out;
    const int i0 = static_cast<int>(std::floor(lo_[0] / h)), i1 = static_cast<int>(std::floor(hi_[0] / h));
    const int j0 = static_cast<int>(std::floor(lo_[1] / h)), j1 = static_cast<int>(std::floor(hi_[1] / h));
    const int ni = i1 - i0 + 1, nj = j1 - j0 + 1;
    std::vector<std::uint64_t> sig(static_cast<std::size_t>(ni) * static_cast<std::size_t>(nj));
    const auto at = [&](int i, int j) -> std::uint64_t& {
      return sig[static_cast<std::size_t>(i - i0) * static_cast<std::size_t>(nj) + static_cast<std::size_t>(j - j0)];
    };
    for (int i = i0; i <= i1; ++i)
      for (int j = j0; j <= j1; ++j) {
        const auto [a, ae] = A_->scans[2].column(i, j);
        const auto [b, be] = B_->scans[2].column(i, j);
        const Sample s = overlapOf(a, ae, b, be);
        at(i, j) = s.sig;
        depth_ = std::max(depth_, s.depth);
      }
    const auto sigAt = [&](int i, int j) { return i < i0 || i > i1 || j < j0 || j > j1 ? 0 : at(i, j); };
    // Meshes coarser than the finest tolerance are refined where the two
    // can meet (contact()); their crossing then finds the slivers the
    // refined rays below look for.
    const bool refine = refinable(A_) || refinable(B_);
    for (int i = i0; i <= i1 && !found() && !refine; ++i)
      for (int j = j0; j <= j1 && !found(); ++j) {
        const std::uint64_t s = at(i, j);
        bool foldA = false, foldB = false;
        const bool inA = implicit::bucketHas(*A_, i, j, &foldA);
        const bool inB = implicit::bucketHas(*B_, i, j, &foldB);
        const bool changes =
            s != sigAt(i - 1, j) || s != sigAt(i + 1, j) || s != sigAt(i, j - 1) || s != sigAt(i, j + 1);
        if (!changes && !(foldA && inB) && !(foldB && inA))
          continue;
        foldsA_.clear();
        foldsB_.clear();
        implicit::foldsAt(*A_, i, j, foldsA_);
        implicit::foldsAt(*B_, i, j, foldsB_);
        search(i * h, j * h, h, 0);
      }
    out.depth = depth_;
    // Rays along x and y through the voxel centres (the scan's own
    // crossings): a sliver thin along x or y but not along z shows there.
    for (int axis = 0; axis < 2 && !found(); ++axis) {
      const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
      const auto range = [&](int a) {
        return std::make_pair(static_cast<int>(std::ceil(lo_[a] / h - 0.5)),
                              static_cast<int>(std::floor(hi_[a] / h - 0.5)));
      };
      const auto [c0, c1] = range(a1);
      const auto [d0, d1] = range(a2);
      for (int i = c0; i <= c1 && !found(); ++i)
        for (int j = d0; j <= d1; ++j) {
          const auto [a, ae] = A_->scans[static_cast<std::size_t>(axis)].column(i, j);
          const auto [b, be] = B_->scans[static_cast<std::size_t>(axis)].column(i, j);
          if (a != ae && b != be)
            crossDepth_ = std::max(crossDepth_, overlapOf(a, ae, b, be).depth);
        }
    }
    // Either way the meshes' intersection must be on average thicker than
    // twice the tessellations' error (2·volume / boundary area). Where no
    // ray certifies the pair, that tells a sliver smaller than the rays'
    // spacing in every direction from a tessellation artefact where two
    // surfaces meet tangentially. Where a ray does, it still can be such an
    // artefact: a ray along a wall that another feature's face meets
    // tangentially runs inside both meshes' slivers for as long as the
    // contact is (a fillet on a boss's side: 0.99 mm shared, 0.002 mm³).
    if (refine)
      return contact(out);
    const detail::SharedVolume v =
        detail::sharedVolume(*A_, *B_, lo_, hi_, !found(), false, options_.relativeBound, absoluteTarget());
    const bool thick = v.area > 0 && 2 * v.volume / v.area > 2 * eps_ + 1e-12;
    listed_ = (found() || v.crossed) && thick;
    if (!listed_)
      return out;
    out.volume = v.volume + v.curvature;
    out.bound = boundOf(v);
    return out;
  }

  /// Whether the pair overlaps (after run()).
  bool listed() const { return listed_; }

  /// Some ray shares a segment certainly inside both exact solids.
  bool found() const { return std::max(depth_, crossDepth_) > 2 * eps_ + 1e-12; }

private:
  /// Whether the feature's sampled mesh is coarser than the finest
  /// tolerance and its B-rep is known (it can be tessellated again).
  bool refinable(Feature f) const { return f->brep && f->mesh.regionErrorBound > finest_ * (1 + 1e-9); }

  /// The bound's absolute floor (model units cubed): absoluteBound · h³.
  double absoluteTarget() const {
    const double h = A_->h;
    return options_.absoluteBound * h * h * h;
  }

  /// The bound on the curvature-corrected volume (volume + curvature): the
  /// meshes' certified one (around volume) plus the correction.
  static double boundOf(const detail::SharedVolume& v) {
    return v.boundA + v.boundB + v.unresolved + std::abs(v.curvature);
  }

  /// The first refinement of a pair not measured on its sampled meshes:
  /// kFirstStep of the coarser sampled mesh's error.
  double firstStep() const {
    return std::max(finest_, kFirstStep * std::max(A_->mesh.regionErrorBound, B_->mesh.regionErrorBound));
  }

  /// The bound a pair of shared volume v should reach.
  double targetBound(double v) const { return std::max(options_.relativeBound * std::abs(v), absoluteTarget()); }

  /// The feature's mesh for this pair at error `tol` inside the refinement
  /// regions (focus(); the pair's box before any measure), each grown by a
  /// margin wider than the coarse parts' error, and at its sampling's
  /// tolerance elsewhere: the sampled occupancy itself when that is fine
  /// enough; a small feature's whole mesh at the coarser of its two levels
  /// that is fine enough.
  Feature refined(Feature f, double tol, std::shared_ptr<const Occupancy>& keep) const {
    if (!f->brep || f->mesh.regionErrorBound <= tol * (1 + 1e-9))
      return f;
    if (f == A_ ? smallA_ : smallB_) {
      // Small: the whole surface, shared by its pairs, at the coarser of the
      // two levels that is fine enough.
      FineMesh& fm = *(f == A_ ? fineA_ : fineB_);
      const double first = std::max(finest_, kFirstStep * f->mesh.errorBound);
      const int level = tol >= first * (1 - 1e-9) ? 0 : 1;
      std::call_once(fm.once[level], [&] {
        nurbs::TessellationOptions whole(level == 0 ? first : finest_);
        nurbs::Box3 all = f->bounds; // grown: the finer mesh reaches past the sampled one's vertices
        all.lo -= nurbs::Vec3::Constant(f->h);
        all.hi += nurbs::Vec3::Constant(f->h);
        fm.occ[level] = implicit::contactOccupancy(nurbs::tessellate(*f->brep, whole), f->h, all, f->brep);
      });
      return fm.occ[level].get();
    }
    nurbs::TessellationOptions to;
    to.tolerance = tol;
    to.coarseTolerance = std::max(f->tolerance, tol);
    const double m = 3 * f->mesh.errorBound + 1e-3 * f->h;
    if (regions_.empty()) {
      nurbs::Box3 region;
      region.lo = nurbs::Vec3(lo_[0], lo_[1], lo_[2]);
      region.hi = nurbs::Vec3(hi_[0], hi_[1], hi_[2]);
      to.fineRegions = {region};
    } else {
      to.fineRegions = regions_;
    }
    for (nurbs::Box3& r : to.fineRegions) {
      r.lo -= nurbs::Vec3::Constant(m);
      r.hi += nurbs::Vec3::Constant(m);
    }
    // Rays are cast only at points the pair tests: outside the pair's
    // (grown) box a point of one feature is outside the other's box, hence
    // outside it, which a ray that sees nothing says too.
    nurbs::Box3 pairBox;
    pairBox.lo = nurbs::Vec3(lo_[0], lo_[1], lo_[2]) - nurbs::Vec3::Constant(f->h);
    pairBox.hi = nurbs::Vec3(hi_[0], hi_[1], hi_[2]) + nurbs::Vec3::Constant(f->h);
    keep = implicit::contactOccupancy(nurbs::tessellate(*f->brep, to), f->h, pairBox, f->brep);
    return keep.get();
  }

  /// The pair decided and measured on meshes refined where it can meet:
  /// pairs the rays certified are first measured on the sampled meshes
  /// (small features' pairs go straight to their whole refined meshes), and
  /// refined only as far as their bound needs; the others are decided at
  /// firstStep(), and at the finest tolerance when still undecided.
  ExactOverlap contact(ExactOverlap out) {
    double want = finest_;
    if (!found()) {
      // No ray certifies the pair: sampled meshes that neither cross, nest
      // nor come within their errors of each other bound solids that are apart.
      const detail::SharedVolume v = detail::sharedVolume(*A_, *B_, lo_, hi_, true, true);
      if (!v.crossed && !v.contained && !v.near)
        return out;
      focus(v, A_->mesh.errorBound + B_->mesh.errorBound);
      // Otherwise decided a tenth of the way to the sampling's error first
      // (most such pairs are apart, or cross thickly, there), at the finest
      // only when that leaves them near or thinly crossing.
      want = firstStep();
    } else if ((!refinable(A_) || smallA_) && (!refinable(B_) || smallB_)) {
      // Small features' refined meshes are made once for all their pairs,
      // and a rod's sampled mesh rarely reaches the target (a rod's pair
      // reached it there 78 times in 13 669): measured there directly.
      want = firstStep();
    } else {
      const detail::SharedVolume v =
          detail::sharedVolume(*A_, *B_, lo_, hi_, false, false, options_.relativeBound, absoluteTarget());
      const double eA = A_->mesh.regionErrorBound, eB = B_->mesh.regionErrorBound;
      const double bound = boundOf(v);
      const double target = targetBound(v.volume);
      if (bound <= target && v.area > 0 && 2 * v.volume / v.area > 2 * std::max(eA, eB) + 1e-12) {
        listed_ = true;
        out.volume = v.volume + v.curvature;
        out.bound = bound;
        return out;
      }
      // A refinable mesh's bound shrinks in proportion to its tolerance (a
      // planar block's is 0 at any tolerance), and so does the curvature
      // correction: bound(w) ≈ fixed + perTolerance · w. The tolerance that
      // reaches the target, with a margin.
      // Unresolved triangles are the coarse meshes' near-degenerate
      // configurations: they too shrink with the tolerance.
      double fixed = 0, perTolerance = (std::abs(v.curvature) + v.unresolved) / std::max({eA, eB, 1e-300});
      (refinable(A_) ? perTolerance : fixed) += refinable(A_) ? v.boundA / eA : v.boundA;
      (refinable(B_) ? perTolerance : fixed) += refinable(B_) ? v.boundB / eB : v.boundB;
      if (perTolerance > 0 && target > fixed)
        want = std::clamp(0.8 * (target - fixed) / perTolerance, finest_, std::max(eA, eB));
      focus(v, A_->mesh.errorBound + B_->mesh.errorBound);
    }
    // The exact solids lie within their sampled meshes' errors of those
    // meshes' boxes: the refined meshes are looked at over the pair's box
    // grown by that much (a coarse circle's vertices miss its extremes).
    const double grow = std::max(A_->mesh.errorBound, B_->mesh.errorBound);
    for (int k = 0; k < 3; ++k) {
      lo_[k] -= grow;
      hi_[k] += grow;
    }
    for (int pass = 0; pass < 3; ++pass) {
      std::shared_ptr<const Occupancy> ka, kb;
      const Feature a = refined(A_, want, ka), b = refined(B_, want, kb);
      const detail::SharedVolume v =
          detail::sharedVolume(*a, *b, lo_, hi_, !found(), true, options_.relativeBound, absoluteTarget());
      const double eA = a->mesh.regionErrorBound, eB = b->mesh.regionErrorBound;
      const double bound = boundOf(v);
      const bool thick = v.area > 0 && 2 * v.volume / v.area > 2 * std::max(eA, eB) + 1e-12;
      listed_ = (found() || v.crossed || v.contained) && thick;
      if (!listed_) {
        // A ray said yes, or the meshes still cross, nest or come within
        // their errors of each other: decide at the finest before saying no.
        if (want > finest_ && (found() || v.crossed || v.contained || v.near)) {
          want = finest_;
          focus(v, a->mesh.errorBound + b->mesh.errorBound);
          continue;
        }
        return out;
      }
      out.volume = v.volume + v.curvature;
      out.bound = bound;
      const double target = targetBound(v.volume);
      if (bound <= target || want <= finest_)
        return out;
      want = std::max(finest_, 0.8 * want * target / bound); // bound ∝ tolerance (or less)
      focus(v, a->mesh.errorBound + b->mesh.errorBound);
    }
    return out;
  }

  /// Refine next only where the last measure's intersection and movers lie
  /// (a lens in the corner of two large boxes, a blend's seam): the next
  /// meshes lie within `errors` (the last meshes' two largest errors) of
  /// the last ones, so their intersection and movers lie inside those boxes
  /// grown by twice that. Nothing when nothing was integrated.
  void focus(const detail::SharedVolume& v, double errors) {
    if (v.movers.empty())
      return;
    const nurbs::Vec3 m = nurbs::Vec3::Constant(2 * errors + 1e-3 * A_->h);
    regions_.clear();
    nurbs::Box3 all;
    for (const nurbs::Box3& b : v.movers) {
      regions_.push_back({b.lo - m, b.hi + m});
      all.extend(b.lo - m);
      all.extend(b.hi + m);
    }
    for (int k = 0; k < 3; ++k) {
      lo_[k] = std::max(lo_[k], all.lo[k]);
      hi_[k] = std::min(hi_[k], all.hi[k]);
    }
  }

  Sample sampleAt(double x, double y) {
    implicit::castZ(*A_, x, y, ca_);
    implicit::castZ(*B_, x, y, cb_);
    return overlapOf(ca_.data(), ca_.data() + ca_.size(), cb_.data(), cb_.data() + cb_.size());
  }

  /// The square [x0, x0+s] × [y0, y0+s] split in four, each sampled at its
  /// centre and split again while its shape is unresolved.
  void search(double x0, double y0, double s, int level) {
    const double q = 0.5 * s;
    Sample sub[4];
    bool same = true;
    for (int k = 0; k < 4; ++k) {
      sub[k] = sampleAt(x0 + ((k >> 1) + 0.5) * q, y0 + ((k & 1) + 0.5) * q);
      same = same && sub[k].sig == sub[0].sig;
      depth_ = std::max(depth_, sub[k].depth);
    }
    if (found() || level + 1 >= maxDepth_)
      return;
    for (int k = 0; k < 4 && !found(); ++k) {
      const double sx = x0 + (k >> 1) * q, sy = y0 + (k & 1) * q;
      const bool wa = meets(foldsA_, sx, sy, sx + q, sy + q);
      const bool wb = meets(foldsB_, sx, sy, sx + q, sy + q);
      if (!same || (wa && (sub[k].hasB || wb)) || (wb && (sub[k].hasA || wa)))
        search(sx, sy, q, level + 1);
    }
  }

  Feature A_;
  Feature B_;
  FineMesh* fineA_;
  FineMesh* fineB_;
  bool smallA_, smallB_;
  int maxDepth_;
  const OverlapOptions& options_;
  double finest_;
  double lo_[3] = {0, 0, 0}, hi_[3] = {0, 0, 0};
  std::vector<nurbs::Box3> regions_;            ///< where the next refinement is fine (none: the box)
  double eps_ = 0, depth_ = 0, crossDepth_ = 0; ///< crossDepth_: along x or y
  bool listed_ = false;
  std::vector<Crossing> ca_, cb_;
  std::vector<Segment2> foldsA_, foldsB_;
};

std::vector<ExactOverlap> decide(const std::vector<Feature>& feats, const std::vector<std::pair<int, int>>& pairs,
                                 const OverlapOptions& o) {
  std::vector<ExactOverlap> result(pairs.size());
  std::vector<char> listed(pairs.size(), 0);
  std::vector<FineMesh> fine(feats.size());
  ProgressStage progress("deciding overlaps", pairs.size());
  tbb::parallel_for(std::size_t{0}, pairs.size(), [&](std::size_t k) {
    const auto [a, b] = pairs[k];
    PairDecider pd(feats[static_cast<std::size_t>(a)], feats[static_cast<std::size_t>(b)], o,
                   &fine[static_cast<std::size_t>(a)], &fine[static_cast<std::size_t>(b)]);
    result[k] = pd.run();
    result[k].a = a;
    result[k].b = b;
    listed[k] = pd.listed();
    progress.step();
  });
  std::vector<ExactOverlap> out;
  for (std::size_t k = 0; k < result.size(); ++k)
    if (listed[k])
      out.push_back(result[k]);
  return out;
}

std::vector<Feature> prepareAll(const std::vector<FeatureInput>& features) {
  if (!features.empty())
    checkVoxelSizes(features, features[0].levelSet.voxelSize());
  std::vector<Feature> feats;
  for (const auto& f : features) {
    const Occupancy* occ = f.levelSet.occupancy().get();
    if (!occ)
      throw InputError("feature '" + f.id + "'", "has not been sampled");
    feats.push_back(occ); // owned by the feature's level set, which outlives the call
  }
  return feats;
}

/// Pairs whose boxes meet (sweep over x), with a first feature in `only` when given.
std::vector<std::pair<int, int>> candidates(const std::vector<Feature>& feats, const std::vector<char>* only) {
  std::vector<int> order(feats.size());
  for (std::size_t i = 0; i < order.size(); ++i)
    order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(), [&](int x, int y) {
    const double lx = feats[static_cast<std::size_t>(x)]->bounds.lo[0],
                 ly = feats[static_cast<std::size_t>(y)]->bounds.lo[0];
    return lx != ly ? lx < ly : x < y;
  });
  std::vector<std::pair<int, int>> out;
  for (std::size_t p = 0; p < order.size(); ++p) {
    const Feature fa = feats[static_cast<std::size_t>(order[p])];
    for (std::size_t q = p + 1; q < order.size(); ++q) {
      const Feature fb = feats[static_cast<std::size_t>(order[q])];
      if (fb->bounds.lo[0] > fa->bounds.hi[0])
        break;
      const int a = std::min(order[p], order[q]), b = std::max(order[p], order[q]);
      if (only && !(*only)[static_cast<std::size_t>(a)] && !(*only)[static_cast<std::size_t>(b)])
        continue;
      if (boxesMeet(fa, fb) &&
          !apartWhenDisplaced(feats[static_cast<std::size_t>(a)], feats[static_cast<std::size_t>(b)]) &&
          !implicit::separated(feats[static_cast<std::size_t>(a)]->oriented,
                               feats[static_cast<std::size_t>(b)]->oriented))
        out.emplace_back(a, b);
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

} // namespace

std::vector<ExactOverlap> exactOverlaps(const std::vector<FeatureInput>& features, const OverlapOptions& o) {
  auto feats = prepareAll(features);
  const auto pairs = candidates(feats, nullptr);
  return decide(feats, pairs, o);
}

std::vector<ExactOverlap> updatedOverlaps(const std::vector<ExactOverlap>& previous,
                                          const std::vector<FeatureInput>& features,
                                          const std::vector<std::size_t>& changed, const OverlapOptions& o) {
  std::vector<char> isChanged(features.size(), 0);
  for (std::size_t c : changed) {
    if (c >= features.size())
      throw InputError("changed", "feature index " + std::to_string(c) + " is out of range");
    isChanged[c] = 1;
  }
  auto feats = prepareAll(features);
  std::vector<ExactOverlap> out;
  for (const auto& p : previous)
    if (static_cast<std::size_t>(p.b) < features.size() && !isChanged[static_cast<std::size_t>(p.a)] &&
        !isChanged[static_cast<std::size_t>(p.b)])
      out.push_back(p);
  const auto pairs = candidates(feats, &isChanged);
  const auto fresh = decide(feats, pairs, o);
  out.insert(out.end(), fresh.begin(), fresh.end());
  std::sort(out.begin(), out.end(),
            [](const ExactOverlap& x, const ExactOverlap& y) { return x.a != y.a ? x.a < y.a : x.b < y.b; });
  return out;
}

} // namespace semform::cells
