// `semform solve MODEL` (CLI.md): every feature solved, exact B-reps.

#include "cli_common.h"
#include "semform/nurbs/mesh_io.h"
#include "semform/nurbs/tessellation.h"
#include "semform/session/session.h"

#include <cstdio>
#include <iostream>

namespace semform::cli {

namespace {
const char* kSolveUsage = "semform solve MODEL [--json] [--mesh FILE.(obj|ply|stl)] [--quiet]";

using json = nlohmann::ordered_json;
} // namespace

int runSolve(std::vector<std::string> args) {
  CommandLine cl(kSolveUsage,
                 "\n\nSolves every feature (parameters, definition points, attachments) and builds its exact B-rep.\n"
                 "Points are in world coordinates; volume and area are computed on the exact B-rep.\n");
  const std::string& meshPath = cl.option("--mesh");
  const std::string& modelPath = cl.positional("MODEL");
  if (!cl.parse(args))
    return kExitOk;
  const CommonOptions& common = cl.common();
  if (!meshPath.empty())
    nurbs::meshFormatFromPath(meshPath); // bad extension: fail before any work
  // Session::load and solve() without a session: solving needs no voxel
  // engine, so `solve` runs in the executable itself (main.cpp).
  const ModelDocument doc = readModel(modelPath, session::documentLimits(session::SessionOptions{}));
  const FeatureModel model = [&] {
    try {
      return FeatureModel(doc);
    } catch (const FeatureError& e) {
      throw session::unsolved(doc, e);
    }
  }();
  json out = session::solveDocument(model);
  if (!meshPath.empty()) {
    // All features in one mesh; face ids index "<feature>.<face>" roles.
    nurbs::TriangleMesh all;
    const double tol = model.document().sampling.effectiveTolerance();
    for (const auto& f : model.features()) {
      const nurbs::TriangleMesh m = nurbs::tessellate(f.brep, {tol});
      const int vbase = static_cast<int>(all.vertices.size()), fbase = static_cast<int>(all.faceRoles.size());
      all.vertices.insert(all.vertices.end(), m.vertices.begin(), m.vertices.end());
      for (std::size_t t = 0; t < m.triangles.size(); ++t) {
        all.triangles.push_back({m.triangles[t][0] + vbase, m.triangles[t][1] + vbase, m.triangles[t][2] + vbase});
        all.faceIds.push_back(m.faceIds[t] + fbase);
        all.cornerUV.push_back(m.cornerUV[t]);
      }
      for (const auto& r : m.faceRoles)
        all.faceRoles.push_back(f.id + "." + r);
      all.errorBound = std::max(all.errorBound, m.errorBound);
    }
    nurbs::writeMesh(meshPath, all);
    out["mesh"] = {{"file", meshPath}, {"triangles", all.triangles.size()}, {"error_bound", all.errorBound}};
  }
  if (common.json) {
    printJson(out);
  } else if (!common.quiet) {
    std::printf("%-16s %-16s %14s %14s  %s\n", "feature", "class", "volume", "area", "faces");
    for (const auto& f : out["features"]) {
      std::string faces;
      for (const auto& x : f["faces"])
        faces += (faces.empty() ? "" : ", ") + x.get<std::string>();
      std::printf("%-16s %-16s %14.6g %14.6g  %s\n", f["id"].get<std::string>().c_str(),
                  f["class"].get<std::string>().c_str(), f["volume"].get<double>(), f["area"].get<double>(),
                  faces.c_str());
      if (f.contains("warnings"))
        for (const auto& w : f["warnings"])
          std::printf("  warning: %s\n", w.get<std::string>().c_str());
    }
    if (out.contains("mesh"))
      std::printf("wrote %s (%zu triangles, error bound %.3g)\n", meshPath.c_str(),
                  out["mesh"]["triangles"].get<std::size_t>(), out["mesh"]["error_bound"].get<double>());
  }
  return kExitOk;
}

} // namespace semform::cli
