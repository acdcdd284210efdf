// `semform cells MODEL` (CLI.md): the cellular model and volumetric overlap analysis.

#include "cli_common.h"
#include "semform/cells/cellular_model.h"
#include "semform/kernel/feature_model.h"
#include "semform/session/session.h"

#include <algorithm>
#include <cstdio>
#include <iostream>

namespace semform::cli {

namespace {
const char* kCellsUsage =
    "semform cells MODEL [--json] [--voxel-only] [--measures] [--gap G] [--voxel-size H] [--threads N]";

using json = nlohmann::ordered_json;
} // namespace

int runCells(std::vector<std::string> args) {
  CommandLine cl(kCellsUsage,
                 "\n\nSamples the features, builds the cellular model and prints its cells, per-feature volumes and\n"
                 "every overlapping pair of features with the volume they share (model units cubed).\n\n"
                 "Overlaps come from the exact tier: every pair whose solids share volume, however thin, decided on\n"
                 "certified tessellations of the two features refined where they can meet (as finely as the\n"
                 "volume's bound needs), its volume that of the tessellations' intersection (computed on the\n"
                 "meshes), with a bound on the volume's error; touching is not overlapping. Cell\n"
                 "volumes are voxel counts, their bound the voxel faces on the cell's boundary times h^3.\n"
                 "  --voxel-only   overlaps from the voxels alone (pairs sharing a voxel centre; no bound)\n"
                 "  --measures     also the level-set volume and area of each feature and of the model\n"
                 "                 (builds the narrow-band distance grids)\n"
                 "  --gap G        also the contacts (pairs touching without sharing volume: the area of\n"
                 "                 the faces lying on each other) and the clearances (pairs apart by less\n"
                 "                 than G, model units: the exact distance, its bound, the two closest\n"
                 "                 points), decided on the exact B-reps\n");
  const bool& voxelOnly = cl.flag("--voxel-only");
  const bool& measures = cl.flag("--measures");
  const std::string& gap = cl.option("--gap");
  const std::string& modelPath = cl.positional("MODEL");
  if (!cl.parse(args))
    return kExitOk;
  const CommonOptions& common = cl.common();
  session::SessionOptions so = sessionOptions(common);
  session::Session session = session::Session::load(modelPath, so);
  session::CellsOptions co;
  co.voxelOnly = voxelOnly;
  co.measures = measures;
  if (!gap.empty())
    co.gap = positiveNumberOption(gap, "--gap");
  if (common.json) {
    // Written straight to text by the session's one cells writer (a
    // 1 000-rod model's document is 100 MB; no document is built first).
    std::cout << session.cellsText(co, 2) << "\n";
    return kExitOk;
  }
  const json out = session.cells(co);
  if (common.quiet)
    return kExitOk;
  std::printf("voxel size %g, %zu cells\n\n%5s  %-9s %14s %12s  %-24s %s\n", out["voxel_size"].get<double>(),
              out["cells"].size(), "cell", "state", "volume", "± bound", "neighbours", "owners (by precedence)");
  for (const auto& c : out["cells"]) {
    std::string owners, nb;
    for (const auto& o : c["owners"])
      owners += (owners.empty() ? "" : ", ") + o.get<std::string>();
    for (const auto& n : c["neighbours"])
      nb += (nb.empty() ? "" : " ") + std::to_string(n.get<int>());
    std::printf("%5d  %-9s %14.6g %12.3g  %-24s %s\n", c["id"].get<int>(),
                c["material"].get<bool>() ? "material" : "void", c["volume"].get<double>(),
                c["volume_bound"].get<double>(), nb.c_str(), owners.c_str());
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
    std::printf("\n%-33s %14s %12s%s\n", "overlapping features", "shared volume", "± bound",
                voxelOnly ? "   (voxel counts)" : "");
    for (const auto& o : out["overlaps"]) {
      const std::string bound = o["volume_bound"].is_null() ? std::string("-") : [&] {
        char b[32];
        std::snprintf(b, sizeof b, "%.3g", o["volume_bound"].get<double>());
        return std::string(b);
      }();
      std::printf("%-33s %14.6g %12s\n",
                  (o["features"][0].get<std::string>() + " & " + o["features"][1].get<std::string>()).c_str(),
                  o["volume"].get<double>(), bound.c_str());
    }
  }
  if (out.contains("contacts")) {
    std::printf("\n%-33s %14s %12s  %s\n", "touching features", "contact area", "± bound", "faces");
    for (const auto& c : out["contacts"]) {
      std::string faces;
      for (const auto& f : c["faces"])
        faces += (faces.empty() ? "" : ", ") + f.get<std::string>();
      std::printf("%-33s %14.6g %12.3g  %s\n",
                  (c["features"][0].get<std::string>() + " & " + c["features"][1].get<std::string>()).c_str(),
                  c["area"].get<double>(), c["area_bound"].get<double>(), faces.c_str());
    }
    std::printf("\n%-33s %14s %12s  %s\n", "features within the gap", "distance", "± bound", "closest faces");
    for (const auto& c : out["clearances"])
      std::printf("%-33s %14.9g %12.3g  %s, %s\n",
                  (c["features"][0].get<std::string>() + " & " + c["features"][1].get<std::string>()).c_str(),
                  c["distance"].get<double>(), c["distance_bound"].get<double>(),
                  c["faces"][0].get<std::string>().c_str(), c["faces"][1].get<std::string>().c_str());
  }
  return kExitOk;
}

} // namespace semform::cli
