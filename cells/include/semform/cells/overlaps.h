#pragma once

#include "semform/cells/cellular_model.h"

#include <vector>

namespace semform::cells {

/// A pair of features whose solids share volume, from the exact tier.
struct ExactOverlap {
  int a = 0, b = 0;  ///< feature indices, a < b
  double volume = 0; ///< shared volume (model units cubed)
  double bound = 0;  ///< the shared volume of the exact solids lies within volume ± bound
  double depth = 0;  ///< the longest shared z interval seen on the deciding rays (model units)
};

struct OverlapOptions {
  /// Where no ray through a voxel centre shows a pair's overlap, column
  /// squares are halved up to this many times where the overlap's shape
  /// changes within a square or a fold edge (wall, silhouette) of either mesh
  /// crosses it, looking for a sliver thinner than a voxel: h / 2^maxRefinement
  /// is the finest ray spacing.
  int maxRefinement = 4;
  /// The finest certified tessellation error the exact tier refines a
  /// feature to, where another feature can meet it (0: kExactTierTolerance·h).
  /// A feature sampled more coarsely is tessellated again for each pair it
  /// is a candidate in: finely inside the two boxes' intersection (plus a
  /// margin), at its sampling's tolerance elsewhere, and only as finely as
  /// the pair's volume needs (see exactOverlaps).
  double finestTolerance = 0;
  /// The error the shared volume's bound aims at, relative to the volume
  /// (never below `absoluteBound`, in model units cubed per h³). The volume
  /// itself is far closer than its bound: it is corrected for the
  /// curvature of the surfaces over each triangle (see exactOverlaps).
  double relativeBound = 1e-2;
  double absoluteBound = 0.08;
};

/// Every pair of features whose solids share volume, however thin, with the
/// shared volume and a bound on its error; pairs that only touch are not
/// listed.
///
/// Broad phase over the features' boxes; a pair whose boxes meet is listed
/// when some ray shares more than twice the tessellations' error bound
/// with both certified tessellations (a segment certainly inside both exact
/// solids; `depth` is the longest shared z interval seen): the scan
/// conversion's z rays through the voxel centres first, refined z rays where
/// a thinner sliver can hide, the x and y voxel-centre rays; failing those,
/// when the two meshes cross and their intersection is on average thicker
/// than twice the error (2 · volume / boundary area). The volume of a listed pair is that of the
/// intersection of the two tessellations, computed on the meshes by the
/// divergence theorem (each triangle clipped to the other solid; no
/// sampling), plus each triangle's cap inside the other solid (the volume
/// between the flat triangle and the exact surface over it, from the
/// surface at its edges' midpoints: the chordal error cancels to second
/// order, so the volume is far closer than its bound); `bound` is the
/// tessellations' certified error times the area of each feature's mesh
/// that can move the volume (plus any triangle a degenerate configuration
/// left to a point test) plus the size of that curvature correction, so it
/// holds whether the correction helps or not.
///
/// Features sampled more coarsely than `finestTolerance` (the sessions'
/// voxel tier samples at h / 20) are refined per pair, only where the two
/// can meet: on the sampling's meshes the voxel-centre rays decide pairs that
/// certainly overlap and the shared volume is measured a first time; its
/// bound must reach max(relativeBound · volume, absoluteBound · h³), so each
/// feature is tessellated again at the tolerance that bound needs (down to
/// finestTolerance) inside the boxes of the triangles that can move the
/// volume and at its own tolerance outside, and the volume measured on
/// those meshes. A pair no ray certifies is decided on meshes refined to a
/// tenth of the sampling's error, then, if still near or thinly crossing,
/// at finestTolerance: their surfaces cross, or one lies inside the other,
/// and their intersection is thicker than twice the error. Pairs whose
/// oriented boxes part are apart without a measure.
/// Coincident faces are decided as if the later feature were
/// lifted by an infinitesimal along +z (a rod standing on a block shares
/// nothing; flush faces are counted once). Sorted by (a, b); in parallel
/// over pairs, the same for any thread count.
std::vector<ExactOverlap> exactOverlaps(const std::vector<FeatureInput>& features, const OverlapOptions& options = {});

/// exactOverlaps after the features in `changed` were re-sampled (or one
/// was added at the end): the pairs of the other features are kept from
/// `previous`, those involving a changed feature are decided again. Equal
/// to exactOverlaps(features).
std::vector<ExactOverlap> updatedOverlaps(const std::vector<ExactOverlap>& previous,
                                          const std::vector<FeatureInput>& features,
                                          const std::vector<std::size_t>& changed, const OverlapOptions& options = {});

} // namespace semform::cells
