// Splitting: a feature cut into pieces by others, found on the voxels (or, for
// a cutter thinner than they resolve, looked for anyway) and decided on the
// exact solids (CGAL booleans on the certified tessellations).

#include "check_run.h"
#include "exact_solid.h"

#include <algorithm>

namespace semform::validity::detail {

void Run::splitting(std::size_t i, std::vector<Violation>& out) const {
  // The feature's own material (cells it owns that are material) in
  // several pieces, connected only through its own cells.
  const int fi = static_cast<int>(i);
  const auto& cs = cm_->cells();
  std::vector<int> mine;
  for (const auto& c : cs)
    if (c.material && std::binary_search(c.owners.begin(), c.owners.end(), fi))
      mine.push_back(c.id);
  if (mine.empty())
    return; // no material of its own: absorption's concern, not splitting's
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
  const int voxelPieces = pieces;
  // Exactly: only later subtractive features can cut the feature apart
  // (its own B-rep is one solid; earlier features do not override it). Its
  // material is its solid with the later features applied in precedence
  // order — cutters removed, later additive features that meet a cutter
  // adding their part back — computed by CGAL's corefinement on the
  // certified tessellations; its pieces are that result's closed
  // components. No cutter near: nothing cuts it, the voxels' pieces are a
  // neck thinner than h. Undecided when a solid has no exact form, CGAL
  // cannot compute the booleans, or a piece is too thin to tell from the
  // tessellations' error.
  //
  // One voxel piece is not the end when a cutter is thinner than the voxels
  // resolve (its mean thickness 2V/A below 2h: a saw cut, a thin slot): no
  // voxel centre need lie in it, so the exact solids are asked anyway.
  std::vector<CsgStep> steps;
  std::vector<std::size_t> cutters;
  bool allExact = true, thinCutter = false;
  const bool exactStage = o_.exact && exact_[i];
  if (exactStage)
    for (std::size_t g : near_[i]) { // in precedence order
      if (g <= i)
        continue;
      const bool needed = !additive_[g] || std::any_of(cutters.begin(), cutters.end(),
                                                       [&](std::size_t c) { return bounds_[c].meets(bounds_[g]); });
      if (!needed)
        continue;
      if (!exact_[g]) {
        allExact = false;
        break;
      }
      steps.push_back({exact_[g], additive_[g]});
      if (!additive_[g]) {
        cutters.push_back(g);
        thinCutter = thinCutter || exact_[g]->meanThickness() < 2 * h_;
      }
    }
  if (pieces < 2 && !(exactStage && allExact && thinCutter))
    return;
  if (exactStage && allExact && cutters.empty())
    return;
  bool decided = false;
  std::string exactly;
  if (exactStage && allExact)
    if (const auto p = piecesAfter(*exact_[i], steps)) {
      if (p->significant >= 2) {
        decided = true;
        pieces = p->significant;
        exactly = "; exact: the certified tessellations after its " + std::to_string(cutters.size()) +
                  " cutter(s) leave " + std::to_string(p->significant) + " pieces (CGAL corefinement)";
      } else if (p->ambiguous == 0) {
        return; // one piece: a layer thinner than the voxels joins them
      }
    }
  if (voxelPieces < 2 && !decided)
    return; // only a thin cutter raised the question, and the exact stage did not confirm it
  Violation v = base(i, ViolationKind::Splitting, Stage::Interaction,
                     verdictOf(decided, "voxels: its material falls into " + std::to_string(voxelPieces) +
                                            (voxelPieces == 1 ? " piece" : " pieces") + exactly));
  v.cells = mine;
  v.bbox = bounds_[i];
  v.message = sf(i) + " has been split into " + std::to_string(pieces) + " separate pieces";
  out.push_back(std::move(v));
}

} // namespace semform::validity::detail
