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

/// Flat-shaded triangles (three vertices each, so that each carries its
/// own colour) and their box.
struct Flat {
  std::vector<float> pos, nor, col;
  float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
  void add(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& n, const std::array<unsigned char, 3>& rgb) {
    for (const Vec3* p : {&a, &b, &c})
      for (int d = 0; d < 3; ++d) {
        const float x = static_cast<float>((*p)[d]);
        pos.push_back(x);
        lo[d] = std::min(lo[d], x), hi[d] = std::max(hi[d], x);
        nor.push_back(static_cast<float>(n[d]));
        col.push_back(static_cast<float>(rgb[static_cast<std::size_t>(d)]) / 255.0f);
      }
  }
};

using ListIndex = std::map<std::vector<int>, int>;

/// The index of a cell's owner list (0 when not found).
int listOf(const cells::Cell& cell, const ListIndex& listIndex) {
  const auto li = listIndex.find(cell.owners);
  return li == listIndex.end() ? 0 : li->second;
}

/// The list shown on most triangles (counted per list), for those where a
/// feature owns no voxel: its face is the feature's, not a grey wedge.
int mostShown(const std::map<int, std::size_t>& shown) {
  int usual = 0;
  std::size_t most = 0;
  for (const auto& [list, count] : shown)
    if (count > most) {
      most = count;
      usual = list;
    }
  return usual;
}

/// The feature's faces on the part as made: the pieces of its display
/// triangles with material on one side and none on the other (by the
/// cellular model: the material cell just behind, cellBehind's probes, and
/// none a voxel in front), their normals out of the material — a hole's
/// walls face into the hole, and the block's top has a hole where the hole
/// opens. Triangles are split in four, down to a voxel, only where another
/// feature's box is (`near`), where the side can change within them, and
/// there only while larger than that box or not showing the same near their
/// corners as at their centre; coloured by the material cell's owner list.
template <class ColourOf>
Flat partFaces(const nurbs::TriangleMesh& mesh, bool additive, int self, const std::vector<nurbs::Box3>& near,
               const cells::CellularModel& cm, const ListIndex& listIndex, const ColourOf& colourOf) {
  const double h = cm.voxelSize();
  Flat out;
  const auto material = [](const cells::Cell& c) { return c.material; };
  const auto owned = [self](const cells::Cell& c) {
    return std::find(c.owners.begin(), c.owners.end(), self) != c.owners.end();
  };
  struct Leaf {
    Vec3 a, b, c, m;
    int list; ///< -1: the solid owns no voxel there
  };
  std::vector<Leaf> leaves;
  // The smallest extent of the other features' boxes the piece meets (0: none).
  const auto nearExtent = [&](const Vec3& a, const Vec3& b, const Vec3& c) {
    nurbs::Box3 box;
    for (const Vec3* p : {&a, &b, &c})
      box.extend(*p);
    double e = 0;
    for (const nurbs::Box3& x : near)
      if (box.meets(x)) {
        const double k = (x.hi - x.lo).minCoeff();
        e = e > 0 ? std::min(e, k) : k;
      }
    return e;
  };
  // What the part shows at point q of a piece whose normal away from the
  // material is m: -2 nothing (material on both sides, a void took it, or a
  // void in empty space), -1 the solid's face where it owns no voxel (a fin
  // thinner than a voxel: the list it shows most), else the owner list.
  const auto showsAt = [&](const Vec3& q, const Vec3& m) {
    const int front = cm.cellAt(q + h * m);
    if (front >= 0 && cm.cells()[static_cast<std::size_t>(front)].material)
      return -2;
    // A solid's face: the cell just inside that it owns; a void's wall: the material around it.
    const int cell = additive ? cm.cellBehind(q, m, owned) : cm.cellBehind(q, m, material);
    if (cell < 0)
      return additive ? -1 : -2;
    const cells::Cell& cl = cm.cells()[static_cast<std::size_t>(cell)];
    return cl.material ? listOf(cl, listIndex) : -2;
  };
  // Iterative (a stack), so that deep splits of one large face cost no recursion.
  struct Piece {
    Vec3 a, b, c;
    int depth;
  };
  std::vector<Piece> stack;
  for (const auto& t : mesh.triangles) {
    stack.push_back({mesh.vertices[static_cast<std::size_t>(t[0])], mesh.vertices[static_cast<std::size_t>(t[1])],
                     mesh.vertices[static_cast<std::size_t>(t[2])], 0});
    while (!stack.empty()) {
      const Piece p = stack.back();
      stack.pop_back();
      const Vec3 n0 = (p.b - p.a).cross(p.c - p.a);
      if (!(n0.norm() > 0))
        continue;
      // Away from the material: a solid's outward normal, or into a void.
      const Vec3 m = (additive ? 1.0 : -1.0) * n0.normalized();
      const Vec3 centre = (p.a + p.b + p.c) / 3.0;
      const int shows = showsAt(centre, m);
      // Split where another feature's box is, unless the piece is smaller
      // than every such box (no feature hides inside it) and shows the same
      // near its three corners as at its centre; down to a voxel.
      const double longest = std::max({(p.b - p.a).norm(), (p.c - p.b).norm(), (p.a - p.c).norm()});
      const double extent = longest > h && p.depth < 16 ? nearExtent(p.a, p.b, p.c) : 0;
      bool split = extent > 0 && longest > extent;
      for (const Vec3* corner : {&p.a, &p.b, &p.c})
        split = split || (extent > 0 && showsAt(0.8 * *corner + 0.2 * centre, m) != shows);
      if (split) {
        const Vec3 ab = 0.5 * (p.a + p.b), bc = 0.5 * (p.b + p.c), ca = 0.5 * (p.c + p.a);
        stack.push_back({p.a, ab, ca, p.depth + 1});
        stack.push_back({ab, p.b, bc, p.depth + 1});
        stack.push_back({ca, bc, p.c, p.depth + 1});
        stack.push_back({ab, bc, ca, p.depth + 1});
        continue;
      }
      if (shows != -2)
        leaves.push_back({p.a, p.b, p.c, m, shows});
    }
  }
  // The lists shown, the usual one for the faces where the solid owns no voxel.
  std::map<int, std::size_t> shown;
  for (const Leaf& l : leaves)
    if (l.list >= 0)
      ++shown[l.list];
  const int usual = mostShown(shown);
  for (const Leaf& l : leaves) {
    const auto& rgb = colourOf(l.list >= 0 ? l.list : usual);
    if (additive)
      out.add(l.a, l.b, l.c, l.m, rgb);
    else
      out.add(l.a, l.c, l.b, l.m, rgb); // wound about the normal into the void
  }
  return out;
}

