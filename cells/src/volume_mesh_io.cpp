// The volume mesh's measures and files (no CGAL here: the mesher is
// volume_mesh.cpp). Gmsh 4.1 and VTK XML are written by hand: neither format
// has a writer in a Debian library semform links (Gmsh's own API would add
// libgmsh for two text formats; VTK's for one), and both are plain, fully
// documented layouts (gmsh.info/doc/texinfo/gmsh.html#MSH-file-format;
// the VTK file formats guide).

#include "semform/cells/volume_mesh.h"
#include "semform/nurbs/atomic_write.h"
#include "semform/nurbs/error.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <numbers>
#include <ostream>
#include <set>
#include <tuple>

namespace semform::cells {

namespace {

constexpr double kDegree = 180 / std::numbers::pi;

const Vec3& vertex(const VolumeMesh& m, int i) {
  return m.vertices[static_cast<std::size_t>(i)];
}

double tetVolume(const VolumeMesh& m, const VolumeMesh::Tetrahedron& t) {
  const Vec3 &a = vertex(m, t.v[0]), &b = vertex(m, t.v[1]), &c = vertex(m, t.v[2]), &d = vertex(m, t.v[3]);
  return (b - a).cross(c - a).dot(d - a) / 6;
}

/// The six dihedral angles' minimum (degrees) and circumradius / shortest edge.
std::pair<double, double> tetQuality(const VolumeMesh& m, const VolumeMesh::Tetrahedron& t) {
  const Vec3 p[4] = {vertex(m, t.v[0]), vertex(m, t.v[1]), vertex(m, t.v[2]), vertex(m, t.v[3])};
  // Face k is opposite vertex k; its outward normal.
  Vec3 n[4];
  for (int k = 0; k < 4; ++k) {
    const Vec3 &a = p[(k + 1) % 4], &b = p[(k + 2) % 4], &c = p[(k + 3) % 4];
    Vec3 v = (b - a).cross(c - a);
    if (v.dot(p[k] - a) > 0)
      v = -v;
    n[k] = v.normalized();
  }
  double minAngle = 180;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j)
      minAngle = std::min(minAngle, (std::numbers::pi - std::acos(std::clamp(n[i].dot(n[j]), -1.0, 1.0))) * kDegree);
  double shortest = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j)
      shortest = std::min(shortest, (p[i] - p[j]).norm());
  // Circumcentre: solve 2 (p_k − p_0) · x = |p_k|² − |p_0|² relative to p_0.
  Eigen::Matrix3d A;
  Vec3 rhs;
  for (int k = 1; k < 4; ++k) {
    const Vec3 d = p[k] - p[0];
    A.row(k - 1) = 2 * d.transpose();
    rhs[k - 1] = d.squaredNorm();
  }
  const double radius = A.colPivHouseholderQr().solve(rhs).norm();
  return {minAngle, shortest > 0 ? radius / shortest : std::numeric_limits<double>::infinity()};
}

double triangleArea(const VolumeMesh& m, const VolumeMesh::Triangle& t) {
  return 0.5 * (vertex(m, t.v[1]) - vertex(m, t.v[0])).cross(vertex(m, t.v[2]) - vertex(m, t.v[0])).norm();
}

double minTriangleAngle(const VolumeMesh& m, const VolumeMesh::Triangle& t) {
  double out = 180;
  for (int k = 0; k < 3; ++k) {
    const Vec3 a = vertex(m, t.v[static_cast<std::size_t>((k + 1) % 3)]) - vertex(m, t.v[static_cast<std::size_t>(k)]);
    const Vec3 b = vertex(m, t.v[static_cast<std::size_t>((k + 2) % 3)]) - vertex(m, t.v[static_cast<std::size_t>(k)]);
    out = std::min(out, std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * kDegree);
  }
  return out;
}

