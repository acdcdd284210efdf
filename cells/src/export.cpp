#include "semform/cells/export.h"

#include "cellular_model_internal.h"
#include "semform/nurbs/atomic_write.h"
#include "semform/nurbs/error.h"

#include <Iex.h>
#include <ImfChannelList.h>
#include <ImfDoubleAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <ImfVecAttribute.h>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <openvdb/io/Stream.h>
#include <openvdb/tools/Composite.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/LevelSetMeasure.h>
#include <openvdb/tools/VolumeToMesh.h>

namespace semform::cells {

namespace fs = std::filesystem;

openvdb::FloatGrid::Ptr modelLevelSet(const std::vector<FeatureInput>& features) {
  openvdb::FloatGrid::Ptr model;
  for (const auto& f : features) {
    const auto& g = *f.levelSet.impl().sdf();
    if (!model) {
      model = f.additive ? g.deepCopy() : openvdb::FloatGrid::Ptr();
      continue;
    }
    model = f.additive ? openvdb::tools::csgUnionCopy(*model, g) : openvdb::tools::csgDifferenceCopy(*model, g);
  }
  if (!model)
    throw InputError("features", "the model has no additive feature: there is no material to export");
  model->setName("model");
  model->setGridClass(openvdb::GRID_LEVEL_SET);
  return model;
}

ModelMeasures measureModel(const std::vector<FeatureInput>& features) {
  const auto model = modelLevelSet(features);
  return {openvdb::tools::levelSetVolume(*model), openvdb::tools::levelSetArea(*model)};
}

namespace {

/// The owner-list table with feature ids (entry 0: the empty list).
nlohmann::json ownerListTable(const std::vector<FeatureInput>& features, const CellularModel& cm) {
  nlohmann::json table = nlohmann::json::array();
  for (const auto& l : cm.ownerLists()) {
    nlohmann::json ids = nlohmann::json::array();
    for (int i : l)
      ids.push_back(features[static_cast<std::size_t>(i)].id);
    table.push_back(ids);
  }
  return table;
}

/// Writes the grids with the file metadata plus `grids`, the file's grid
/// list with value types (readable where a grid type is not).
void writeVdbAtomically(const std::string& path, const openvdb::GridPtrVec& grids, openvdb::MetaMap meta) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& g : grids)
    list.push_back({{"name", g->getName()}, {"type", g->valueType()}});
  meta.insertMeta("grids", openvdb::StringMetadata(list.dump()));
  // Through our own stream (openvdb::io::Stream, the same format as
  // io::File without the grid offsets, which readers do not need):
  // io::File opens its own std::ofstream and never looks at its state, so a
  // full disk left a truncated model.vdb in place.
  writeFileAtomically(
      path, [&](std::ostream& out) { openvdb::io::Stream(out).write(grids, meta); }, true);
}

/// Imf::OStream over a std::ostream (the atomic writer's), so that OpenEXR
/// writes where its state is checked.
class ExrStream : public Imf::OStream {
public:
  ExrStream(std::ostream& os, const std::string& name) : Imf::OStream(name.c_str()), os_(os) {}
  void write(const char c[], int n) override {
    os_.write(c, n);
    if (!os_)
      throw Iex::IoExc("writing failed");
  }
  uint64_t tellp() override { return static_cast<uint64_t>(os_.tellp()); }
  void seekp(uint64_t pos) override {
    os_.seekp(static_cast<std::streamoff>(pos));
    if (!os_)
      throw Iex::IoExc("seeking failed");
  }

private:
  std::ostream& os_;
};

} // namespace