/// A void's whole surface (a subtractive feature's volume, drawn on the
/// page's toggle), each triangle coloured by the owner list of the cell
/// just inside it that the void owns, else the list the void shows most
/// (a thin edge where it owns no voxel is the void's, not a grey wedge).
template <class ColourOf>
Flat voidFaces(const nurbs::TriangleMesh& mesh, int self, const cells::CellularModel& cm, const ListIndex& listIndex,
               const ColourOf& colourOf) {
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
      triangleList[k] = listOf(cm.cells()[static_cast<std::size_t>(cell)], listIndex);
      ++shown[triangleList[k]];
    }
  }
  const int usual = mostShown(shown);
  Flat out;
  for (std::size_t k = 0; k < mesh.triangles.size(); ++k) {
    if (triangleList[k] == -2)
      continue;
    const auto& t = mesh.triangles[k];
    const Vec3 &a = mesh.vertices[static_cast<std::size_t>(t[0])], &b = mesh.vertices[static_cast<std::size_t>(t[1])],
               &c = mesh.vertices[static_cast<std::size_t>(t[2])];
    out.add(a, b, c, (b - a).cross(c - a).normalized(), colourOf(triangleList[k] >= 0 ? triangleList[k] : usual));
  }
  return out;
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

  ListIndex listIndex;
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
      ojson::array({{{"name", "part"},
                     {"pbrMetallicRoughness",
                      {{"baseColorFactor", {1, 1, 1, 1}}, {"metallicFactor", 0.0}, {"roughnessFactor", 0.7}}},
                     {"doubleSided", true}},
                    {{"name", "void"},
                     {"pbrMetallicRoughness",
                      {{"baseColorFactor", {1, 1, 1, 0.35}}, {"metallicFactor", 0.0}, {"roughnessFactor", 0.7}}},
                     {"alphaMode", "BLEND"},
                     {"doubleSided", true}}});
  ojson nodes = ojson::array(), meshes = ojson::array(), accessors = ojson::array(), views = ojson::array();
  ojson rootChildren = ojson::array();
  std::string bin;
  std::vector<char> listUsed(cm.ownerLists().size(), 0); // 1: on a void's volume only, 2: on the part

  // Each feature's box (its control points' hull), grown by a voxel: its
  // display triangles are split finer only where another feature's box is.
  std::vector<nurbs::Box3> boxes;
  for (const auto& f : model.features()) {
    nurbs::Box3 b = f.brep.controlBounds();
    if (!b.empty())
      b.lo -= Vec3::Constant(h), b.hi += Vec3::Constant(h);
    boxes.push_back(b);
  }
  const auto nearBoxes = [&](std::size_t fi) {
    std::vector<nurbs::Box3> out;
    for (std::size_t k = 0; k < boxes.size(); ++k)
      if (k != fi && boxes[fi].meets(boxes[k]))
        out.push_back(boxes[k]);
    return out;
  };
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
    ojson primitives = ojson::array();
    const auto addPrimitive = [&](const Flat& flat, int material) {
      if (flat.pos.empty())
        return;
      const std::size_t count = flat.pos.size() / 3;
      const int first = static_cast<int>(accessors.size());
      for (const auto* data : {&flat.pos, &flat.nor, &flat.col}) {
        views.push_back({{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", data->size() * sizeof(float)}});
        ojson acc = {{"bufferView", views.size() - 1}, {"componentType", 5126}, {"count", count}, {"type", "VEC3"}};
        if (data == &flat.pos)
          acc["min"] = {flat.lo[0], flat.lo[1], flat.lo[2]}, acc["max"] = {flat.hi[0], flat.hi[1], flat.hi[2]};
        accessors.push_back(acc);
        appendFloats(bin, *data);
      }
      primitives.push_back({{"attributes", {{"POSITION", first}, {"NORMAL", first + 1}, {"COLOR_0", first + 2}}},
                            {"material", material},
                            {"mode", 4}});
    };
    const auto colourOn = [&](char use) {
      return [&, use](int list) {
        char& u = listUsed[static_cast<std::size_t>(list)];
        u = std::max(u, use);
        return listColours[static_cast<std::size_t>(list)];
      };
    };
    addPrimitive(partFaces(mesh, additive, self, nearBoxes(fi), cm, listIndex, colourOn(2)), 0);
    if (!additive)
      addPrimitive(voidFaces(mesh, self, cm, listIndex, colourOn(1)), 1);
    ojson node = {{"name", f.id},
                  {"extras", {{"feature", f.id}, {"class", f.className}, {"additive", additive}, {"index", fi}}}};
    if (!primitives.empty()) {
      meshes.push_back({{"name", f.id}, {"primitives", primitives}});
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
    lists.push_back(
        {{"index", k}, {"owners", owners}, {"colour", hexColour(listColours[k])}, {"on_part", listUsed[k] == 2}});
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