std::string ownerNames(const CellularModel& model, int cell, const VolumeMeshNames& names) {
  std::string s;
  for (const int f : model.cells()[static_cast<std::size_t>(cell)].owners)
    s += (s.empty() ? "" : "+") + names.featureIds[static_cast<std::size_t>(f)];
  return s;
}

/// What both writers name: the cells meshed (their physical names unique:
/// `@<cell id>` added where pieces share an owner list), the patches and
/// the interfaces, in sorted order.
struct Groups {
  std::vector<int> cells;                      ///< cell ids with tetrahedra, sorted
  std::map<int, std::string> cellName;         ///< cell id -> `cell:<owners>`
  std::vector<std::pair<int, int>> patches;    ///< (feature, face), sorted
  std::vector<std::pair<int, int>> interfaces; ///< (cellA, cellB), sorted
  /// Surface entities: (cell, other, feature, face) — the triangles are sorted so.
  std::vector<std::tuple<int, int, int, int>> surfaces;
};

Groups groupsOf(const VolumeMesh& mesh, const CellularModel& model, const VolumeMeshNames& names) {
  Groups g;
  std::set<int> cells;
  for (const auto& t : mesh.tetrahedra)
    cells.insert(t.cell);
  g.cells.assign(cells.begin(), cells.end());
  std::map<std::string, int> uses;
  for (const int c : g.cells)
    ++uses[ownerNames(model, c, names)];
  for (const int c : g.cells) {
    const std::string o = ownerNames(model, c, names);
    g.cellName[c] = "cell:" + o + (uses[o] > 1 ? "@" + std::to_string(c) : "");
  }
  std::set<std::pair<int, int>> patches, interfaces;
  for (const auto& t : mesh.triangles) {
    patches.insert({t.feature, t.face});
    if (t.other >= 0)
      interfaces.insert({t.cell, t.other});
    const auto key = std::make_tuple(t.cell, t.other, t.feature, t.face);
    if (g.surfaces.empty() || g.surfaces.back() != key)
      g.surfaces.push_back(key);
  }
  g.patches.assign(patches.begin(), patches.end());
  g.interfaces.assign(interfaces.begin(), interfaces.end());
  return g;
}

std::string interfaceName(const Groups& g, int a, int b) {
  return "interface:" + g.cellName.at(a).substr(5) + "|" + g.cellName.at(b).substr(5);
}

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char c : s)
    out += c == '"' ? '\'' : c;
  return out + "\"";
}

