// The stages of DESIGN.md §1 that need no geometry (document_check.h):
// kernel/ and nurbs/ only, so that the command line can run them without
// loading the voxel engine.

#include "semform/validity/document_check.h"

#include "semform/nurbs/error.h"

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
    v.hints.push_back({"set_parameter", featureId, p.name, *p.range, "", {}});
    out.push_back(std::move(v));
  }
  for (const Relation& r : c.algebraic) {
    if (r.holds(values.data(), 1e-9))
      continue;
    Violation v = violation(ViolationKind::Algebraic, Stage::Algebraic);
    v.message = featureId + " (" + c.name + "): the relation " + r.text() + " fails (" +
                shortNumber(r.lhs().evaluate(values.data())) + " against " +
                shortNumber(r.rhs().evaluate(values.data())) + ")";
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
  }
  return "";
}

std::vector<Violation> refusedOnDocument(const ModelDocument& before, const Operation& op) {
  if (op.kind != Operation::Kind::Modify && op.kind != Operation::Kind::Add)
    return {};
  ModelDocument d = before;
  applyToDocument(d, op);
  return documentParameterViolations(d, op.kind == Operation::Kind::Add ? op.added->id : op.feature);
}

void prefixWithOperation(Report& report, const ModelDocument& before, const Operation& op) {
  const std::string what = describeOperation(before, op);
  for (auto& v : report.violations)
    v.message = what + ": " + v.message;
}

DocumentTrial tryOnDocument(const FeatureModel& before, const Operation& op, bool solveRefused) {
  DocumentTrial t;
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
