#include "semform/validity/report.h"

#include <iterator>
#include <sstream>

namespace semform::validity {

using json = nlohmann::ordered_json;

namespace {
json point(const Vec3& p) {
  return json::array({p.x(), p.y(), p.z()});
}
} // namespace

namespace {
constexpr const char* kKindNames[] = {
    "dimension",         "algebraic",  "model_constraint", "solver",        "curvature",          "continuity",
    "self_intersection", "boundary",   "splitting",        "disconnection", "boundary_clearance", "volume_clearance",
    "closure",           "absorption", "geometric",        "transmutation", "topologic"};
constexpr const char* kStageNames[] = {"dimension",  "algebraic", "model_constraint", "solver",      "shape",
                                       "attachment", "geometry",  "boundary",         "interaction", "dependency"};
} // namespace

const char* kindName(ViolationKind k) {
  return kKindNames[static_cast<int>(k)];
}
const char* stageName(Stage s) {
  return kStageNames[static_cast<int>(s)];
}
const char* decisionName(Decision d) {
  switch (d) {
  case Decision::Exact: return "exact";
  case Decision::Voxel: return "voxel";
  case Decision::Undecided: return "undecided";
  }
  return "undecided";
}

Violation makeViolation(ViolationKind kind, Stage stage, Verdict verdict) {
  Violation v;
  v.kind = kind;
  v.stage = stage;
  v.confirmed = verdict.decision;
  v.evidence = std::move(verdict.evidence);
  return v;
}
Stage stageFromName(const std::string& name) {
  for (int k = 0; k < static_cast<int>(std::size(kStageNames)); ++k)
    if (name == kStageNames[k])
      return static_cast<Stage>(k);
  return Stage::Solver;
}

json toJson(const Hint& h) {
  json j;
  j["action"] = h.action;
  j["feature"] = h.feature;
  if (!h.parameter.empty())
    j["parameter"] = h.parameter;
  if (h.interval)
    j["interval"] = json::array({h.interval->first, h.interval->second});
  if (!h.className.empty())
    j["class"] = h.className;
  if (!h.features.empty())
    j["features"] = h.features;
  return j;
}

json toJson(const Violation& v) {
  json j;
  j["kind"] = kindName(v.kind);
  j["feature"] = v.feature.empty() ? json(nullptr) : json(v.feature);
  j["class"] = v.className.empty() ? json(nullptr) : json(v.className);
  j["faces"] = v.faces;
  j["cells"] = v.cells;
  j["bbox"] = v.bbox ? json::array({point(v.bbox->lo), point(v.bbox->hi)}) : json(nullptr);
  if (v.location)
    j["location"] = point(*v.location);
  if (!v.constraints.empty())
    j["constraints"] = v.constraints;
  j["stage"] = stageName(v.stage);
  j["confirmed"] = decisionName(v.confirmed);
  if (!v.evidence.empty())
    j["evidence"] = v.evidence;
  j["message"] = v.message;
  j["hints"] = json::array();
  for (const auto& h : v.hints)
    j["hints"].push_back(toJson(h));
  return j;
}

json toJson(const Report& r) {
  json j;
  j["valid"] = r.valid();
  if (r.operation >= 0)
    j["operation"] = r.operation;
  j["violations"] = json::array();
  for (const auto& v : r.violations)
    j["violations"].push_back(toJson(v));
  return j;
}

std::string describe(const Report& r) {
  std::ostringstream s;
  if (r.valid()) {
    s << "valid\n";
    return s.str();
  }
  s << r.violations.size() << " violation(s)";
  if (r.operation >= 0)
    s << " in operation " << r.operation;
  s << ":\n";
  for (const auto& v : r.violations) {
    s << "  [" << kindName(v.kind) << ", stage " << stageName(v.stage) << ", " << decisionName(v.confirmed) << "] "
      << v.message << "\n";
    for (const auto& h : v.hints) {
      s << "      hint: ";
      if (h.action == "set_parameter" && h.interval)
        s << "set " << h.feature << "." << h.parameter << " within [" << h.interval->first << ", " << h.interval->second
          << "]";
      else if (h.action == "set_together" && h.interval)
        s << "set " << h.feature << "." << h.parameter << " = " << h.interval->first
          << " in the same edit (one group: edit --atomic)";
      else if (h.action == "replace_class")
        s << "replace " << h.feature << " by a " << h.className;
      else if (h.action == "remove_feature")
        s << "remove " << h.feature;
      else if (h.action == "remove_dependents") {
        s << "remove or re-attach";
        for (const auto& f : h.features)
          s << " " << f;
      } else
        s << h.action;
      s << "\n";
    }
  }
  return s.str();
}

} // namespace semform::validity
