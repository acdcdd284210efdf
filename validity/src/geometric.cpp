// Geometric interaction: a blind subtractive feature whose depth no longer matches the material it is in.

#include "check_run.h"

namespace semform::validity::detail {

void Run::geometric(std::size_t i, std::vector<Violation>& out) const {
  const FeatureClass& c = *cls_[i];
  const SolvedFeature& f = feat(i);
  if (c.nature != Nature::Subtractive || c.shape.kind != ShapeDef::Kind::Extrude || !c.shape.distance || !o_.exact ||
      !exact_[i])
    return;
  const std::string param = c.shape.distance->text();
  double depth = -1;
  for (const auto& [n, v] : f.parameters)
    if (n == param)
      depth = v;
  if (depth <= 0)
    return;
  const Vec3 o = f.frame.translation();
  const Vec3 d = (f.frame.linear() * c.shape.direction).normalized();
  // Where the material (without this feature) begins along the axis.
  const int steps = std::max(16, static_cast<int>(std::ceil(depth / (2 * tol_))));
  double t0 = -1;
  for (int k = 0; k <= steps; ++k) {
    const double t = depth * k / steps;
    if (materialExact(o + t * d + eps_ * d, i, i)) {
      t0 = t;
      break;
    }
  }
  if (t0 < 0)
    return; // no material at all along the axis: another interaction's business
  if (t0 <= tol_)
    return;
  Violation v = base(i, ViolationKind::Geometric, Stage::Interaction,
                     Verdict::exact("exact: the material starts " + fmt(t0) + " along the axis"));
  v.location = o + t0 * d;
  v.message = sf(i) + ": its " + param + " is " + fmt(depth) + " but it is only " + fmt(depth - t0) +
              " deep in the material (the material starts " + fmt(t0) + " below its entrance)";
  out.push_back(std::move(v));
}

} // namespace semform::validity::detail
