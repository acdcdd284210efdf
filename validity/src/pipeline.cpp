// DESIGN.md §1 for one operation: dependency analysis, interaction scope,
// solving, checks, commit or recovery (with hints).

#include "checker_internal.h"
#include "semform/nurbs/hash.h"

#include <algorithm>
#include <cmath>
#include <set>

namespace semform::validity {

namespace {

Violation fromFeatureError(const ModelDocument& doc, const FeatureError& e) {
  const Stage stage = stageFromName(e.stage());
  // The solver's own failure: decided on the exact geometry by definition.
  Violation v = makeViolation(stage == Stage::ModelConstraint ? ViolationKind::ModelConstraint : ViolationKind::Solver,
                              stage, Verdict::exact());
  v.feature = e.feature();
  const int i = doc.featureIndex(e.feature());
  if (i >= 0)
    v.className = doc.features[static_cast<std::size_t>(i)].className;
  v.constraints = e.constraints();
  v.message = e.feature() + (v.className.empty() ? "" : " (" + v.className + ")") + ": " + e.message();
  return v;
}

/// Parameter ranges and algebraic relations read from the document alone,
/// for models that did not solve (the checker's own checks need a solved model).
std::vector<Violation> documentParameterViolations(const ModelDocument& doc, const std::string& only = "") {
  std::vector<Violation> out;
  for (const auto& f : doc.features)
    if (const FeatureClass* c = doc.findClass(f.className); c && (only.empty() || f.id == only)) {
      auto v = parameterViolations(*c, f.id, parameterValues(*c, f.params));
      out.insert(out.end(), v.begin(), v.end());
    }
  return out;
}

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
  const double h = options.voxelSize > 0 ? options.voxelSize : after.document().sampling.voxelSize;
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

Trial trial(const FeatureModel& before, const Operation& op, Checker& checker) {
  Trial t;
  // 1. Dependency analysis: a removal must not orphan dependents.
  if (op.kind == Operation::Kind::Remove && before.find(op.feature)) {
    const auto deps = before.dependents(op.feature);
    const auto cons = before.constraintsOn(op.feature);
    if (!deps.empty() || !cons.empty()) {
      Violation v = makeViolation(ViolationKind::Topologic, Stage::Dependency, Verdict::exact());
      v.feature = op.feature;
      v.className = before.find(op.feature)->className;
      v.constraints = cons;
      std::string list;
      for (const auto& d : deps)
        list += (list.empty() ? "" : ", ") + d;
      v.message = op.feature + " cannot be removed: " + (deps.empty() ? std::string() : list + " depend(s) on it") +
                  (deps.empty() || cons.empty() ? "" : "; ") +
                  (cons.empty() ? std::string() : std::to_string(cons.size()) + " model constraint(s) refer to it");
      if (!deps.empty())
        v.hints.push_back({"remove_dependents", op.feature, "", std::nullopt, "", deps});
      t.report.violations.push_back(std::move(v));
      return t;
    }
  }
  // 2a. The cheapest checks first: parameter ranges and relations, read
  // from the edited document. A typo (350 for a radius whose range is
  // [0.2, 20]) is refused once solved, before anything is sampled; it is
  // still solved, so that an accepted edit keeps it.
  std::vector<Violation> onDocument;
  if (op.kind == Operation::Kind::Modify || op.kind == Operation::Kind::Add) {
    ModelDocument d = before.document();
    applyToDocument(d, op);
    onDocument = documentParameterViolations(d, op.kind == Operation::Kind::Add ? op.added->id : op.feature);
  }
  t.documentOnly = !onDocument.empty();
  // 3–4. Solving and shape (FeatureError: a violation; DocumentError: bad input, thrown on).
  try {
    t.model = std::make_shared<const FeatureModel>(before.apply(op));
  } catch (const FeatureError& e) {
    t.report.violations = std::move(onDocument); // the parameters the operation set may be out of range too
    t.report.violations.push_back(fromFeatureError(before.document(), e));
    return t;
  }
  if (t.documentOnly) {
    t.report.violations = std::move(onDocument);
    return t;
  }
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
                                                       Checker& checker) {
  const double tol = before.document().sampling.effectiveTolerance();
  const SolvedFeature* sf = before.find(op.feature);
  const FeatureClass* c = before.document().findClass(sf->className);
  double lo = -1e300, hi = 1e300;
  for (const auto& p : c->parameters)
    if (p.name == param && p.range)
      lo = p.range->first, hi = p.range->second;
  const auto valid = [&](double x) {
    try {
      return trial(before, withValue(op, param, x), checker).report.valid();
    } catch (const InputError&) {
      return false;
    }
  };
  if (!valid(current))
    return std::nullopt;
  const auto bisect = [&](double good, double bad) {
    for (int k = 0; k < 60 && std::abs(bad - good) > tol; ++k) {
      const double mid = 0.5 * (good + bad);
      (valid(mid) ? good : bad) = mid;
    }
    return good;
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
  return dir > 0 ? std::make_pair(away, towards) : std::make_pair(towards, away);
}

} // namespace

namespace {
std::string describeOperation(const FeatureModel& m, const Operation& op) {
  switch (op.kind) {
  case Operation::Kind::Modify: {
    std::string s;
    const SolvedFeature* f = m.find(op.feature);
    for (const auto& [n, v] : op.params) {
      std::string before = "?";
      if (f)
        for (const auto& [k, x] : f->parameters)
          if (k == n)
            before = shortNumber(x);
      s += (s.empty() ? "" : ", ") + op.feature + "." + n + " " + before + " -> " + shortNumber(v);
    }
    return "after " + s;
  }
  case Operation::Kind::Add: return "after adding " + op.added->id + " (" + op.added->className + ")";
  case Operation::Kind::Remove: return "removing " + op.feature;
  case Operation::Kind::AddConstraint: return "after adding model constraint " + op.constraint->id;
  case Operation::Kind::RemoveConstraint: return "after removing model constraint " + op.constraintId;
  }
  return "";
}
} // namespace

EditOutcome applyOperation(const std::shared_ptr<const FeatureModel>& model, const Operation& op, Checker& checker,
                           bool accept) {
  EditOutcome out;
  out.model = model;
  Trial t = trial(*model, op, checker);
  out.report = std::move(t.report);
  if (out.report.valid()) {
    out.model = t.model;
    out.committed = true;
    return out;
  }
  // Say what changed, in front of each message.
  const std::string what = describeOperation(*model, op);
  for (auto& v : out.report.violations)
    v.message = what + ": " + v.message;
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
      const auto iv = validInterval(*model, op, param, current, value, checker);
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
