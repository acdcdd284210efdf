// `semform export MODEL --out DIR` (CLI.md): level sets and labelled volumes for simulation.

#include "cli_common.h"
#include "semform/session/session.h"

#include <iostream>

namespace semform::cli {

namespace {
const char* kExportUsage = "semform export MODEL --out DIR [--slices x|y|z] [--voxel-size H] [--json]";
}

int runExport(std::vector<std::string> args) {
  CommandLine cl(kExportUsage,
                 "\n\nWrites DIR/model.vdb (a level set per feature and the model level set 'model': float grids,\n"
                 "readable by pyopenvdb), DIR/labels.vdb (the Int32 label grid 'cells' and a closest-face grid per\n"
                 "feature), both with metadata, DIR/model.ply (the model boundary wound outward, each triangle\n"
                 "labelled with its cell and the feature face lying there) and DIR/features.step (each feature's\n"
                 "exact NURBS B-rep as a STEP solid named by its id, faces by the class's face names); --slices\n"
                 "AXIS adds EXR slices of the distance and labels with their placement in the header.\n");
  const std::string& out = cl.option("--out");
  const std::string& slices = cl.option("--slices");
  const std::string& modelPath = cl.positional("MODEL");
  if (!cl.parse(args))
    return kExitOk;
  const CommonOptions& common = cl.common();
  if (!slices.empty() && (slices.size() != 1 || std::string("xyz").find(slices) == std::string::npos))
    throw UsageError{"--slices expects an axis: x, y or z"};
  if (out.empty())
    throw UsageError{std::string("--out is required\nusage: ") + kExportUsage};
  session::SessionOptions so = sessionOptions(common);
  session::Session session = session::Session::load(modelPath, so);
  const nlohmann::ordered_json j = session.exportTo({out, slices.empty() ? '\0' : slices[0]});
  if (common.json) {
    printJson(j);
  } else if (!common.quiet) {
    std::cout << "wrote " << j["vdb"].get<std::string>() << " (" << j["grids"].size() << " level sets), "
              << j["labels"].get<std::string>() << " (" << j["label_grids"].size() << " label grids), "
              << j["nvdb"].get<std::string>() << " (NanoVDB), " << j["ply"].get<std::string>() << " ("
              << j["boundary_triangles"].get<std::size_t>() << " boundary triangles) and "
              << j["step"].get<std::string>() << " (" << j["step_solids"].get<std::size_t>() << " exact solids)\n";
  }
  return kExitOk;
}

} // namespace semform::cli