ExportSummary exportModel(const std::string& dir, const std::vector<FeatureInput>& features, const CellularModel& cm,
                          const std::vector<std::vector<std::string>>& faceNames, const ExportOptions& options) {
  std::error_code ec;
  requireValidPath(dir, "the output folder");
  fs::create_directories(dir, ec);
  if (ec)
    throw InputError(dir, "cannot create the output folder: " + ec.message());
  ExportSummary sum;
  const auto& impl = cm.impl();
  // --- model.vdb (float level sets) and labels.vdb (Int32 grids) ---
  // Two files because Debian's pyopenvdb cannot open Int32 grids at all (not
  // even their metadata): model.vdb stays readable there (CLI.md export).
  openvdb::GridPtrVec grids, intGrids;
  for (const auto& f : features) {
    auto sdf = f.levelSet.impl().sdf()->deepCopy();
    sdf->setName(f.id);
    grids.push_back(sdf);
    auto faces = f.levelSet.impl().faces()->deepCopy();
    faces->setName(f.id + ".face");
    intGrids.push_back(faces);
  }
  const auto model = modelLevelSet(features);
  grids.push_back(model);
  auto labels = labelGrid(impl);
  intGrids.insert(intGrids.begin(), labels);
  for (const auto& g : grids)
    sum.grids.push_back(g->getName());
  for (const auto& g : intGrids)
    sum.labelGrids.push_back(g->getName());
  openvdb::MetaMap meta;
  meta.insertMeta("units", openvdb::StringMetadata(options.units));
  meta.insertMeta("voxel_size", openvdb::DoubleMetadata(cm.voxelSize()));
  meta.insertMeta("owner_lists", openvdb::StringMetadata(ownerListTable(features, cm).dump()));
  nlohmann::json ids = nlohmann::json::array();
  for (const auto& f : features)
    ids.push_back(f.id);
  meta.insertMeta("features", openvdb::StringMetadata(ids.dump()));
  sum.vdbPath = (fs::path(dir) / "model.vdb").string();
  sum.labelsPath = (fs::path(dir) / "labels.vdb").string();
  writeVdbAtomically(sum.vdbPath, grids, meta);
  writeVdbAtomically(sum.labelsPath, intGrids, meta);
  // --- EXR slices across one axis ---
  if (options.slicesAxis) {
    const int ax = options.slicesAxis == 'x' ? 0 : options.slicesAxis == 'y' ? 1 : options.slicesAxis == 'z' ? 2 : -1;
    if (ax < 0)
      throw InputError("slices", std::string("the slice axis must be x, y or z, got '") + options.slicesAxis + "'");
    const fs::path sliceDir = fs::path(dir) / "slices";
    fs::create_directories(sliceDir, ec);
    if (ec)
      throw InputError(sliceDir.string(), "cannot create the slices folder: " + ec.message());
    openvdb::CoordBBox box = model->evalActiveVoxelBoundingBox();
    const double h = cm.voxelSize();
    const std::string ownerLists = ownerListTable(features, cm).dump();
    const int u = (ax + 1) % 3, v = (ax + 2) % 3; // image axes
    const int W = box.dim()[u], H = box.dim()[v];
    std::vector<float> dist(static_cast<std::size_t>(W * H));
    std::vector<unsigned int> lab(static_cast<std::size_t>(W * H));
    const auto macc = model->getConstAccessor();
    const auto lacc = labels->getConstAccessor();
    for (int k = box.min()[ax]; k <= box.max()[ax]; ++k) {
      for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) {
          openvdb::Coord c;
          c[ax] = k;
          c[u] = box.min()[u] + i;
          c[v] = box.max()[v] - j; // image rows top to bottom
          dist[static_cast<std::size_t>(j * W + i)] = macc.getValue(c);
          lab[static_cast<std::size_t>(j * W + i)] = static_cast<unsigned int>(std::max(0, lacc.getValue(c)));
        }
      char name[64];
      std::snprintf(name, sizeof name, "slice_%c_%05d.exr", options.slicesAxis, k - box.min()[ax]);
      const std::string finalPath = (sliceDir / name).string();
      const auto writeSlice = [&](std::ostream& os) {
        Imf::Header header(W, H);
        // Where the slice lies: pixel (i, j) is world voxel `semform:origin_index`
        // + i along `semform:right` − j along `semform:up` (rows run top to
        // bottom), its centre at (index + 1/2)·h.
        openvdb::Coord o;
        o[ax] = k;
        o[u] = box.min()[u];
        o[v] = box.max()[v];
        const char axes[] = "xyz";
        header.insert("semform:voxel_size", Imf::DoubleAttribute(h));
        header.insert("semform:units", Imf::StringAttribute(options.units));
        header.insert("semform:axis", Imf::StringAttribute(std::string(1, axes[ax])));
        header.insert("semform:index", Imf::IntAttribute(k));
        header.insert("semform:right", Imf::StringAttribute(std::string(1, axes[u])));
        header.insert("semform:up", Imf::StringAttribute(std::string(1, axes[v])));
        header.insert("semform:origin_index", Imf::V3iAttribute(Imath::V3i(o[0], o[1], o[2])));
        header.insert("semform:origin",
                      Imf::V3dAttribute(Imath::V3d((o[0] + 0.5) * h, (o[1] + 0.5) * h, (o[2] + 0.5) * h)));
        header.insert("semform:owner_lists", Imf::StringAttribute(ownerLists));
        header.channels().insert("distance", Imf::Channel(Imf::FLOAT));
        header.channels().insert("label", Imf::Channel(Imf::UINT));
        ExrStream stream(os, finalPath);
        Imf::OutputFile file(stream, header);
        Imf::FrameBuffer fb;
        fb.insert("distance", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(dist.data()), sizeof(float),
                                         sizeof(float) * static_cast<std::size_t>(W)));
        fb.insert("label", Imf::Slice(Imf::UINT, reinterpret_cast<char*>(lab.data()), sizeof(unsigned int),
                                      sizeof(unsigned int) * static_cast<std::size_t>(W)));
        file.setFrameBuffer(fb);
        file.writePixels(H);
      };
      writeFileAtomically(finalPath, writeSlice, true);
      ++sum.slices;
    }
  }
  // --- model.ply: boundary mesh labelled by cell and feature face ---
  std::vector<openvdb::Vec3s> pts;
  std::vector<openvdb::Vec3I> tris;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(*model, pts, tris, quads, 0.0, 0.0);
  // volumeToMesh winds a level set's polygons inward (negative signed
  // volume); PLY readers and `solve --mesh` expect outward: reversed here.
  for (auto& t : tris)
    std::swap(t[1], t[2]);
  for (const auto& q : quads) {
    tris.emplace_back(q[0], q[2], q[1]);
    tris.emplace_back(q[0], q[3], q[2]);
  }
  std::vector<std::string> labelNames;
  std::map<std::string, int> labelIndex;
  std::vector<int> triLabel(tris.size(), -1), triCell(tris.size(), -1);
  const double h = cm.voxelSize();
  for (std::size_t t = 0; t < tris.size(); ++t) {
    const openvdb::Vec3d a = pts[tris[t][0]], b = pts[tris[t][1]], c = pts[tris[t][2]];
    const openvdb::Vec3d cen = (a + b + c) / 3.0;
    openvdb::Vec3d n = (b - a).cross(c - a);
    const double len = n.length();
    if (len > 0)
      n /= len;
    // The material cell just inside (against the outward normal; both sides tried).
    for (double s : {-0.5, 0.5}) {
      const openvdb::Vec3d in = cen + s * h * n;
      const int cell = cm.cellAt(Vec3(in.x(), in.y(), in.z()));
      if (cell >= 0 && cm.cells()[static_cast<std::size_t>(cell)].material) {
        triCell[t] = cell;
        break;
      }
    }
    // The feature face lying there: the feature whose surface is nearest.
    double best = 1e300;
    std::string label;
    for (std::size_t f = 0; f < features.size(); ++f) {
      const Vec3 p(cen.x(), cen.y(), cen.z());
      const double d = std::abs(features[f].levelSet.distance(p));
      const int fid = features[f].levelSet.faceId(p);
      if (fid >= 0 && d < best) {
        best = d;
        const auto& names = faceNames[f];
        label =
            features[f].id + "." +
            (static_cast<std::size_t>(fid) < names.size() ? names[static_cast<std::size_t>(fid)] : std::to_string(fid));
      }
    }
    if (!label.empty()) {
      auto [it, added] = labelIndex.emplace(label, static_cast<int>(labelNames.size()));
      if (added)
        labelNames.push_back(label);
      triLabel[t] = it->second;
    }
  }
  sum.plyPath = (fs::path(dir) / "model.ply").string();
  sum.boundaryTriangles = tris.size();
  writeFileAtomically(sum.plyPath, [&](std::ostream& o) {
    o << "ply\nformat ascii 1.0\ncomment semform model boundary, voxel size " << h << " " << options.units << "\n";
    for (std::size_t i = 0; i < labelNames.size(); ++i)
      o << "comment face_label " << i << " " << labelNames[i] << "\n";
    o << "element vertex " << pts.size() << "\nproperty float x\nproperty float y\nproperty float z\n";
    o << "element face " << tris.size()
      << "\nproperty list uchar int vertex_indices\nproperty int face_label\nproperty int cell\nend_header\n";
    for (const auto& p : pts)
      o << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
    for (std::size_t t = 0; t < tris.size(); ++t)
      o << "3 " << tris[t][0] << ' ' << tris[t][1] << ' ' << tris[t][2] << ' ' << triLabel[t] << ' ' << triCell[t]
        << '\n';
  });
  return sum;
}

} // namespace semform::cells