void writeMsh(std::ostream& os, const VolumeMesh& mesh, const CellularModel& model, const VolumeMeshNames& names) {
  const Groups g = groupsOf(mesh, model, names);
  os.precision(17);
  os << "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n";
  // Physical tags: volumes 1.., patches 1.., interfaces after the patches.
  std::map<int, int> cellTag;
  std::map<std::pair<int, int>, int> patchTag, interfaceTag;
  int tag = 0;
  for (const int c : g.cells)
    cellTag[c] = ++tag;
  tag = 0;
  for (const auto& p : g.patches)
    patchTag[p] = ++tag;
  for (const auto& i : g.interfaces)
    interfaceTag[i] = ++tag;
  os << "$PhysicalNames\n" << g.cells.size() + g.patches.size() + g.interfaces.size() << "\n";
  for (const int c : g.cells)
    os << "3 " << cellTag[c] << " " << quoted(g.cellName.at(c)) << "\n";
  for (const auto& p : g.patches)
    os << "2 " << patchTag[p] << " " << quoted(names.patch(p.first, p.second)) << "\n";
  for (const auto& i : g.interfaces)
    os << "2 " << interfaceTag[i] << " " << quoted(interfaceName(g, i.first, i.second)) << "\n";
  os << "$EndPhysicalNames\n";

  // Entities: surface s + 1 is g.surfaces[s]; volume v + 1 is g.cells[v].
  const auto boxOf = [&](const auto& indices) {
    nurbs::Box3 b;
    for (const int i : indices)
      b.extend(vertex(mesh, i));
    return b;
  };
  std::vector<nurbs::Box3> surfaceBox(g.surfaces.size()), volumeBox(g.cells.size());
  std::vector<int> surfaceOf(mesh.triangles.size());
  {
    std::size_t s = 0;
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
      const auto& tr = mesh.triangles[t];
      while (g.surfaces[s] != std::make_tuple(tr.cell, tr.other, tr.feature, tr.face))
        ++s;
      surfaceOf[t] = static_cast<int>(s);
      const auto b = boxOf(tr.v);
      surfaceBox[s].extend(b.lo);
      surfaceBox[s].extend(b.hi);
    }
  }
  std::map<int, std::size_t> volumeIndex;
  for (std::size_t v = 0; v < g.cells.size(); ++v)
    volumeIndex[g.cells[v]] = v;
  for (const auto& t : mesh.tetrahedra) {
    const auto b = boxOf(t.v);
    auto& vb = volumeBox[volumeIndex[t.cell]];
    vb.extend(b.lo);
    vb.extend(b.hi);
  }
  const auto writeBox = [&](const nurbs::Box3& b) {
    os << b.lo.x() << " " << b.lo.y() << " " << b.lo.z() << " " << b.hi.x() << " " << b.hi.y() << " " << b.hi.z();
  };
  os << "$Entities\n0 0 " << g.surfaces.size() << " " << g.cells.size() << "\n";
  for (std::size_t s = 0; s < g.surfaces.size(); ++s) {
    const auto& [cell, other, feature, face] = g.surfaces[s];
    os << s + 1 << " ";
    writeBox(surfaceBox[s]);
    std::vector<int> tags = {patchTag[{feature, face}]};
    if (other >= 0)
      tags.push_back(interfaceTag[{cell, other}]);
    os << " " << tags.size();
    for (const int t : tags)
      os << " " << t;
    os << " 0\n";
  }
  for (std::size_t v = 0; v < g.cells.size(); ++v) {
    os << v + 1 << " ";
    writeBox(volumeBox[v]);
    os << " 1 " << cellTag[g.cells[v]];
    std::vector<long> bounding;
    for (std::size_t s = 0; s < g.surfaces.size(); ++s) {
      if (std::get<0>(g.surfaces[s]) == g.cells[v])
        bounding.push_back(static_cast<long>(s + 1));
      else if (std::get<1>(g.surfaces[s]) == g.cells[v])
        bounding.push_back(-static_cast<long>(s + 1));
    }
    os << " " << bounding.size();
    for (const long b : bounding)
      os << " " << b;
    os << "\n";
  }
  os << "$EndEntities\n";

  // Nodes: each on the first surface entity that uses it, else on its first volume.
  std::vector<int> entityOf(mesh.vertices.size(), -1); // surfaces 0.., volumes after them
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (const int v : mesh.triangles[t].v)
      if (entityOf[static_cast<std::size_t>(v)] < 0)
        entityOf[static_cast<std::size_t>(v)] = surfaceOf[t];
  const int volumeBase = static_cast<int>(g.surfaces.size());
  for (const auto& t : mesh.tetrahedra)
    for (const int v : t.v)
      if (entityOf[static_cast<std::size_t>(v)] < 0)
        entityOf[static_cast<std::size_t>(v)] = volumeBase + static_cast<int>(volumeIndex[t.cell]);
  std::vector<std::vector<std::size_t>> nodesOf(g.surfaces.size() + g.cells.size());
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
    if (entityOf[v] >= 0)
      nodesOf[static_cast<std::size_t>(entityOf[v])].push_back(v);
  std::size_t blocks = 0, used = 0;
  for (const auto& n : nodesOf)
    if (!n.empty()) {
      ++blocks;
      used += n.size();
    }
  os << "$Nodes\n" << blocks << " " << used << " 1 " << mesh.vertices.size() << "\n";
  for (std::size_t e = 0; e < nodesOf.size(); ++e) {
    if (nodesOf[e].empty())
      continue;
    const bool surface = e < g.surfaces.size();
    os << (surface ? 2 : 3) << " " << (surface ? e + 1 : e - g.surfaces.size() + 1) << " 0 " << nodesOf[e].size()
       << "\n";
    for (const std::size_t v : nodesOf[e])
      os << v + 1 << "\n";
    for (const std::size_t v : nodesOf[e])
      os << mesh.vertices[v].x() << " " << mesh.vertices[v].y() << " " << mesh.vertices[v].z() << "\n";
  }
  os << "$EndNodes\n";

  // Elements: triangles (type 2) per surface entity, then tetrahedra (type 4) per volume.
  std::vector<std::vector<std::size_t>> tetsOf(g.cells.size());
  for (std::size_t t = 0; t < mesh.tetrahedra.size(); ++t)
    tetsOf[volumeIndex[mesh.tetrahedra[t].cell]].push_back(t);
  std::size_t elementBlocks = g.surfaces.size();
  for (const auto& ts : tetsOf)
    elementBlocks += ts.empty() ? 0 : 1;
  const std::size_t elements = mesh.triangles.size() + mesh.tetrahedra.size();
  os << "$Elements\n" << elementBlocks << " " << elements << " 1 " << elements << "\n";
  std::size_t id = 0;
  for (std::size_t s = 0, t = 0; s < g.surfaces.size(); ++s) {
    std::size_t end = t;
    while (end < mesh.triangles.size() && surfaceOf[end] == static_cast<int>(s))
      ++end;
    os << "2 " << s + 1 << " 2 " << end - t << "\n";
    for (; t < end; ++t) {
      const auto& tr = mesh.triangles[t];
      os << ++id << " " << tr.v[0] + 1 << " " << tr.v[1] + 1 << " " << tr.v[2] + 1 << "\n";
    }
  }
  for (std::size_t v = 0; v < g.cells.size(); ++v) {
    if (tetsOf[v].empty())
      continue;
    os << "3 " << v + 1 << " 4 " << tetsOf[v].size() << "\n";
    for (const std::size_t t : tetsOf[v]) {
      const auto& te = mesh.tetrahedra[t];
      os << ++id << " " << te.v[0] + 1 << " " << te.v[1] + 1 << " " << te.v[2] + 1 << " " << te.v[3] + 1 << "\n";
    }
  }
  os << "$EndElements\n";
}

