// Material at a point: from the cellular model (voxels) or on the exact solids, and where the voxels cannot be trusted.

#include "check_run.h"
#include "semform/nurbs/hash.h"

namespace semform::validity::detail {

bool Run::materialVoxel(const Vec3& q) const {
  const int c = cm_->cellAt(q);
  return c >= 0 && cm_->cells()[static_cast<std::size_t>(c)].material;
}

bool Run::materialExact(const Vec3& q, std::size_t f, std::size_t skip) const {
  bool m = false;
  for (std::size_t g : near_[f]) // in precedence order
    if (g != skip && exact_[g] && bounds_[g].contains(q, tol_) && exact_[g]->contains(q))
      m = additive_[g];
  return m;
}

bool Run::judgedMaterial(const Vec3& q, std::size_t f) const {
  JudgedPoints* jp = judged_.empty() ? nullptr : judged_[f];
  if (!jp)
    return materialExact(q, f);
  // The solids that can contain q, in the order materialExact asks them:
  // their shapes, natures and order decide the answer.
  nurbs::Hasher sig;
  sig.word(judgedSeed_);
  for (std::size_t g : near_[f])
    if (exact_[g] && bounds_[g].contains(q, tol_))
      sig.word(g).word(exactFingerprint_[g]).word(additive_[g] ? 1 : 2);
  const std::uint64_t signature = sig.value();
  const PointKey key{q.x(), q.y(), q.z()};
  if (const auto it = jp->current.find(key); it != jp->current.end() && it->second.signature == signature)
    return it->second.material;
  if (const auto it = jp->previous.find(key); it != jp->previous.end() && it->second.signature == signature) {
    jp->current[key] = it->second;
    return it->second.material;
  }
  const bool m = materialExact(q, f);
  jp->current[key] = {signature, m};
  return m;
}

bool Run::insideAnyAdditive(const Vec3& q, std::size_t f) const {
  for (std::size_t g : near_[f])
    if (additive_[g] && exact_[g] && bounds_[g].contains(q, tol_) && exact_[g]->contains(q))
      return true;
  return false;
}

bool Run::nearOtherSurface(const Vec3& p, std::size_t f) const {
  const double margin = o_.tolerances.nearSurfaceVoxels * h_;
  for (std::size_t g : near_[f])
    if (g != f && bounds_[g].contains(p, margin) &&
        (exact_[g] ? exact_[g]->near(p, margin) : std::abs(inputs_[g].levelSet.distance(p)) < margin))
      return true;
  return false;
}

} // namespace semform::validity::detail
