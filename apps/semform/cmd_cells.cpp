// `semform cells MODEL` (CLI.md): the cellular model and volumetric overlap analysis.

#include "cli_common.h"
#include "semform/cells/cellular_model.h"
#include "semform/kernel/feature_model.h"
#include "semform/validity/checker.h"

#include <algorithm>
#include <cstdio>
#include <iostream>

namespace semform::cli {

namespace {
const char* kCellsUsage = "semform cells MODEL [--json] [--voxel-size H] [--threads N]";
using json = nlohmann::ordered_json;
} // namespace

VoxelModel buildVoxelModel(const std::string& path, double voxelSize) {
  FeatureModel model(readModel(path));
  const ModelDocument& doc = model.document();
  implicit::SamplingOptions o;
  o.voxelSize = voxelSize > 0 ? voxelSize : doc.sampling.voxelSize;
  o.narrowBand = doc.sampling.narrowBand;
  std::vector<cells::FeatureInput> in = validity::sampleFeatures(model, o);
  cells::CellularModel cm = cells::CellularModel::build(in);
  return VoxelModel{std::move(model), std::move(in), std::move(cm)};
}

int runCells(std::vector<std::string> args) {
  const CommonOptions common = parseCommonOptions(args);
  if (printHelp(common, kCellsUsage,
                "\n\nSamples the features, builds the cellular model and prints its cells, per-feature volumes and\n"
                "every overlapping pair of features with the volume they share (model units cubed).\n"))
    return kExitOk;
  expectPositionals(args, 1, kCellsUsage);
  const VoxelModel vm = buildVoxelModel(args[0], common.voxelSize);
  const FeatureModel& model = vm.model;
  const auto& inputs = vm.features;
  const cells::CellularModel& cm = vm.cells;
  json out;
  out["voxel_size"] = cm.voxelSize();
  out["cells"] = json::array();
  for (const auto& c : cm.cells()) {
    json owners = json::array();
    for (int o : c.owners)
      owners.push_back(inputs[static_cast<std::size_t>(o)].id);
    out["cells"].push_back({{"id", c.id},
                            {"owners", owners},
                            {"material", c.material},
                            {"volume", c.volume},
                            {"neighbours", c.neighbours},
                            {"touches_outside", c.touchesOutside}});
  }
  out["cell_faces"] = json::array();
  for (const auto& cf : cm.cellFaces()) {
    json faces = json::array();
    for (const auto& [f, id] : cf.featureFaces) {
      const auto& brep = model.features()[static_cast<std::size_t>(f)].brep;
      faces.push_back(inputs[static_cast<std::size_t>(f)].id + "." +
                      (static_cast<std::size_t>(id) < brep.faces().size()
                           ? brep.faces()[static_cast<std::size_t>(id)].role
                           : std::to_string(id)));
    }
    out["cell_faces"].push_back({{"cells", {cf.cellA, cf.cellB >= 0 ? json(cf.cellB) : json(nullptr)}},
                                 {"area", cf.area},
                                 {"feature_faces", faces},
                                 {"model_boundary", cf.onModelBoundary}});
  }
  out["features"] = json::array();
  const auto fv = cm.featureVolumes();
  for (std::size_t i = 0; i < inputs.size(); ++i)
    out["features"].push_back({{"id", inputs[i].id},
                               {"volume", fv[i].volume},
                               {"contributed_volume", fv[i].contributed},
                               {"level_set_volume", inputs[i].levelSet.volume()},
                               {"level_set_area", inputs[i].levelSet.area()}});
  double material = 0;
  for (const auto& c : cm.cells())
    material += c.material ? c.volume : 0.0;
  out["model"] = {{"material_volume", material}};
  if (std::any_of(inputs.begin(), inputs.end(), [](const auto& f) { return f.additive; })) {
    const cells::ModelMeasures mm = cells::measureModel(inputs);
    out["model"]["level_set_volume"] = mm.volume;
    out["model"]["level_set_area"] = mm.area;
  }
  out["overlaps"] = json::array();
  for (const auto& o : cm.overlaps())
    out["overlaps"].push_back(
        {{"features", {inputs[static_cast<std::size_t>(o.a)].id, inputs[static_cast<std::size_t>(o.b)].id}},
         {"volume", o.volume}});
  if (common.json) {
    std::cout << out.dump(2) << "\n";
    return kExitOk;
  }
  if (common.quiet)
    return kExitOk;
  std::printf("voxel size %g, %zu cells\n\n%5s  %-9s %14s  %-24s %s\n", cm.voxelSize(), cm.cells().size(), "cell",
              "state", "volume", "neighbours", "owners (by precedence)");
  for (const auto& c : out["cells"]) {
    std::string owners, nb;
    for (const auto& o : c["owners"])
      owners += (owners.empty() ? "" : ", ") + o.get<std::string>();
    for (const auto& n : c["neighbours"])
      nb += (nb.empty() ? "" : " ") + std::to_string(n.get<int>());
    std::printf("%5d  %-9s %14.6g  %-24s %s\n", c["id"].get<int>(), c["material"].get<bool>() ? "material" : "void",
                c["volume"].get<double>(), nb.c_str(), owners.c_str());
  }
  std::printf("\n%-16s %14s %14s\n", "feature", "volume", "contributed");
  for (const auto& f : out["features"])
    std::printf("%-16s %14.6g %14.6g\n", f["id"].get<std::string>().c_str(), f["volume"].get<double>(),
                f["contributed_volume"].get<double>());
  std::printf("\nmodel: material volume %.6g", out["model"]["material_volume"].get<double>());
  if (out["model"].contains("level_set_area"))
    std::printf(", level-set volume %.6g, area %.6g", out["model"]["level_set_volume"].get<double>(),
                out["model"]["level_set_area"].get<double>());
  std::printf("\n");
  if (!out["overlaps"].empty()) {
    std::printf("\n%-33s %14s\n", "overlapping features", "shared volume");
    for (const auto& o : out["overlaps"])
      std::printf("%-33s %14.6g\n",
                  (o["features"][0].get<std::string>() + " & " + o["features"][1].get<std::string>()).c_str(),
                  o["volume"].get<double>());
  }
  return kExitOk;
}

} // namespace semform::cli
