// The stages of DESIGN.md §1 that need no geometry (document_check.h):
// kernel/ and nurbs/ only, so that the command line can run them without
// loading the voxel engine.

#include "semform/validity/document_check.h"

#include "semform/nurbs/error.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <optional>

namespace semform::validity {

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

std::vector<Violation> documentParameterViolations(const ModelDocument& doc, const std::string& only) {
  std::vector<Violation> out;
  for (const auto& f : doc.features)
    if (const FeatureClass* c = doc.findClass(f.className); c && (only.empty() || f.id == only)) {
      auto v = parameterViolations(*c, f.id, parameterValues(*c, f.params));
      out.insert(out.end(), v.begin(), v.end());
    }
  return out;
}

std::string shortNumber(double v) {
  return formatNumber(v, 6);
}

namespace {

/// The values of parameter k within its range for which every relation of
/// the class holds (the others as they are): the run of them nearest the
/// current value, its ends found by bisection to 1e-12 of the range; nullopt
/// when there is none. Parameter arithmetic only: the relations are cheap
/// to evaluate, unlike the geometry.
std::optional<std::pair<double, double>> relationInterval(const FeatureClass& c, std::vector<double> values,
                                                          std::size_t k) {
  const auto& p = c.parameters[k];
  if (!p.range)
    return std::nullopt;
  const double lo = p.range->first;
  const double hi = p.range->second;
  const double current = values[k];
  // Spans as wide as the doubles stay finite: points as lo·(1 − t) + hi·t,
  // midpoints as halves added, widths against the ends' magnitude.
  const double scale = 1e-12 * std::max({1.0, std::abs(lo), std::abs(hi)});
  const auto lerp = [&](double t) { return lo * (1 - t) + hi * t; };
  // Strictly (no tolerance but the equalities'): an offered end holds as it is.
  const auto holds = [&](double x) {
    values[k] = x;
    for (const Relation& r : c.algebraic)
      if (!r.holds(values.data(), r.kind() == Relation::Kind::Equal ? 1e-9 : 0.0))
        return false;
    return true;
  };
  const auto refine = [&](double good, double bad) { // good holds, bad does not: the last good value
    for (int it = 0; it < 200 && std::abs(0.5 * bad - 0.5 * good) > 0.5 * scale; ++it) {
      const double mid = 0.5 * good + 0.5 * bad;
      (holds(mid) ? good : bad) = mid;
    }
    // As a person would type it (ten significant digits), when that still holds.
    const double typed = std::stod(formatNumber(good, 10));
    return typed >= lo && typed <= hi && holds(typed) ? typed : good;
  };
  // An equality ties the parameter to one value: where its margin changes sign.
  for (const Relation& r : c.algebraic)
    if (r.kind() == Relation::Kind::Equal) {
      const auto slots = r.slots();
      if (std::find(slots.begin(), slots.end(), static_cast<int>(k)) == slots.end())
        continue;
      const auto margin = [&](double x) {
        values[k] = x;
        return r.margin(values.data());
      };
      constexpr int kSteps = 256;
      for (int i = 0; i < kSteps; ++i) {
        double a = lerp(static_cast<double>(i) / kSteps), b = lerp(static_cast<double>(i + 1) / kSteps);
        double ma = margin(a), mb = margin(b);
        if (!(ma * mb <= 0))
          continue;
        for (int it = 0; it < 200 && 0.5 * b - 0.5 * a > 0.5 * scale; ++it) {
          const double mid = 0.5 * a + 0.5 * b, mm = margin(mid);
          (mm * ma <= 0 ? b : a) = mid;
          if (mm * ma > 0)
            ma = mm;
        }
        const double x = std::abs(margin(a)) <= std::abs(margin(b)) ? a : b;
        if (std::isfinite(x) && holds(x))
          return std::make_pair(x, x);
      }
      return std::nullopt;
    }
  // Inequalities: the runs of holding values on a grid over the range, the
  // one nearest the current value, its ends refined.
  constexpr int kSteps = 512;
  std::optional<std::pair<double, double>> best;
  double bestDistance = std::numeric_limits<double>::infinity();
  int start = -1;
  const auto at = [&](int i) { return i == kSteps ? hi : lerp(static_cast<double>(i) / kSteps); };
  for (int i = 0; i <= kSteps + 1; ++i) {
    const bool ok = i <= kSteps && holds(at(i));
    if (ok && start < 0)
      start = i;
    if (!ok && start >= 0) {
      const double a = start == 0 ? lo : refine(at(start), at(start - 1));
      const double b = i - 1 == kSteps ? hi : refine(at(i - 1), at(i));
      const double d = current < a ? a - current : current > b ? current - b : 0;
      if (d < bestDistance && std::isfinite(a) && std::isfinite(b))
        bestDistance = d, best = std::make_pair(a, b);
      start = -1;
    }
  }
  return best;
}

} // namespace

std::vector<Violation> parameterViolations(const FeatureClass& c, const std::string& featureId,
                                           const std::vector<double>& values) {
  std::vector<Violation> out;
  const auto violation = [&](ViolationKind kind, Stage stage) {
    Violation v = makeViolation(kind, stage, Verdict::exact()); // parameter arithmetic
    v.feature = featureId;
    v.className = c.name;
    return v;
  };
  for (std::size_t k = 0; k < c.parameters.size() && k < values.size(); ++k) {
    const auto& p = c.parameters[k];
    if (!p.range || (values[k] >= p.range->first && values[k] <= p.range->second))
      continue;
    Violation v = violation(ViolationKind::Dimension, Stage::Dimension);
    v.message = featureId + " (" + c.name + "): " + p.name + " = " + shortNumber(values[k]) +
                " is outside its range [" + shortNumber(p.range->first) + ", " + shortNumber(p.range->second) + "]";
    // The declared range, not a checked interval: the range's end may itself
    // be invalid on this model, and checking it would cost the geometric
    // pipeline this stage exists to spare (docs/decisions.md).
    v.hints.push_back({"within_range", featureId, p.name, *p.range, "", {}});
    out.push_back(std::move(v));
  }
  for (const Relation& r : c.algebraic) {
    if (r.holds(values.data(), 1e-9))
      continue;
    Violation v = violation(ViolationKind::Algebraic, Stage::Algebraic);
    v.message = featureId + " (" + c.name + "): the relation " + r.text() + " fails (" +
                shortNumber(r.lhs().evaluate(values.data())) + " against " +
                shortNumber(r.rhs().evaluate(values.data())) + ")";
    // For each parameter of the relation, the values the class's relations
    // allow (the others as they are): allowed, not checked on the geometry.
    for (const int slot : r.slots())
      if (slot >= 0 && static_cast<std::size_t>(slot) < values.size())
        if (const auto iv = relationInterval(c, values, static_cast<std::size_t>(slot)))
          v.hints.push_back(
              {"within_range", featureId, c.parameters[static_cast<std::size_t>(slot)].name, *iv, "", {}});
    out.push_back(std::move(v));
  }
  return out;
}

std::string describeOperation(const ModelDocument& before, const Operation& op) {
  switch (op.kind) {
  case Operation::Kind::Modify: {
    // The values before: the document's, the class's defaults where it
    // gives none (what solving takes: SolvedFeature::parameters).
    std::vector<std::pair<std::string, double>> values;
    const int fi = before.featureIndex(op.feature);
    if (fi >= 0) {
      const FeatureInstance& f = before.features[static_cast<std::size_t>(fi)];
      if (const FeatureClass* c = before.findClass(f.className)) {
        const std::vector<double> v = parameterValues(*c, f.params);
        for (std::size_t k = 0; k < c->parameters.size() && k < v.size(); ++k)
          values.emplace_back(c->parameters[k].name, v[k]);
      }
    }
    std::string s;
    for (const auto& [n, v] : op.params) {
      std::string was = "?";
      for (const auto& [k, x] : values)
        if (k == n)
          was = shortNumber(x);
      s += (s.empty() ? "" : ", ") + op.feature + "." + n + " " + was + " -> " + shortNumber(v);
    }
    return "after " + s;
  }
  case Operation::Kind::Add: return "after adding " + op.added->id + " (" + op.added->className + ")";
  case Operation::Kind::Remove: return "removing " + op.feature;
  case Operation::Kind::AddConstraint: return "after adding model constraint " + op.constraint->id;
  case Operation::Kind::RemoveConstraint: return "after removing model constraint " + op.constraintId;
  case Operation::Kind::Group: {
    std::string s;
    for (const Operation& o : op.ops) {
      std::string d = describeOperation(before, o);
      if (d.rfind("after ", 0) == 0)
        d = d.substr(6);
      s += (s.empty() ? "" : "; ") + d;
    }
    return "after the group of " + std::to_string(op.ops.size()) + " operation(s) (" + s + ")";
  }
  }
  return "";
}

Violation modelConstraintViolation(const ModelDocument& doc, const ModelConstraint& mc, double lhs, double rhs) {
  Violation v = makeViolation(ViolationKind::ModelConstraint, Stage::ModelConstraint, Verdict::exact());
  v.constraints = {mc.id};
  v.message = "model constraint '" + mc.id + "' (" + mc.relationText + ") fails: " + formatNumber(lhs, 4) +
              " against " + formatNumber(rhs, 4);
  // The first feature it names.
  const std::string& t = mc.relationText;
  if (const auto dot = t.find('.'); dot != std::string::npos) {
    std::size_t s = dot;
    while (s > 0 && (std::isalnum(static_cast<unsigned char>(t[s - 1])) || t[s - 1] == '_' || t[s - 1] == '-'))
      --s;
    v.feature = t.substr(s, dot - s);
    if (const int fi = doc.featureIndex(v.feature); fi >= 0)
      v.className = doc.features[static_cast<std::size_t>(fi)].className;
  }
  return v;
}

namespace {

/// `feature.parameter` when `text` is that alone (spaces around allowed).
std::optional<std::pair<std::string, std::string>> singleReference(const std::string& text) {
  const auto b = text.find_first_not_of(' '), e = text.find_last_not_of(' ');
  if (b == std::string::npos)
    return std::nullopt;
  const std::string t = text.substr(b, e - b + 1);
  const auto dot = t.find('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == t.size())
    return std::nullopt;
  for (std::size_t k = 0; k < t.size(); ++k)
    if (k != dot && !(std::isalnum(static_cast<unsigned char>(t[k])) || t[k] == '_' || t[k] == '-'))
      return std::nullopt;
  return std::make_pair(t.substr(0, dot), t.substr(dot + 1));
}

/// The model constraints' relations over parameters (`hole_1.radius ==
/// hole_4.radius`) that name a feature in `set` or that the operation adds,
/// evaluated on the edited document `d` (each feature's values, its class's
/// defaults where it gives none): the broken ones, with the same message as
/// the checker's, and for an equality whose other side is one parameter the
/// operation leaves alone the hint to set it too, in the same group.
std::vector<Violation> modelRelationViolations(const ModelDocument& d, const std::vector<std::string>& set,
                                               const std::vector<Operation>& steps) {
  std::vector<Violation> out;
  const auto setByOperation = [&](const std::string& feature, const std::string& param) {
    for (const Operation& o : steps)
      if (o.kind == Operation::Kind::Modify && o.feature == feature)
        for (const auto& [n, v] : o.params)
          if (n == param)
            return true;
    return false;
  };
  for (const ModelConstraint& mc : d.modelConstraints) {
    if (mc.kind != ModelConstraint::Kind::Relation)
      continue;
    const auto named = featuresOf(mc);
    bool concerned = std::any_of(named.begin(), named.end(), [&](const std::string& f) {
      return std::find(set.begin(), set.end(), f) != set.end();
    });
    for (const Operation& o : steps)
      concerned = concerned || (o.kind == Operation::Kind::AddConstraint && o.constraint && o.constraint->id == mc.id);
    if (!concerned)
      continue;
    FeatureModel::RelationValue r;
    try {
      r = evaluateRelation(d, mc);
    } catch (const FeatureError&) {
      continue; // solving reports it, naming the constraint
    }
    if (r.holds)
      continue;
    Violation v = modelConstraintViolation(d, mc, r.lhs, r.rhs);
    if (const auto eq = mc.relationText.find("=="); eq != std::string::npos) {
      const auto left = singleReference(mc.relationText.substr(0, eq));
      const auto right = singleReference(mc.relationText.substr(eq + 2));
      // The side the operation did not set follows the one it did.
      if (right && !setByOperation(right->first, right->second) && left && setByOperation(left->first, left->second))
        v.hints.push_back({"set_together", right->first, right->second, std::make_pair(r.lhs, r.lhs), "", {}});
      else if (left && !setByOperation(left->first, left->second) && right &&
               setByOperation(right->first, right->second))
        v.hints.push_back({"set_together", left->first, left->second, std::make_pair(r.rhs, r.rhs), "", {}});
    }
    out.push_back(std::move(v));
  }
  return out;
}

} // namespace

std::vector<Violation> refusedOnDocument(const ModelDocument& before, const Operation& op) {
  // The features whose parameters the operation sets.
  const std::vector<Operation> steps = operationSteps(op);
  std::vector<std::string> set;
  for (const Operation& o : steps)
    if (o.kind == Operation::Kind::Modify || o.kind == Operation::Kind::Add) {
      const std::string& id = o.kind == Operation::Kind::Add ? o.added->id : o.feature;
      if (std::find(set.begin(), set.end(), id) == set.end())
        set.push_back(id);
    }
  const bool addsConstraint = std::any_of(steps.begin(), steps.end(),
                                          [](const Operation& o) { return o.kind == Operation::Kind::AddConstraint; });
  if (set.empty() && !addsConstraint)
    return {};
  ModelDocument d = before;
  applyToDocument(d, op);
  std::vector<Violation> out;
  for (const auto& id : set) {
    auto v = documentParameterViolations(d, id);
    out.insert(out.end(), v.begin(), v.end());
  }
  // The model's relations after the features' own ranges and relations.
  auto m = modelRelationViolations(d, set, steps);
  out.insert(out.end(), m.begin(), m.end());
  return out;
}

void prefixWithOperation(Report& report, const ModelDocument& before, const Operation& op) {
  const std::string what = describeOperation(before, op);
  for (auto& v : report.violations)
    v.message = what + ": " + v.message;
}

DocumentTrial tryOnDocument(const FeatureModel& before, const Operation& op, bool solveRefused, bool solvePassed) {
  DocumentTrial t;
  // 1. Dependency analysis: a removal must not orphan dependents (a group
  // may remove them, or the constraints on it, with it).
  const std::vector<Operation> steps = operationSteps(op);
  std::vector<std::string> removed, unconstrained;
  for (const Operation& o : steps)
    if (o.kind == Operation::Kind::Remove)
      removed.push_back(o.feature);
    else if (o.kind == Operation::Kind::RemoveConstraint)
      unconstrained.push_back(o.constraintId);
  const auto gone = [](const std::vector<std::string>& ids, const std::vector<std::string>& list) {
    std::vector<std::string> left;
    for (const auto& id : ids)
      if (std::find(list.begin(), list.end(), id) == list.end())
        left.push_back(id);
    return left;
  };
  for (const Operation& o : steps) {
    if (o.kind != Operation::Kind::Remove || !before.find(o.feature))
      continue;
    const auto deps = gone(before.dependents(o.feature), removed);
    const auto cons = gone(before.constraintsOn(o.feature), unconstrained);
    if (!deps.empty() || !cons.empty()) {
      Violation v = makeViolation(ViolationKind::Topologic, Stage::Dependency, Verdict::exact());
      v.feature = o.feature;
      v.className = before.find(o.feature)->className;
      v.constraints = cons;
      std::string list;
      for (const auto& d : deps)
        list += (list.empty() ? "" : ", ") + d;
      v.message = o.feature + " cannot be removed: " + (deps.empty() ? std::string() : list + " depend(s) on it") +
                  (deps.empty() || cons.empty() ? "" : "; ") +
                  (cons.empty() ? std::string() : std::to_string(cons.size()) + " model constraint(s) refer to it");
      if (!deps.empty())
        v.hints.push_back({"remove_dependents", o.feature, "", std::nullopt, "", deps});
      t.report.violations.push_back(std::move(v));
      t.dependency = true;
      return t;
    }
  }
  // 2. The cheapest checks next: parameter ranges and relations, read from
  // the edited document, before anything is solved. A typo (350 for a
  // radius whose range is [0.2, 20]) is refused here; solved only when an
  // accepted edit is to keep it.
  std::vector<Violation> onDocument = refusedOnDocument(before.document(), op);
  t.documentOnly = !onDocument.empty();
  if (t.documentOnly && !solveRefused) {
    t.report.violations = std::move(onDocument);
    return t;
  }
  if (!t.documentOnly && !solvePassed)
    return t;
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
  return t;
}

} // namespace semform::validity
