// Splitting: a feature cut into pieces by others (a neck thinner than a voxel decided exactly).

#include "check_run.h"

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
  if (mine.size() < 2)
    return;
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
  if (pieces < 2)
    return;
  // Exactly: only later subtractive features can cut the feature apart
  // (its own B-rep is one solid, and additive features add material).
  // Look just beyond their faces for the feature's material that no voxel
  // of its pieces is near (a layer thinner than h that may still join
  // them). None of its material against any cutter (or no cutter near):
  // nothing cuts it, the pieces are the voxels' (a neck thinner than h).
  // "exact" only when every cutter was examined on its exact solid.
  bool decided = false;
  if (o_.exact && exact_[i]) {
    bool allExact = true;
    std::size_t examined = 0;
    const auto inMine = [&](const Vec3& q) {
      const int c = cm_->cellAt(q);
      return c >= 0 && std::binary_search(mine.begin(), mine.end(), c);
    };
    for (std::size_t g : near_[i]) {
      if (g <= i || additive_[g])
        continue;
      if (!exact_[g]) {
        allExact = false;
        continue;
      }
      // The cutter's faces by regions, refined where the feature's own surface crosses them.
      const std::vector<std::size_t> self{i};
      for (const auto& bf : feat(g).brep.faces())
        for (const Sample& s : probes(g, bf, 1, &self)) {
          const Vec3 q = s.p + eps_ * s.n;
          if (!bounds_[i].contains(q) || !exact_[i]->contains(q) || !materialExact(q, i))
            continue;
          ++examined;
          // Next to one of its pieces (within a voxel, any direction)?
          bool attached = false;
          for (int dx = -1; dx <= 1 && !attached; ++dx)
            for (int dy = -1; dy <= 1 && !attached; ++dy)
              for (int dz = -1; dz <= 1 && !attached; ++dz)
                attached = inMine(q + h_ * Vec3(dx, dy, dz));
          if (!attached)
            return; // a layer of it the voxels do not see, away from the pieces: it may join them
        }
    }
    if (allExact && examined == 0)
      return;
    decided = allExact;
  }
  Violation v =
      base(i, ViolationKind::Splitting, Stage::Interaction,
           verdictOf(decided, "voxels: its material falls into " + std::to_string(pieces) + " pieces" +
                                  (decided ? "; exact: no layer of it thinner than the voxels joins them" : "")));
  v.cells = mine;
  v.bbox = bounds_[i];
  v.message = sf(i) + " has been split into " + std::to_string(pieces) + " separate pieces";
  out.push_back(std::move(v));
}

} // namespace semform::validity::detail
