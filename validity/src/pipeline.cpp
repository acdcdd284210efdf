// DESIGN.md §1 for one operation: dependency analysis, interaction scope,
// solving, checks, commit or recovery (with hints).

#include "checker_internal.h"
#include "semform/nurbs/hash.h"

#include <algorithm>
#include <cmath>
#include <set>

namespace semform::validity {

namespace {

nurbs::Box3 boundsOf(const FeatureModel& m, const std::string& id) {
  const SolvedFeature* f = m.find(id);
  return f ? f->brep.controlBounds() : nurbs::Box3{};
}

/// Features an operation changes directly (before its dependents).
std::vector<std::string> touched(const FeatureModel& before, const Operation& op) {
  switch (op.kind) {
  case Operation::Kind::Modify:
  case Operation::Kind::Remove: return {op.feature};
  case Operation::Kind::Add: return {op.added->id};
  case Operation::Kind::Group: {
    std::vector<std::string> out;
    for (const Operation& o : op.ops)
      for (auto& id : touched(before, o))
        out.push_back(std::move(id));
    return out;
  }
  case Operation::Kind::AddConstraint:
  case Operation::Kind::RemoveConstraint: {
    if (op.constraint)
      return featuresOf(*op.constraint);
    for (const auto& c : before.document().modelConstraints)
      if (c.id == op.constraintId)
        return featuresOf(c);
    return {};
  }
  }
  return {};
}

/// The model after `op` with parameter `param` of the modified feature set to `x`.
Operation withValue(const Operation& op, const std::string& param, double x) {
  Operation o = op;
  for (auto& [n, v] : o.params)
    if (n == param)
      v = x;
  return o;
}

} // namespace

std::vector<std::string> interactionScope(const FeatureModel& before, const FeatureModel& after, const Operation& op,
                                          const CheckOptions& options) {
  std::set<std::string> changed;
  for (const auto& id : touched(before, op)) {
    changed.insert(id);
    for (const auto& d : after.dependents(id))
      changed.insert(d);
  }
  // Features whose B-rep changed (dependents re-solved, constraints moved).
  for (const auto& f : after.features()) {
    const SolvedFeature* old = before.find(f.id);
    if (!old || brepFingerprint(old->brep) != brepFingerprint(f.brep))
      changed.insert(f.id);
  }
  // One voxel size per run: the checks' own.
  const double h = after.document().sampling.effectiveVoxelSize(options.voxelSize);
  const double grow = h * options.tolerances.neighbourVoxels;
  std::vector<nurbs::Box3> regions;
  for (const auto& id : changed) {
    regions.push_back(boundsOf(before, id));
    regions.push_back(boundsOf(after, id));
  }
  std::vector<std::string> out;
  for (const auto& f : after.features()) {
    bool in = changed.count(f.id) > 0;
    const nurbs::Box3 b = f.brep.controlBounds();
    for (const auto& r : regions)
      in = in || b.meets(r, grow);
    if (in)
      out.push_back(f.id);
  }
  return out;
}

Report checkDocument(const ModelDocument& doc, Checker& checker) {
  try {
    const FeatureModel m(doc);
    return checker.check(m);
  } catch (const FeatureError& e) {
    Report r;
    r.violations = documentParameterViolations(doc);
    r.violations.push_back(fromFeatureError(doc, e));
    return r;
  }
}

namespace {

/// The operation run through the pipeline without hints: the new model
/// when it solved, and its violations.
struct Trial {
  std::shared_ptr<const FeatureModel> model;
  Report report;
  /// Refused on the document alone (a parameter out of its range, a
  /// relation broken): no geometry was checked.
  bool documentOnly = false;
};

Trial trial(const FeatureModel& before, const Operation& op, Checker& checker, bool accept = false) {
  Trial t;
  // 1–4: what needs no geometry (document_check.cpp).
  DocumentTrial d = tryOnDocument(before, op, accept);
  t.model = std::move(d.model);
  t.report = std::move(d.report);
  t.documentOnly = d.documentOnly;
  if (!t.report.valid() || !t.model)
    return t;
  // 2, 5–9. The checks over the interaction scope.
  t.report = checker.check(*t.model, interactionScope(before, *t.model, op, checker.options()));
  return t;
}

/// The interval of `param` around its current value in which the operation
/// keeps the model valid: bisection towards the refused value, bracketing
/// (doubling steps) then bisection on the other side, each probe a full
/// pipeline run; ends accurate to the model tolerance, each end valid.
std::optional<std::pair<double, double>> validInterval(const FeatureModel& before, const Operation& op,
                                                       const std::string& param, double current, double refused,
                                                       Checker& checker, const std::atomic<bool>* cancel) {
  const double tol = before.document().sampling.effectiveTolerance();
  const SolvedFeature* sf = before.find(op.feature);
  const FeatureClass* c = before.document().findClass(sf->className);
  double lo = -1e300, hi = 1e300;
  for (const auto& p : c->parameters)
    if (p.name == param && p.range)
      lo = p.range->first, hi = p.range->second;
  const auto valid = [&](double x) {
    if (cancel && cancel->load())
      throw Stopped();
    try {
      return trial(before, withValue(op, param, x), checker).report.valid();
    } catch (const InputError&) {
      return false;
    }
  };
  if (!valid(current))
    return std::nullopt;
  // Bisection on the grid of multiples of the tolerance: the last valid grid
  // value before validity ends, the same whatever value was refused beyond
  // it (a bisection between the current and the refused value would end
  // anywhere within a tolerance of the boundary); `good` when no grid value
  // between it and `bad` is valid.
  const auto bisect = [&](double good, double bad) {
    const double s = bad > good ? 1.0 : -1.0;
    const double g0 = s * good / tol, b0 = s * bad / tol; // increasing towards bad
    if (!(std::abs(g0) < 4e15 && std::abs(b0) < 4e15))
      return good;                                       // beyond what a grid can index
    auto gl = static_cast<long long>(std::ceil(g0)) - 1; // valid (stands for `good`)
    auto gh = static_cast<long long>(std::ceil(b0));     // at or beyond `bad`: invalid
    if (static_cast<double>(gl + 1) == g0)
      ++gl; // good is on the grid
    bool moved = static_cast<double>(gl) == g0;
    while (gh - gl > 1) {
      const long long mid = gl + (gh - gl) / 2;
      if (valid(s * static_cast<double>(mid) * tol)) {
        gl = mid;
        moved = true;
      } else {
        gh = mid;
      }
    }
    return moved ? s * static_cast<double>(gl) * tol : good;
  };
  const double dir = refused > current ? 1.0 : -1.0;
  const double towards = bisect(current, refused);
  // The other side: double the step until invalid or past the range.
  double step = std::max(std::abs(refused - current), 4 * tol), good = current, away = current;
  bool bounded = false;
  for (int k = 0; k < 20; ++k) {
    const double x = current - dir * step;
    const double clamped = std::clamp(x, lo, hi);
    if (!valid(clamped)) {
      away = bisect(good, clamped);
      bounded = true;
      break;
    }
    good = clamped;
    if (clamped != x)
      break; // the range end is valid
    step *= 2;
  }
  if (!bounded)
    away = good;
  // The ends as a person would type them: at least the model tolerance
  // inside a bisection's end (where validity ends), on the coarsest decimal
  // grid that gives up at most 2 % of the side of the interval it rounds,
  // and checked valid (else a finer grid; else the bisection's own end).
  // The class's range ends and the current value are kept as they are.
  const auto settle = [&](double edge, bool bisected) {
    if (!bisected || edge == current)
      return edge;
    const double side = std::abs(edge - current);
    const double inward = edge > current ? -1.0 : 1.0;
    const double target = edge + inward * tol;
    if ((target - current) * (edge - current) <= 0)
      return edge; // no room inside: the bisection's valid end
    double grid = std::pow(10.0, std::floor(std::log10(std::max(0.02 * side, tol)))); // never finer than tol
    for (int k = 0; k < 8; ++k, grid /= 10) {
      const double x = inward < 0 ? std::floor(target / grid) * grid : std::ceil(target / grid) * grid;
      const double typed = std::stod(shortNumber(x)); // no 21.900000000000002
      if ((typed - current) * (edge - current) <= 0 || std::abs(typed - current) > side)
        continue;
      if (valid(typed))
        return typed;
    }
    return edge;
  };
  const double towardsEnd = settle(towards, true);
  const double awayEnd = settle(away, bounded);
  return dir > 0 ? std::make_pair(awayEnd, towardsEnd) : std::make_pair(towardsEnd, awayEnd);
}

} // namespace

EditOutcome applyOperation(const std::shared_ptr<const FeatureModel>& model, const Operation& op, Checker& checker,
                           bool accept, const std::atomic<bool>* cancel) {
  EditOutcome out;
  out.model = model;
  Trial t = trial(*model, op, checker, accept);
  out.report = std::move(t.report);
  if (out.report.valid()) {
    out.model = t.model;
    out.committed = true;
    return out;
  }
  prefixWithOperation(out.report, model->document(), op);
  // 10. Recovery: hints for the parameters this operation changed (not for
  // an edit the document alone refused: its violations carry their ranges,
  // and searching an interval would run the geometric checks it skipped).
  if (checker.options().hints && op.kind == Operation::Kind::Modify && !t.documentOnly) {
    const SolvedFeature* sf = model->find(op.feature);
    for (const auto& [param, value] : op.params) {
      double current = value;
      for (const auto& [n, v] : sf->parameters)
        if (n == param)
          current = v;
      if (current == value)
        continue;
      const auto iv = validInterval(*model, op, param, current, value, checker, cancel);
      if (!iv)
        continue;
      Hint h{"set_parameter", op.feature, param, *iv, "", {}};
      for (auto& v : out.report.violations)
        v.hints.insert(v.hints.begin(), h);
    }
  }
  if (accept && t.model) {
    out.model = t.model;
    out.committed = true;
  }
  return out;
}

std::uint64_t modelStateHash(const FeatureModel& model) {
  nurbs::Hasher h;
  h.text(modelToJson(model.document()).dump());
  for (const auto& f : model.features())
    h.word(brepFingerprint(f.brep));
  return h.value();
}

} // namespace semform::validity
