// Volume clearance: a feature whose volume is (partly) filled or emptied by others, and layers thinner than a voxel.

#include "check_run.h"

namespace semform::validity::detail {

void Run::volumeClearance(std::size_t i, std::vector<Violation>& out) const {
  const int fi = static_cast<int>(i);
  double vol = 0;
  std::vector<int> cells;
  std::set<std::string> fillers;
  for (const auto& cell : cm_->cells())
    if (cell.material && std::binary_search(cell.owners.begin(), cell.owners.end(), fi)) {
      vol += cell.volume;
      cells.push_back(cell.id);
      fillers.insert(feat(static_cast<std::size_t>(cell.owners.back())).id);
    }
  if (cells.empty()) {
    thinVolumeClearance(i, out);
    return;
  }
  nurbs::Box3 box;
  bool confirmed = !o_.exact || !exact_[i];
  for (int c : cells) {
    const auto& b = cm_->cells()[static_cast<std::size_t>(c)].bounds;
    box.extend(b.lo);
    box.extend(b.hi);
    if (!confirmed)
      for (const Vec3& p : pointsInCell(c))
        if (exact_[i]->contains(p) && materialExact(p, i)) {
          confirmed = true;
          break;
        }
  }
  if (!confirmed)
    return; // the voxels overlapped, the exact solids do not
  const bool exactly = o_.exact && exact_[i];
  Violation v =
      base(i, ViolationKind::VolumeClearance, Stage::Interaction,
           verdictOf(exactly, fmt(vol) + " " + doc_.units + "³ of material in " + std::to_string(cells.size()) +
                                  " cell(s)" + (exactly ? "; exact: material at points of it" : "")));
  v.cells = cells;
  v.bbox = box;
  std::string by;
  for (const auto& s : fillers)
    by += (by.empty() ? "" : ", ") + s;
  v.message =
      sf(i) + ": part of its volume (" + fmt(vol) + " " + doc_.units + "³) is filled with material again by " + by;
  out.push_back(std::move(v));
}

void Run::thinVolumeClearance(std::size_t i, std::vector<Violation>& out) const {
  if (!o_.exact || !exact_[i])
    return;
  nurbs::Box3 box;
  std::set<std::string> fillers;
  for (std::size_t g : near_[i]) {
    if (g <= i || !additive_[g] || !exact_[g] || !bounds_[g].meets(bounds_[i], tol_))
      continue;
    for (auto [x, y] : {std::pair{g, i}, std::pair{i, g}}) {
      const std::vector<std::size_t> other{y}; // x's faces refined where y's surface crosses them
      for (const auto& bf : feat(x).brep.faces()) {
        const SampleList probed = probes(x, bf, 1, &other);
        for (const Sample& s : *probed) {
          const Vec3 q = s.p - eps_ * s.n; // just inside x
          if (exact_[y]->contains(q) && materialExact(q, i)) {
            box.extend(q);
            fillers.insert(feat(g).id);
          }
        }
      }
    }
  }
  if (box.empty())
    return;
  Violation v = base(i, ViolationKind::VolumeClearance, Stage::Interaction,
                     Verdict::exact("voxels: no material cell in it; exact: material inside it near " +
                                    fmtPoint(0.5 * (box.lo + box.hi))));
  v.bbox = box;
  std::string by;
  for (const auto& f : fillers)
    by += (by.empty() ? "" : ", ") + f;
  v.message = sf(i) + ": part of its volume is filled with material again by " + by +
              " (a layer thinner than the voxels, around " + fmtPoint(0.5 * (box.lo + box.hi)) + ")";
  out.push_back(std::move(v));
}

} // namespace semform::validity::detail