/// VTK XML, the arrays as raw appended data (UInt64 byte counts first).
class Appended {
public:
  template <class T> std::string array(const char* type, const char* name, int components, const std::vector<T>& v) {
    std::string head = std::string("<DataArray type=\"") + type + "\" Name=\"" + name + "\"";
    if (components > 1)
      head += " NumberOfComponents=\"" + std::to_string(components) + "\"";
    head += " format=\"appended\" offset=\"" + std::to_string(data_.size()) + "\"/>\n";
    const std::uint64_t bytes = v.size() * sizeof(T);
    data_.append(reinterpret_cast<const char*>(&bytes), sizeof bytes);
    data_.append(reinterpret_cast<const char*>(v.data()), bytes);
    return head;
  }
  const std::string& data() const { return data_; }

private:
  std::string data_;
};

std::vector<std::uint8_t> joinedNames(const std::vector<std::string>& names) {
  std::vector<std::uint8_t> out;
  for (const auto& n : names) {
    out.insert(out.end(), n.begin(), n.end());
    out.push_back('\n');
  }
  return out;
}

void writeVtu(std::ostream& os, const VolumeMesh& mesh, const CellularModel& model, const VolumeMeshNames& names) {
  const Groups g = groupsOf(mesh, model, names);
  std::map<std::pair<int, int>, int> patchIndex;
  std::vector<std::string> faceNames;
  for (const auto& p : g.patches) {
    patchIndex[p] = static_cast<int>(faceNames.size());
    faceNames.push_back(names.patch(p.first, p.second));
  }
  std::vector<std::string> lists;
  for (const auto& l : model.ownerLists()) {
    std::string s;
    for (const int f : l)
      s += (s.empty() ? "" : "+") + names.featureIds[static_cast<std::size_t>(f)];
    lists.push_back(s);
  }
  std::map<std::vector<int>, int> listId;
  for (std::size_t l = 0; l < model.ownerLists().size(); ++l)
    listId.emplace(model.ownerLists()[l], static_cast<int>(l));
  const auto ownersOf = [&](int cell) { return listId.at(model.cells()[static_cast<std::size_t>(cell)].owners); };

  std::vector<double> points;
  for (const Vec3& v : mesh.vertices)
    points.insert(points.end(), {v.x(), v.y(), v.z()});
  std::vector<std::int64_t> connectivity, offsets;
  std::vector<std::uint8_t> types;
  std::vector<std::int32_t> cell, owners, other, face;
  for (const auto& t : mesh.tetrahedra) {
    connectivity.insert(connectivity.end(), t.v.begin(), t.v.end());
    offsets.push_back(static_cast<std::int64_t>(connectivity.size()));
    types.push_back(10); // VTK_TETRA
    cell.push_back(t.cell);
    owners.push_back(ownersOf(t.cell));
    other.push_back(-1);
    face.push_back(-1);
  }
  for (const auto& t : mesh.triangles) {
    connectivity.insert(connectivity.end(), t.v.begin(), t.v.end());
    offsets.push_back(static_cast<std::int64_t>(connectivity.size()));
    types.push_back(5); // VTK_TRIANGLE
    cell.push_back(t.cell);
    owners.push_back(ownersOf(t.cell));
    other.push_back(t.other);
    face.push_back(patchIndex.at({t.feature, t.face}));
  }
  Appended a;
  std::string xml = "<?xml version=\"1.0\"?>\n"
                    "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
                    "header_type=\"UInt64\">\n<UnstructuredGrid>\n<FieldData>\n";
  xml += a.array("UInt8", "face_names", 1, joinedNames(faceNames));
  xml += a.array("UInt8", "owner_lists", 1, joinedNames(lists));
  xml += "</FieldData>\n<Piece NumberOfPoints=\"" + std::to_string(mesh.vertices.size()) + "\" NumberOfCells=\"" +
         std::to_string(types.size()) + "\">\n<Points>\n";
  xml += a.array("Float64", "Points", 3, points);
  xml += "</Points>\n<Cells>\n";
  xml += a.array("Int64", "connectivity", 1, connectivity);
  xml += a.array("Int64", "offsets", 1, offsets);
  xml += a.array("UInt8", "types", 1, types);
  xml += "</Cells>\n<CellData>\n";
  xml += a.array("Int32", "cell", 1, cell);
  xml += a.array("Int32", "owners", 1, owners);
  xml += a.array("Int32", "other", 1, other);
  xml += a.array("Int32", "face", 1, face);
  xml += "</CellData>\n</Piece>\n</UnstructuredGrid>\n<AppendedData encoding=\"raw\">\n_";
  os << xml;
  os.write(a.data().data(), static_cast<std::streamsize>(a.data().size()));
  os << "\n</AppendedData>\n</VTKFile>\n";
}

} // namespace

