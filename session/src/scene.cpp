// The binary glTF scene of a session (SERVE.md). Written by hand: glTF's
// binary container is a 12-byte header and two chunks (JSON, BIN), and the
// JSON is a few dozen objects made with nlohmann-json; a glTF library
// (tinygltf and the like) would add a dependency for that alone.

#include "semform/session/scene.h"

#include "semform/cells/render.h"
#include "semform/nurbs/tessellation.h"
#include "semform/validity/checker.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>

namespace semform::session {

namespace {

using ojson = nlohmann::ordered_json;

void appendFloats(std::string& bin, const std::vector<float>& v) {
  const std::size_t at = bin.size();
  bin.resize(at + v.size() * sizeof(float));
  std::memcpy(bin.data() + at, v.data(), v.size() * sizeof(float));
}

void appendU32(std::string& out, std::uint32_t v) {
  char b[4];
  std::memcpy(b, &v, 4); // glTF is little-endian, as every platform semform builds on
  out.append(b, 4);
}

std::string hexColour(const std::array<unsigned char, 3>& c) {
  char b[8];
  std::snprintf(b, sizeof b, "#%02x%02x%02x", c[0], c[1], c[2]);
  return b;
}

} // namespace

std::string sceneGlb(Session& session, const SceneOptions& options, SceneCache* cache) {
  const FeatureModel& model = session.model();
  const std::vector<cells::FeatureInput>& inputs = session.sampled();
  const cells::CellularModel& cm = session.cellularModel();
  const double h = cm.voxelSize();

  nurbs::Box3 all; // control bounds: a hull of the surfaces, fine for a display tolerance
  for (const auto& f : model.features()) {
    const nurbs::Box3 b = f.brep.controlBounds();
    if (!b.empty())
      all.extend(b.lo), all.extend(b.hi);
  }
  const double diag = all.empty() ? 1.0 : all.diagonal();
  const double tol = options.tolerance > 0 ? options.tolerance : std::max(0.5 * h, 1e-3 * diag);

  std::map<std::vector<int>, int> listIndex;
  std::vector<std::string> inputIds;
  for (const auto& in : inputs)
    inputIds.push_back(in.id);
  // From the owners' ids, neighbouring lists apart (render.h).
  const std::vector<std::array<unsigned char, 3>> listColours = cells::ownerListColours(cm, inputIds);
  for (std::size_t k = 0; k < cm.ownerLists().size(); ++k)
    listIndex.emplace(cm.ownerLists()[k], static_cast<int>(k));
  std::map<std::string, std::size_t> inputOf;
  for (std::size_t k = 0; k < inputs.size(); ++k)
    inputOf.emplace(inputs[k].id, k);

  ojson gltf;
  gltf["asset"] = {{"version", "2.0"}, {"generator", "semform serve"}};
  gltf["scene"] = 0;
  gltf["materials"] =
      ojson::array({{{"name", "additive"},
                     {"pbrMetallicRoughness",
                      {{"baseColorFactor", {1, 1, 1, 1}}, {"metallicFactor", 0.0}, {"roughnessFactor", 0.7}}},
                     {"doubleSided", true}},
                    {{"name", "subtractive"},
                     {"pbrMetallicRoughness",
                      {{"baseColorFactor", {1, 1, 1, 0.35}}, {"metallicFactor", 0.0}, {"roughnessFactor", 0.7}}},
                     {"alphaMode", "BLEND"},
                     {"doubleSided", true}}});
  ojson nodes = ojson::array(), meshes = ojson::array(), accessors = ojson::array(), views = ojson::array();
  ojson rootChildren = ojson::array();
  std::string bin;
  std::vector<char> listUsed(cm.ownerLists().size(), 0);

  SceneCache local;
  SceneCache& kept = cache ? *cache : local;
  for (auto it = kept.meshes.begin(); it != kept.meshes.end();) // features no longer in the model
    it = model.find(it->first) ? std::next(it) : kept.meshes.erase(it);
  for (std::size_t fi = 0; fi < model.features().size(); ++fi) {
    const SolvedFeature& f = model.features()[fi];
    const auto in = inputOf.find(f.id);
    const bool additive = in == inputOf.end() || inputs[in->second].additive;
    const int self = in == inputOf.end() ? -1 : static_cast<int>(in->second); // its index in the owner lists
    SceneCache::Entry& entry = kept.meshes[f.id];
    const std::uint64_t fingerprint = validity::brepFingerprint(f.brep);
    if (entry.fingerprint != fingerprint || entry.tolerance != tol || entry.mesh.triangles.empty()) {
      nurbs::TessellationOptions to;
      to.tolerance = tol;
      entry = {fingerprint, tol, nurbs::tessellate(f.brep, to)};
    }
    const nurbs::TriangleMesh& mesh = entry.mesh;
    // Flat triangles (three vertices each) so that each carries its cell's colour.
    std::vector<float> pos, nor, col;
    pos.reserve(mesh.triangles.size() * 9);
    nor.reserve(mesh.triangles.size() * 9);
    col.reserve(mesh.triangles.size() * 9);
    float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
    // Each triangle's owner list: that of the cell just inside the feature's
    // face which this feature owns (cellBehind's probes). Where the feature
    // owns no voxel there (a blend's thin edge), the list it shows most
    // elsewhere: the face is the feature's, not a grey "no cell" wedge.
    std::vector<int> triangleList(mesh.triangles.size(), -2); // -2: collapsed, -1: none owned there
    std::map<int, std::size_t> shown;
    for (std::size_t k = 0; k < mesh.triangles.size(); ++k) {
      const auto& t = mesh.triangles[k];
      const Vec3 &a = mesh.vertices[static_cast<std::size_t>(t[0])], &b = mesh.vertices[static_cast<std::size_t>(t[1])],
                 &c = mesh.vertices[static_cast<std::size_t>(t[2])];
      const Vec3 n = (b - a).cross(c - a);
      if (!(n.norm() > 0))
        continue;
      const int cell = cm.cellBehind((a + b + c) / 3.0, n.normalized(), [&](const cells::Cell& cl) {
        return std::find(cl.owners.begin(), cl.owners.end(), self) != cl.owners.end();
      });
      triangleList[k] = -1;
      if (cell >= 0) {
        const auto li = listIndex.find(cm.cells()[static_cast<std::size_t>(cell)].owners);
        triangleList[k] = li == listIndex.end() ? 0 : li->second;
        ++shown[triangleList[k]];
      }
    }
    int usual = 0;
    std::size_t most = 0;
    for (const auto& [list, count] : shown)
      if (count > most) {
        most = count;
        usual = list;
      }
    for (std::size_t k = 0; k < mesh.triangles.size(); ++k) {
      if (triangleList[k] == -2)
        continue;
      const auto& t = mesh.triangles[k];
      const Vec3 &a = mesh.vertices[static_cast<std::size_t>(t[0])], &b = mesh.vertices[static_cast<std::size_t>(t[1])],
                 &c = mesh.vertices[static_cast<std::size_t>(t[2])];
      const Vec3 n = (b - a).cross(c - a).normalized();
      const int list = triangleList[k] >= 0 ? triangleList[k] : usual;
      listUsed[static_cast<std::size_t>(list)] = 1;
      const auto& rgb = listColours[static_cast<std::size_t>(list)];
      for (const Vec3* p : {&a, &b, &c}) {
        for (int d = 0; d < 3; ++d) {
          const float x = static_cast<float>((*p)[d]);
          pos.push_back(x);
          lo[d] = std::min(lo[d], x), hi[d] = std::max(hi[d], x);
          nor.push_back(static_cast<float>(n[d]));
          col.push_back(static_cast<float>(rgb[static_cast<std::size_t>(d)]) / 255.0f);
        }
      }
    }
    ojson node = {{"name", f.id},
                  {"extras", {{"feature", f.id}, {"class", f.className}, {"additive", additive}, {"index", fi}}}};
    if (!pos.empty()) {
      const std::size_t count = pos.size() / 3;
      const int first = static_cast<int>(accessors.size());
      for (const auto* data : {&pos, &nor, &col}) {
        views.push_back({{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", data->size() * sizeof(float)}});
        ojson acc = {{"bufferView", views.size() - 1}, {"componentType", 5126}, {"count", count}, {"type", "VEC3"}};
        if (data == &pos)
          acc["min"] = {lo[0], lo[1], lo[2]}, acc["max"] = {hi[0], hi[1], hi[2]};
        accessors.push_back(acc);
        appendFloats(bin, *data);
      }
      meshes.push_back({{"name", f.id},
                        {"primitives",
                         {{{"attributes", {{"POSITION", first}, {"NORMAL", first + 1}, {"COLOR_0", first + 2}}},
                           {"material", additive ? 0 : 1},
                           {"mode", 4}}}}});
      node["mesh"] = meshes.size() - 1;
    }
    rootChildren.push_back(nodes.size());
    nodes.push_back(node);
  }
  ojson lists = ojson::array();
  for (std::size_t k = 0; k < cm.ownerLists().size(); ++k) {
    if (!listUsed[k])
      continue;
    ojson owners = ojson::array();
    for (int o : cm.ownerLists()[k])
      owners.push_back(inputs[static_cast<std::size_t>(o)].id);
    lists.push_back({{"index", k}, {"owners", owners}, {"colour", hexColour(listColours[k])}});
  }
  gltf["scenes"] = {{{"nodes", rootChildren}, {"extras", {{"revision", session.revision()}, {"owner_lists", lists}}}}};
  gltf["nodes"] = nodes;
  if (!meshes.empty()) {
    gltf["meshes"] = meshes;
    gltf["accessors"] = accessors;
    gltf["bufferViews"] = views;
    gltf["buffers"] = {{{"byteLength", bin.size()}}};
  }

  std::string jsonChunk = gltf.dump();
  while (jsonChunk.size() % 4)
    jsonChunk += ' ';
  while (bin.size() % 4)
    bin += '\0';
  std::string out;
  const std::size_t total = 12 + 8 + jsonChunk.size() + (bin.empty() ? 0 : 8 + bin.size());
  out.reserve(total);
  appendU32(out, 0x46546C67u); // "glTF"
  appendU32(out, 2);
  appendU32(out, static_cast<std::uint32_t>(total));
  appendU32(out, static_cast<std::uint32_t>(jsonChunk.size()));
  appendU32(out, 0x4E4F534Au); // "JSON"
  out += jsonChunk;
  if (!bin.empty()) {
    appendU32(out, static_cast<std::uint32_t>(bin.size()));
    appendU32(out, 0x004E4942u); // "BIN\0"
    out += bin;
  }
  return out;
}

} // namespace semform::session
