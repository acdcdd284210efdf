#pragma once

#include "semform/cells/cellular_model.h"

#include <vector>

namespace semform::cells {

/// A pair of features whose solids share volume, from the exact tier.
struct ExactOverlap {
  int a = 0, b = 0;  ///< feature indices, a < b
  double volume = 0; ///< shared volume (model units cubed)
  double bound = 0;  ///< the shared volume of the exact solids lies within volume ± bound
  double depth = 0;  ///< the longest shared z interval seen (model units)
};

struct OverlapOptions {
  /// Column squares are halved up to this many times where the overlap's
  /// shape changes within a square or a steep face (wall, silhouette)
  /// crosses it: h / 2^maxRefinement is the finest column spacing.
  int maxRefinement = 4;
};

/// Every pair of features whose solids share volume, however thin, with the
/// shared volume and a bound on its error; pairs that only touch are not
/// listed. Broad phase over the features' boxes, then for every pair whose
/// boxes meet: the exact z intervals of both certified tessellations on the
/// columns of the shared box (the scan conversion's rays at the voxel
/// centres, more rays where the overlap's shape changes or a steep face
/// crosses a column square), integrated over the columns. `bound` adds the
/// tessellations' certified error times the area of each feature's mesh
/// inside the other's box, and the spread of the finest column values where
/// the refinement stopped. A pair is listed when volume > bound (the exact
/// solids certainly share volume). Sorted by (a, b); in parallel over pairs,
/// the same for any thread count.
std::vector<ExactOverlap> exactOverlaps(const std::vector<FeatureInput>& features, const OverlapOptions& options = {});

/// exactOverlaps after the features in `changed` were re-sampled (or one
/// was added at the end): the pairs of the other features are kept from
/// `previous`, those involving a changed feature are decided again. Equal
/// to exactOverlaps(features).
std::vector<ExactOverlap> updatedOverlaps(const std::vector<ExactOverlap>& previous,
                                          const std::vector<FeatureInput>& features,
                                          const std::vector<std::size_t>& changed, const OverlapOptions& options = {});

} // namespace semform::cells