std::string VolumeMeshNames::patch(int feature, int face) const {
  if (feature < 0 || face < 0)
    return "unnamed";
  return featureIds[static_cast<std::size_t>(feature)] + "." +
         faceNames[static_cast<std::size_t>(feature)][static_cast<std::size_t>(face)];
}

VolumeMeshFormat volumeMeshFormat(const std::string& path) {
  requireValidPath(path, "the mesh file");
  const auto ends = [&](const std::string& e) {
    return path.size() >= e.size() && path.compare(path.size() - e.size(), e.size(), e) == 0;
  };
  if (ends(".msh"))
    return VolumeMeshFormat::Gmsh41;
  if (ends(".vtu"))
    return VolumeMeshFormat::Vtu;
  throw InputError(path, "the mesh file must end in .msh (Gmsh 4.1) or .vtu (VTK XML)");
}

VolumeMeshMeasures measureMesh(const VolumeMesh& mesh) {
  VolumeMeshMeasures out;
  std::map<int, VolumeMeshMeasures::Subdomain> sub;
  out.minDihedralDegrees = 180;
  for (const auto& t : mesh.tetrahedra) {
    auto& s = sub[t.cell];
    s.cell = t.cell;
    ++s.tetrahedra;
    s.volume += tetVolume(mesh, t);
    const auto [angle, ratio] = tetQuality(mesh, t);
    out.minDihedralDegrees = std::min(out.minDihedralDegrees, angle);
    out.maxRadiusEdgeRatio = std::max(out.maxRadiusEdgeRatio, ratio);
  }
  std::map<std::pair<int, int>, VolumeMeshMeasures::Patch> patch;
  std::map<std::pair<int, int>, VolumeMeshMeasures::Interface> iface;
  out.minSurfaceAngleDegrees = mesh.triangles.empty() ? 0 : 180;
  for (const auto& t : mesh.triangles) {
    const double area = triangleArea(mesh, t);
    out.minSurfaceAngleDegrees = std::min(out.minSurfaceAngleDegrees, minTriangleAngle(mesh, t));
    const double deviation = t.deviation; // its feature's tessellation error included
    auto& p = patch[{t.feature, t.face}];
    p.feature = t.feature;
    p.face = t.face;
    ++p.triangles;
    p.area += area;
    // The surface over the triangle is tilted by `tilt` against it (area
    // 1/cos larger) and lies within `deviation` of it.
    p.areaError += area * (1 / std::max(std::cos(t.tilt), 1e-3) - 1) + 2 * deviation * std::sqrt(area);
    for (const int c : {t.cell, t.other})
      if (c >= 0)
        sub[c].volumeError += area * deviation;
    if (t.other >= 0) {
      auto& i = iface[{t.cell, t.other}];
      i.cellA = t.cell;
      i.cellB = t.other;
      ++i.triangles;
      i.area += area;
    }
  }
  // A patch's boundary (edges of one of its triangles only) lies on feature
  // curves placed within edgeTolerance.
  {
    std::map<std::tuple<int, int, int, int>, int> uses; // (feature, face, v0 < v1)
    for (const auto& t : mesh.triangles)
      for (int k = 0; k < 3; ++k) {
        int a = t.v[static_cast<std::size_t>(k)], b = t.v[static_cast<std::size_t>((k + 1) % 3)];
        if (a > b)
          std::swap(a, b);
        ++uses[{t.feature, t.face, a, b}];
      }
    for (const auto& [key, n] : uses)
      if (n == 1) {
        const auto& [feature, face, a, b] = key;
        patch[{feature, face}].areaError += (vertex(mesh, a) - vertex(mesh, b)).norm() * mesh.edgeTolerance;
      }
  }
  if (mesh.tetrahedra.empty())
    out.minDihedralDegrees = 0;
  for (auto& [k, s] : sub)
    out.subdomains.push_back(s);
  for (auto& [k, p] : patch)
    out.patches.push_back(p);
  for (auto& [k, i] : iface)
    out.interfaces.push_back(i);
  return out;
}

void writeVolumeMesh(const std::string& path, const VolumeMesh& mesh, const CellularModel& model,
                     const VolumeMeshNames& names) {
  if (volumeMeshFormat(path) == VolumeMeshFormat::Gmsh41)
    writeFileAtomically(path, [&](std::ostream& os) { writeMsh(os, mesh, model, names); });
  else
    writeFileAtomically(
        path, [&](std::ostream& os) { writeVtu(os, mesh, model, names); }, true);
}

} // namespace semform::cells
