// Closure: a subtractive feature whose void no longer opens to the outside (voxel candidates, decided exactly).

#include "check_run.h"

namespace semform::validity::detail {

void Run::groupCells() {
  voidGroup_ = cellGroups(false, &voidOpen_);
  std::vector<char> unused;
  materialGroup_ = cellGroups(true, &unused);
  baseGroup_.assign(unused.size(), 0);
  for (const auto& cell : cm_->cells())
    if (cell.material && cell.owners.front() == 0)
      baseGroup_[static_cast<std::size_t>(materialGroup_[static_cast<std::size_t>(cell.id)])] = 1;
}

std::vector<int> Run::cellGroups(bool material, std::vector<char>* open) const {
  const auto& cs = cm_->cells();
  std::vector<int> g(cs.size(), -1);
  int next = 0;
  for (std::size_t s = 0; s < cs.size(); ++s) {
    if (cs[s].material != material || g[s] >= 0)
      continue;
    std::vector<std::size_t> stack{s};
    g[s] = next;
    bool touches = false;
    while (!stack.empty()) {
      const std::size_t c = stack.back();
      stack.pop_back();
      touches = touches || cs[c].touchesOutside;
      for (int n : cs[c].neighbours) {
        const auto ni = static_cast<std::size_t>(n);
        if (cs[ni].material == material && g[ni] < 0) {
          g[ni] = next;
          stack.push_back(ni);
        }
      }
    }
    open->push_back(touches ? 1 : 0);
    ++next;
  }
  return g;
}

bool Run::voidOpenExactly(std::size_t f) const {
  std::call_once(openOnce_, [&] {
    const std::size_t n = exact_.size();
    std::vector<char> opens(n, 0);
    // Called from inside the interaction loop: isolated, so that a thread
    // waiting here cannot pick up another outer iteration and re-enter
    // this call_once (a deadlock oneTBB's work-isolation guide warns of).
    tbb::this_task_arena::isolate([&] {
      tbb::parallel_for(std::size_t{0}, n, [&](std::size_t g) {
        if (additive_[g] || !exact_[g])
          return;
        for (const int pass : {0, 1})
          for (const auto& bf : feat(g).brep.faces()) {
            const SampleList probed = probes(g, bf, pass);
            for (const Sample& s : *probed)
              if (!insideAnyAdditive(s.p + eps_ * s.n, g)) {
                opens[g] = 1;
                return;
              }
          }
      });
    });
    const auto overlap = [&](std::size_t a, std::size_t b) {
      if (!bounds_[a].meets(bounds_[b], tol_))
        return false;
      for (const int pass : {0, 1})
        for (auto [x, y] : {std::pair{a, b}, std::pair{b, a}}) {
          const std::vector<std::size_t> other{y};
          for (const auto& bf : feat(x).brep.faces()) {
            const SampleList probed = probes(x, bf, pass, &other);
            for (const Sample& s : *probed)
              if (exact_[y]->contains(s.p - eps_ * s.n) || exact_[y]->contains(s.p + eps_ * s.n))
                return true; // overlapping, or touching along a face
          }
        }
      return false;
    };
    openVoid_.assign(n, 0);
    std::vector<char> seen(n, 0);
    for (std::size_t start = 0; start < n; ++start) {
      if (seen[start] || additive_[start] || !exact_[start])
        continue;
      std::vector<std::size_t> comp, stack{start};
      seen[start] = 1;
      bool open = false;
      while (!stack.empty()) {
        const std::size_t g = stack.back();
        stack.pop_back();
        comp.push_back(g);
        open = open || opens[g];
        for (std::size_t k : near_[g])
          if (!seen[k] && !additive_[k] && exact_[k] && overlap(g, k)) {
            seen[k] = 1;
            stack.push_back(k);
          }
      }
      for (std::size_t g : comp)
        openVoid_[g] = open ? 1 : 0;
    }
  });
  return openVoid_[f] != 0;
}

void Run::closure(std::size_t i, std::vector<Violation>& out) const {
  const int fi = static_cast<int>(i);
  std::vector<int> closed;
  double vol = 0;
  nurbs::Box3 box;
  for (const auto& cell : cm_->cells())
    if (!cell.material && std::binary_search(cell.owners.begin(), cell.owners.end(), fi) &&
        !voidOpen_[static_cast<std::size_t>(voidGroup_[static_cast<std::size_t>(cell.id)])]) {
      closed.push_back(cell.id);
      vol += cell.volume;
      box.extend(cell.bounds.lo);
      box.extend(cell.bounds.hi);
    }
  if (closed.empty())
    return;
  const bool exact = o_.exact && exact_[i];
  if (exact && voidOpenExactly(i))
    return; // a passage thinner than the voxels keeps it open
  Violation v =
      base(i, ViolationKind::Closure, Stage::Interaction,
           verdictOf(exact, fmt(vol) + " " + doc_.units + "³ of void in " + std::to_string(closed.size()) +
                                " cell(s) not connected to the outside" +
                                (exact ? "; exact: no face of it or of the voids it meets opens outside" : "")));
  v.cells = closed;
  v.bbox = box;
  v.message = sf(i) + ": its void is closed inside the model (" + fmt(vol) + " " + doc_.units +
              "³ not connected to the outside)";
  out.push_back(std::move(v));
}

} // namespace semform::validity::detail
