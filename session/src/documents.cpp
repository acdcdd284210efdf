// What the session reads and writes that needs no sampling (session.h):
// the document limits, `solve`'s and `edit`'s documents. Its own object, so
// that the executable's own part (apps/semform/main.cpp) links it without
// the voxel engine.

#include "semform/implicit/memory.h"
#include "semform/session/session.h"
#include "semform/validity/report.h"

namespace semform::session {

namespace {
json vec(const Vec3& p) {
  return json::array({p.x(), p.y(), p.z()});
}
} // namespace

JsonLimits documentLimits(const SessionOptions& options) {
  JsonLimits limits;
  const std::size_t budget = implicit::memoryBudget(options.memoryBudget);
  constexpr std::size_t kParseFactor = 32; // measured: 16 MB of JSON peaked at 433 MiB
  if (budget && budget / kParseFactor < limits.maxBytes) {
    limits.maxBytes = budget / kParseFactor;
    limits.reason = " (reading JSON takes up to " + std::to_string(kParseFactor) + " times its size, and the " +
                    "memory budget is " + std::to_string(budget >> 20) + " MiB: --memory MiB or SEMFORM_MEMORY_MIB)";
  }
  return limits;
}

DocumentError unsolved(const ModelDocument& doc, const FeatureError& e) {
  const int i = doc.featureIndex(e.feature());
  return DocumentError(doc.path, i >= 0 ? "/features/" + std::to_string(i) : "",
                       std::string(e.what()) + " [stage: " + e.stage() + "]");
}

json solveDocument(const FeatureModel& model) {
  json out;
  out["features"] = json::array();
  for (const auto& f : model.features()) {
    json jf;
    jf["id"] = f.id;
    jf["class"] = f.className;
    json params = json::object();
    for (const auto& [k, v] : f.parameters)
      params[k] = v;
    jf["parameters"] = params;
    json pts = json::object();
    for (const auto& [k, p] : f.points)
      pts[k] = vec(p);
    jf["points"] = pts;
    json faces = json::array();
    for (const auto& face : f.brep.faces())
      faces.push_back(face.role);
    jf["faces"] = faces;
    const auto m = f.brep.measures();
    jf["volume"] = m.volume;
    jf["area"] = m.area;
    if (!f.warnings.empty())
      jf["warnings"] = f.warnings;
    jf["degrees_of_freedom"] = f.solve.degreesOfFreedom;
    out["features"].push_back(jf);
  }
  return out;
}

json editDocument(const EditRun& run) {
  json j = validity::toJson(run.report);
  j["committed"] = run.report.committed;
  j["operations"] = run.operations.size();
  json results = json::array();
  for (std::size_t k = 0; k < run.operations.size(); ++k) {
    const OperationResult& r = run.operations[k];
    json e;
    e["operation"] = k;
    switch (r.status) {
    case OperationResult::Status::Committed: e["status"] = "committed"; break;
    case OperationResult::Status::CommittedInvalid: e["status"] = "committed_invalid"; break;
    case OperationResult::Status::Refused: e["status"] = "refused"; break;
    case OperationResult::Status::NotTried: e["status"] = "not_tried"; break;
    }
    if (!r.report.valid())
      e["violations"] = validity::toJson(r.report)["violations"];
    results.push_back(std::move(e));
  }
  j["results"] = std::move(results);
  return j;
}

} // namespace semform::session
