// Disconnection: material cut off from the base feature.

#include "check_run.h"

namespace semform::validity::detail {

bool Run::connectedToBaseExactly(std::size_t f) const {
  if (f == 0)
    return true;
  if (exact_.empty() || !exact_[0] || !exact_[f] || !additive_[f])
    return false;
  const auto touch = [&](std::size_t a, std::size_t b) {
    if (!bounds_[a].meets(bounds_[b], tol_))
      return false;
    // The smaller feature's samples first: its contact is a larger share of its faces.
    if ((bounds_[b].hi - bounds_[b].lo).norm() < (bounds_[a].hi - bounds_[a].lo).norm())
      std::swap(a, b);
    for (const int pass : {0, 1})
      for (auto [x, y] : {std::pair{a, b}, std::pair{b, a}}) {
        const std::vector<std::size_t> other{y};
        for (const auto& bf : feat(x).brep.faces()) {
          const SampleList probed = probes(x, bf, pass, &other);
          for (const Sample& s : *probed)
            if ((exact_[y]->contains(s.p) || within(*exact_[y], s.p, tol_ + exact_[y]->errorBound())) &&
                materialExact(s.p - eps_ * s.n, x) && materialExact(s.p + eps_ * s.n, x))
              return true; // a contact with material on both sides (no later cut removed it)
        }
      }
    return false;
  };
  std::vector<char> reached(exact_.size(), 0);
  std::vector<std::size_t> stack{f};
  reached[f] = 1;
  while (!stack.empty()) {
    const std::size_t g = stack.back();
    stack.pop_back();
    for (std::size_t k : near_[g]) {
      if (reached[k] || !exact_[k] || (k != 0 && !additive_[k]) || !touch(g, k))
        continue;
      if (k == 0)
        return true;
      reached[k] = 1;
      stack.push_back(k);
    }
  }
  return false;
}

void Run::disconnection(std::size_t i, std::vector<Violation>& out) const {
  if (i == 0)
    return; // the base itself
  const int fi = static_cast<int>(i);
  std::vector<int> loose;
  nurbs::Box3 box;
  for (const auto& cell : cm_->cells())
    if (cell.material && std::binary_search(cell.owners.begin(), cell.owners.end(), fi) &&
        !baseGroup_[static_cast<std::size_t>(materialGroup_[static_cast<std::size_t>(cell.id)])]) {
      loose.push_back(cell.id);
      box.extend(cell.bounds.lo);
      box.extend(cell.bounds.hi);
    }
  const bool voxelSays = !loose.empty();
  bool decided = false;
  bool report = voxelSays;
  std::string evidence = voxelSays ? "voxels: " + std::to_string(loose.size()) + " material cell(s) apart from the base"
                                   : "voxels: connected to the base";
  if (o_.exact && exact_[i] && exact_[0]) {
    const bool linked = connectedToBaseExactly(i);
    evidence += linked ? "; exact: it touches or overlaps features connected to the base"
                       : "; exact: no chain of touching or overlapping features reaches the base";
    report = !linked;
    decided = true;
  }
  if (!report)
    return;
  Violation v = base(i, ViolationKind::Disconnection, Stage::Interaction, verdictOf(decided, evidence));
  v.cells = loose;
  if (!box.empty())
    v.bbox = box;
  else
    v.bbox = bounds_[i];
  v.message = sf(i) + " is not connected to the material of the base feature " + feat(0).id;
  out.push_back(std::move(v));
}

} // namespace semform::validity::detail
