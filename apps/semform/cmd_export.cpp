// `semform export MODEL --out DIR` (CLI.md): level sets and labelled volumes for simulation.

#include "cli_common.h"
#include "semform/cells/export.h"
#include "semform/kernel/feature_model.h"

#include <iostream>

namespace semform::cli {

namespace {
const char* kExportUsage = "semform export MODEL --out DIR [--slices x|y|z] [--voxel-size H] [--json]";
}

int runExport(std::vector<std::string> args) {
  const CommonOptions common = parseCommonOptions(args);
  if (printHelp(common, kExportUsage,
                "\n\nWrites DIR/model.vdb (a level set and a closest-face grid per feature, the model level set\n"
                "'model', the Int32 label grid 'cells', metadata) and DIR/model.ply (the model boundary, each\n"
                "triangle labelled with its cell and the feature face lying there).\n"))
    return kExitOk;
  const std::string out = takeOption(args, "--out");
  const std::string slices = takeOption(args, "--slices");
  if (!slices.empty() && (slices.size() != 1 || std::string("xyz").find(slices) == std::string::npos))
    throw UsageError{"--slices expects an axis: x, y or z"};
  expectPositionals(args, 1, kExportUsage);
  if (out.empty())
    throw UsageError{std::string("--out is required\nusage: ") + kExportUsage};
  const VoxelModel vm = buildVoxelModel(args[0], common.voxelSize);
  const FeatureModel& model = vm.model;
  const auto& inputs = vm.features;
  const cells::CellularModel& cm = vm.cells;
  std::vector<std::vector<std::string>> faceNames;
  for (const auto& f : model.features()) {
    faceNames.emplace_back();
    for (const auto& face : f.brep.faces())
      faceNames.back().push_back(face.role);
  }
  cells::ExportOptions eo;
  eo.units = model.document().units;
  eo.slicesAxis = slices.empty() ? 0 : slices[0];
  const auto sum = cells::exportModel(out, inputs, cm, faceNames, eo);
  if (common.json) {
    nlohmann::ordered_json j;
    j["vdb"] = sum.vdbPath;
    j["ply"] = sum.plyPath;
    j["grids"] = sum.grids;
    j["boundary_triangles"] = sum.boundaryTriangles;
    j["voxel_size"] = cm.voxelSize();
    j["slices"] = sum.slices;
    std::cout << j.dump(2) << "\n";
  } else if (!common.quiet) {
    std::cout << "wrote " << sum.vdbPath << " (" << sum.grids.size() << " grids) and " << sum.plyPath << " ("
              << sum.boundaryTriangles << " boundary triangles)\n";
  }
  return kExitOk;
}

} // namespace semform::cli
