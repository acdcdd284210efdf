#include "semform/cells/export.h"

#include "cellular_model_internal.h"
#include "nanovdb_export.h"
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
#include <array>
#include <bit>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <openvdb/io/Stream.h>
#include <openvdb/tools/Composite.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/LevelSetMeasure.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <optional>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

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
  // The distance grids are made on first use, one feature at a time inside
  // (OpenVDB's mesh to volume, which keeps two cores busy only on large
  // features): made here for all the features at once (block + 100 rods:
  // 8.2 s -> 6.0 s).
  tbb::parallel_for(std::size_t{0}, features.size(), [&](std::size_t i) {
    if (features[i].levelSet.occupancy())
      features[i].levelSet.impl().sdf();
  });
  for (std::size_t i = 0; i < features.size(); ++i) {
    const auto& f = features[i];
    auto sdf = f.levelSet.impl().sdf()->deepCopy();
    sdf->setName(f.id);
    grids.push_back(sdf);
    auto faces = f.levelSet.impl().faces()->deepCopy();
    faces->setName(f.id + ".face");
    // Which index is which face: value k is face_names[k] (-1 outside the band).
    faces->insertMeta("face_names",
                      openvdb::StringMetadata(
                          nlohmann::json(i < faceNames.size() ? faceNames[i] : std::vector<std::string>{}).dump()));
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
  // The conventions a solver needs (docs/formats.md), in the file itself.
  meta.insertMeta("sign", openvdb::StringMetadata("negative inside the material, positive outside"));
  meta.insertMeta("voxel_centres",
                  openvdb::StringMetadata("voxel (i, j, k) is centred at ((i, j, k) + 1/2) * voxel_size"
                                          " (cell-centred; the grids' transform says the same)"));
  meta.insertMeta("background", openvdb::StringMetadata("plus or minus narrow_band * voxel_size beyond the band"));
  meta.insertMeta("narrow_band", openvdb::Int32Metadata(features.empty() ? 0 : features.front().levelSet.narrowBand()));
  nlohmann::json faceTable = nlohmann::json::object();
  for (std::size_t i = 0; i < features.size() && i < faceNames.size(); ++i)
    faceTable[features[i].id] = faceNames[i];
  meta.insertMeta("face_names", openvdb::StringMetadata(faceTable.dump()));
  sum.vdbPath = (fs::path(dir) / "model.vdb").string();
  sum.labelsPath = (fs::path(dir) / "labels.vdb").string();
  writeVdbAtomically(sum.vdbPath, grids, meta);
  writeVdbAtomically(sum.labelsPath, intGrids, meta);
  sum.nvdbPath = (fs::path(dir) / "model.nvdb").string();
  detail::writeNanoVdb(sum.nvdbPath, grids);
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
  // Each triangle's cell and feature face, side by side: only the features
  // whose narrow band holds the triangle's centre are asked (their band
  // boxes), through accessors kept per thread (a tree look-up from the root
  // for every feature and triangle took 125 s of a 100-rod export).
  const double h = cm.voxelSize();
  struct Band {
    openvdb::CoordBBox box; ///< the closest-face grid's active voxels
    const openvdb::FloatGrid* sdf = nullptr;
    const openvdb::Int32Grid* faces = nullptr;
  };
  std::vector<Band> bands(features.size());
  for (std::size_t f = 0; f < features.size(); ++f) {
    const auto& ls = features[f].levelSet.impl();
    if (!features[f].levelSet.occupancy())
      continue;
    bands[f] = {ls.faces()->evalActiveVoxelBoundingBox(), ls.sdf().get(), ls.faces().get()};
  }
  // The features whose band box meets each bin of 16³ voxels, in feature
  // order (a triangle asked every feature's box: 265 M look-ups on
  // block + 100 rods). Every grid has the shared transform: one index each.
  constexpr int kBin = 16;
  openvdb::CoordBBox all;
  const openvdb::math::Transform* xform = nullptr;
  for (const Band& b : bands)
    if (b.faces && !b.box.empty())
      all.expand(b.box), xform = &b.faces->transform();
  const auto binOf = [&](const openvdb::Coord& c, int k) { return (c[k] - all.min()[k]) / kBin; };
  std::array<int, 3> bins{0, 0, 0};
  if (xform)
    for (int k = 0; k < 3; ++k)
      bins[static_cast<std::size_t>(k)] = binOf(all.max(), k) + 1;
  std::vector<std::vector<int>> inBin(static_cast<std::size_t>(bins[0]) * static_cast<std::size_t>(bins[1]) *
                                      static_cast<std::size_t>(bins[2]));
  const auto binIndex = [&](int i, int j, int k) {
    return (static_cast<std::size_t>(i) * static_cast<std::size_t>(bins[1]) + static_cast<std::size_t>(j)) *
               static_cast<std::size_t>(bins[2]) +
           static_cast<std::size_t>(k);
  };
  for (std::size_t f = 0; f < bands.size(); ++f) {
    const Band& b = bands[f];
    if (!b.faces || b.box.empty())
      continue;
    for (int i = binOf(b.box.min(), 0); i <= binOf(b.box.max(), 0); ++i)
      for (int j = binOf(b.box.min(), 1); j <= binOf(b.box.max(), 1); ++j)
        for (int k = binOf(b.box.min(), 2); k <= binOf(b.box.max(), 2); ++k)
          inBin[binIndex(i, j, k)].push_back(static_cast<int>(f));
  }
  std::vector<int> triCell(tris.size(), -1);
  std::vector<std::pair<int, int>> triFace(tris.size(), {-1, -1}); // (feature, B-rep face)
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, tris.size(), 4096), [&](const auto& range) {
    using FaceAccessor = openvdb::Int32Grid::ConstAccessor;
    using DistanceAccessor = openvdb::FloatGrid::ConstAccessor;
    std::vector<std::optional<FaceAccessor>> faceAcc(features.size());
    std::vector<std::optional<DistanceAccessor>> distAcc(features.size());
    for (std::size_t t = range.begin(); t != range.end(); ++t) {
      const openvdb::Vec3d a = pts[tris[t][0]], b = pts[tris[t][1]], c = pts[tris[t][2]];
      const openvdb::Vec3d cen = (a + b + c) / 3.0;
      openvdb::Vec3d n = (b - a).cross(c - a);
      const double len = n.length();
      if (len > 0)
        n /= len;
      // The material cell just inside (against the outward normal; both sides tried).
      for (double side : {-0.5, 0.5}) {
        const openvdb::Vec3d in = cen + side * h * n;
        const int cell = cm.cellAt(Vec3(in.x(), in.y(), in.z()));
        if (cell >= 0 && cm.cells()[static_cast<std::size_t>(cell)].material) {
          triCell[t] = cell;
          break;
        }
      }
      // The feature face lying there: the feature whose surface is nearest
      // (the first of equals, in feature order).
      double best = 1e300;
      if (!xform)
        continue;
      // As LevelSet::faceId and LevelSet::distance read them (the grids' transform).
      const openvdb::Vec3d g = xform->worldToIndex(cen);
      const openvdb::Coord ijk = openvdb::Coord::round(g);
      if (!all.isInside(ijk))
        continue;
      for (const int fi : inBin[binIndex(binOf(ijk, 0), binOf(ijk, 1), binOf(ijk, 2))]) {
        const auto f = static_cast<std::size_t>(fi);
        const Band& band = bands[f];
        if (!band.box.isInside(ijk))
          continue;
        if (!faceAcc[f])
          faceAcc[f].emplace(band.faces->getConstAccessor()), distAcc[f].emplace(band.sdf->getConstAccessor());
        if (!faceAcc[f]->isValueOn(ijk))
          continue;
        const double d = std::abs(openvdb::tools::BoxSampler::sample(*distAcc[f], g));
        if (d < best) {
          best = d;
          triFace[t] = {static_cast<int>(f), faceAcc[f]->getValue(ijk)};
        }
      }
    }
  });
  // Face labels numbered in the order triangles first meet them.
  std::vector<std::string> labelNames;
  std::map<std::pair<int, int>, int> labelIndex;
  std::vector<int> triLabel(tris.size(), -1);
  for (std::size_t t = 0; t < tris.size(); ++t) {
    const auto [f, fid] = triFace[t];
    if (f < 0)
      continue;
    auto [it, added] = labelIndex.emplace(triFace[t], static_cast<int>(labelNames.size()));
    if (added) {
      const auto& names = faceNames[static_cast<std::size_t>(f)];
      labelNames.push_back(features[static_cast<std::size_t>(f)].id + "." +
                           (fid >= 0 && static_cast<std::size_t>(fid) < names.size()
                                ? names[static_cast<std::size_t>(fid)]
                                : std::to_string(fid)));
    }
    triLabel[t] = it->second;
  }
  sum.plyPath = (fs::path(dir) / "model.ply").string();
  sum.boundaryTriangles = tris.size();
  writeFileAtomically(
      sum.plyPath,
      [&](std::ostream& o) {
        o << "ply\nformat binary_little_endian 1.0\ncomment semform model boundary, voxel size " << h << " "
          << options.units << "\n";
        for (std::size_t i = 0; i < labelNames.size(); ++i)
          o << "comment face_label " << i << " " << labelNames[i] << "\n";
        o << "element vertex " << pts.size() << "\nproperty float x\nproperty float y\nproperty float z\n";
        o << "element face " << tris.size()
          << "\nproperty list uchar int vertex_indices\nproperty int face_label\nproperty int cell\nend_header\n";
        // Little-endian as the machine is (x86-64, aarch64): the values' own bytes.
        static_assert(std::endian::native == std::endian::little, "the PLY writer assumes a little-endian machine");
        std::vector<char> buf;
        buf.reserve(std::max(pts.size() * 12, tris.size() * 21));
        const auto put = [&](const auto& v) {
          const char* p = reinterpret_cast<const char*>(&v);
          buf.insert(buf.end(), p, p + sizeof v);
        };
        for (const auto& p : pts) {
          put(p.x());
          put(p.y());
          put(p.z());
        }
        o.write(buf.data(), static_cast<std::streamsize>(buf.size()));
        buf.clear();
        for (std::size_t t = 0; t < tris.size(); ++t) {
          put(std::uint8_t{3});
          for (int k = 0; k < 3; ++k)
            put(static_cast<std::int32_t>(tris[t][k]));
          put(static_cast<std::int32_t>(triLabel[t]));
          put(static_cast<std::int32_t>(triCell[t]));
        }
        o.write(buf.data(), static_cast<std::streamsize>(buf.size()));
      },
      true);
  return sum;
}

} // namespace semform::cells
