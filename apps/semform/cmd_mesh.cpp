// `semform mesh MODEL --out FILE.(msh|vtu)` (CLI.md): a volume mesh for solvers.

#include "cli_common.h"
#include "semform/session/session.h"

#include <cstdio>
#include <iostream>

namespace semform::cli {

namespace {
const char* kMeshUsage =
    "semform mesh MODEL --out FILE.(msh|vtu) [--size S] [--min-angle DEG] [--voxel-size H] [--json]";
}

int runMesh(std::vector<std::string> args) {
  CommandLine cl(kMeshUsage,
                 "\n\nMeshes every material cell with tetrahedra (each cell a subdomain) and every cell face with\n"
                 "triangles (each patch named by the feature face it lies on): .msh is Gmsh 4.1 with physical\n"
                 "groups 'cell:<owners>', '<feature>.<face>' and 'interface:<owners>|<owners>'; .vtu is VTK XML\n"
                 "with cell data 'cell', 'owners', 'other' and 'face'. The cell faces are located on the features'\n"
                 "certified tessellations, not on voxels.\n"
                 "  --size S        target edge length (model units; default twice the voxel size)\n"
                 "  --min-angle D   smallest angle of the surface triangles, degrees (default 25, at most 30)\n");
  const std::string& out = cl.option("--out");
  const std::string& size = cl.option("--size");
  const std::string& minAngle = cl.option("--min-angle");
  const std::string& modelPath = cl.positional("MODEL");
  if (!cl.parse(args))
    return kExitOk;
  const CommonOptions& common = cl.common();
  if (out.empty())
    throw UsageError{std::string("--out is required\nusage: ") + kMeshUsage};
  session::MeshRequest request;
  request.path = out;
  if (!size.empty())
    request.size = positiveNumberOption(size, "--size");
  if (!minAngle.empty())
    request.minAngle = positiveNumberOption(minAngle, "--min-angle"); // at most 30: the session's rule
  session::Session session = session::Session::load(modelPath, sessionOptions(common));
  const nlohmann::ordered_json j = session.mesh(request);
  if (common.json) {
    printJson(j);
  } else if (!common.quiet) {
    std::printf("wrote %s: %zu vertices, %zu tetrahedra in %zu subdomains, %zu triangles in %zu patches\n",
                j["mesh"].get<std::string>().c_str(), j["vertices"].get<std::size_t>(),
                j["tetrahedra"].get<std::size_t>(), j["subdomains"].size(), j["triangles"].get<std::size_t>(),
                j["patches"].size());
    std::printf("quality: smallest dihedral angle %.2f deg, largest radius-edge ratio %.3g\n",
                j["quality"]["min_dihedral_angle"].get<double>(), j["quality"]["max_radius_edge_ratio"].get<double>());
  }
  return kExitOk;
}

} // namespace semform::cli
