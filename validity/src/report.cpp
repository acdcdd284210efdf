#include "semform/validity/report.h"

#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>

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

namespace {
template <std::size_t N> int nameIndex(const char* const (&names)[N], const std::string& name, const char* what) {
  for (std::size_t k = 0; k < N; ++k)
    if (name == names[k])
      return static_cast<int>(k);
  throw std::invalid_argument(std::string("unknown ") + what + " '" + name + "'");
}
/// A number as toJson wrote it: null stands for a value JSON cannot hold (not finite).
double number(const json& x) {
  return x.is_null() ? std::numeric_limits<double>::quiet_NaN() : x.get<double>();
}
Vec3 vec(const json& a) {
  return {number(a.at(0)), number(a.at(1)), number(a.at(2))};
}
std::string textOrEmpty(const json& j, const char* key) {
  const auto it = j.find(key);
  return it == j.end() || it->is_null() ? std::string() : it->get<std::string>();
}
} // namespace

Hint hintFromJson(const json& j) {
  Hint h;
  h.action = j.at("action").get<std::string>();
  h.feature = textOrEmpty(j, "feature");
  h.parameter = textOrEmpty(j, "parameter");
  if (const auto it = j.find("interval"); it != j.end())
    h.interval = std::make_pair(number(it->at(0)), number(it->at(1)));
  h.className = textOrEmpty(j, "class");
  if (const auto it = j.find("features"); it != j.end())
    h.features = it->get<std::vector<std::string>>();
  return h;
}

Violation violationFromJson(const json& j) {
  try {
    Violation v;
    v.kind = static_cast<ViolationKind>(nameIndex(kKindNames, j.at("kind").get<std::string>(), "kind"));
    v.feature = textOrEmpty(j, "feature");
    v.className = textOrEmpty(j, "class");
    v.faces = j.at("faces").get<std::vector<std::string>>();
    v.cells = j.at("cells").get<std::vector<int>>();
    if (const json& b = j.at("bbox"); !b.is_null())
      v.bbox = nurbs::Box3{vec(b.at(0)), vec(b.at(1))};
    if (const auto it = j.find("location"); it != j.end())
      v.location = vec(*it);
    if (const auto it = j.find("constraints"); it != j.end())
      v.constraints = it->get<std::vector<std::string>>();
    v.stage = static_cast<Stage>(nameIndex(kStageNames, j.at("stage").get<std::string>(), "stage"));
    const std::string d = j.at("confirmed").get<std::string>();
    v.confirmed = d == "exact" ? Decision::Exact : d == "voxel" ? Decision::Voxel : Decision::Undecided;
    v.evidence = textOrEmpty(j, "evidence");
    v.message = j.at("message").get<std::string>();
    for (const auto& h : j.at("hints"))
      v.hints.push_back(hintFromJson(h));
    return v;
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string("not a violation document: ") + e.what());
  }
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
      else if (h.action == "within_range" && h.interval)
        s << "choose " << h.feature << "." << h.parameter << " within [" << h.interval->first << ", "
          << h.interval->second
          << "] (what its range and the class's relations allow; not yet checked on the geometry)";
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
