#include "level_set_internal.h"
#include "semform/nurbs/error.h"
#include "semform/nurbs/progress.h"
#include "semform/nurbs/tessellation.h"

#include <cmath>
#include <exception>
#include <mutex>
#include <openvdb/tools/Dense.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/LevelSetMeasure.h>
#include <openvdb/tools/MeshToVolume.h>
#include <optional>
#include <tbb/parallel_for.h>

namespace semform::implicit {

namespace {
void initOpenVdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

/// Mesh adapter for tools::meshToVolume (index-space points, triangles).
struct MeshAdapter {
  const nurbs::TriangleMesh& mesh;
  const openvdb::math::Transform& xform;
  std::size_t polygonCount() const { return mesh.triangles.size(); }
  std::size_t pointCount() const { return mesh.vertices.size(); }
  std::size_t vertexCount(std::size_t) const { return 3; }
  void getIndexSpacePoint(std::size_t n, std::size_t v, openvdb::Vec3d& pos) const {
    const Vec3& p = mesh.vertices[static_cast<std::size_t>(mesh.triangles[n][v])];
    pos = xform.worldToIndex(openvdb::Vec3d(p.x(), p.y(), p.z()));
  }
};
} // namespace

openvdb::math::Transform::Ptr sharedTransform(double h) {
  // Voxel centres at (i + 1/2)·h: voxel faces, not centres, lie on the
  // planes x = k·h, so faces at round coordinates (the common CAD case) are
  // never ambiguous and boxes aligned with the grid are counted exactly.
  auto t = openvdb::math::Transform::createLinearTransform(h);
  t->postTranslate(openvdb::Vec3d(0.5 * h));
  return t;
}

LevelSet::LevelSet() : impl_(std::make_shared<Impl>()) {}
LevelSet::~LevelSet() = default;
LevelSet::LevelSet(const LevelSet&) = default;
LevelSet& LevelSet::operator=(const LevelSet&) = default;
LevelSet::LevelSet(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}

const std::string& LevelSet::name() const {
  return impl_->name;
}
double LevelSet::voxelSize() const {
  return impl_->voxelSize;
}
int LevelSet::narrowBand() const {
  return impl_->narrowBand;
}
double LevelSet::tessellationError() const {
  return impl_->occupancy ? impl_->distanceError() : 0.0;
}
std::size_t LevelSet::activeVoxelCount() const {
  return impl_->occupancy ? static_cast<std::size_t>(impl_->sdf()->activeVoxelCount()) : 0;
}
std::size_t LevelSet::memoryBytes() const {
  return impl_->occupancy
             ? static_cast<std::size_t>(impl_->sdf()->memUsage()) + static_cast<std::size_t>(impl_->faces()->memUsage())
             : 0;
}
double LevelSet::volume() const {
  return impl_->occupancy ? openvdb::tools::levelSetVolume(*impl_->sdf()) : 0.0;
}
double LevelSet::area() const {
  return impl_->occupancy ? openvdb::tools::levelSetArea(*impl_->sdf()) : 0.0;
}

namespace {
/// A grid's values over `box` (world voxel indices) in DenseVoxels order:
/// OpenVDB's LayoutZYX puts z fastest, as [i][j][k] row-major does.
template <class T, class Grid> DenseVoxels<T> toDense(const Grid& grid, const openvdb::CoordBBox& box) {
  DenseVoxels<T> out;
  if (box.empty())
    return out;
  for (int a = 0; a < 3; ++a) {
    out.origin[static_cast<std::size_t>(a)] = box.min()[a];
    out.shape[static_cast<std::size_t>(a)] = box.dim()[a];
  }
  out.values.resize(box.volume());
  openvdb::tools::Dense<T, openvdb::tools::LayoutZYX> dense(box, out.values.data());
  openvdb::tools::copyToDense(grid, dense);
  return out;
}
} // namespace

DenseVoxels<float> LevelSet::denseDistance() const {
  if (!impl_->occupancy)
    return {};
  const auto& g = *impl_->sdf();
  return toDense<float>(g, g.evalActiveVoxelBoundingBox());
}

std::array<int, 3> LevelSet::denseShape() const {
  if (!impl_->occupancy)
    return {0, 0, 0};
  const openvdb::CoordBBox box = impl_->sdf()->evalActiveVoxelBoundingBox();
  if (box.empty())
    return {0, 0, 0};
  return {box.dim()[0], box.dim()[1], box.dim()[2]};
}

DenseVoxels<std::int32_t> LevelSet::denseFaceIds() const {
  if (!impl_->occupancy)
    return {};
  return toDense<std::int32_t>(*impl_->faces(), impl_->sdf()->evalActiveVoxelBoundingBox());
}

double LevelSet::distance(const Vec3& w) const {
  if (!impl_->occupancy)
    return 0;
  const openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> s(*impl_->sdf());
  return s.wsSample(openvdb::Vec3d(w.x(), w.y(), w.z()));
}

int LevelSet::faceId(const Vec3& w) const {
  if (!impl_->occupancy)
    return -1;
  const auto& faces = impl_->faces();
  const openvdb::Coord ijk = faces->transform().worldToIndexCellCentered(openvdb::Vec3d(w.x(), w.y(), w.z()));
  const auto acc = faces->getConstAccessor();
  return acc.isValueOn(ijk) ? acc.getValue(ijk) : -1;
}

std::shared_ptr<const Occupancy> LevelSet::occupancy() const {
  return impl_->occupancy;
}

double LevelSet::Impl::distanceError() const {
  if (!(distanceTolerance > 0 && occupancy->brep && distanceTolerance < occupancy->mesh.errorBound))
    return occupancy->mesh.errorBound;
  sdf(); // the finer mesh's bound, known once it is made
  return distanceError_;
}

const openvdb::FloatGrid::Ptr& LevelSet::Impl::sdf() const {
  std::call_once(once_, [this] { build(); });
  return sdf_;
}
const openvdb::Int32Grid::Ptr& LevelSet::Impl::faces() const {
  std::call_once(once_, [this] { build(); });
  return faces_;
}

void LevelSet::Impl::build() const {
  initOpenVdb();
  // The distances from a finer tessellation than the occupancy's when one
  // is asked for (sessions sample at h / 20 and export level sets exact to
  // kExactTierTolerance·h).
  std::optional<nurbs::TriangleMesh> finer;
  if (distanceTolerance > 0 && occupancy->brep && distanceTolerance < occupancy->mesh.errorBound)
    finer = nurbs::tessellate(*occupancy->brep, {distanceTolerance});
  const nurbs::TriangleMesh& mesh = finer ? *finer : occupancy->mesh;
  distanceError_ = mesh.errorBound;
  auto xform = sharedTransform(voxelSize);
  auto index = openvdb::Int32Grid::create(-1);
  const MeshAdapter adapter{mesh, *xform};
  const float band = static_cast<float>(narrowBand);
  openvdb::FloatGrid::Ptr grid =
      openvdb::tools::meshToVolume<openvdb::FloatGrid>(adapter, *xform, band, band, 0, index.get());
  // Closest triangle -> closest B-rep face.
  for (auto it = index->beginValueOn(); it; ++it) {
    const int tri = *it;
    it.setValue(tri >= 0 && static_cast<std::size_t>(tri) < mesh.faceIds.size()
                    ? mesh.faceIds[static_cast<std::size_t>(tri)]
                    : -1);
  }
  grid->setName(name);
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  index->setName(name + ".face");
  index->setTransform(xform);
  sdf_ = grid;
  faces_ = index;
}

std::size_t estimateSamplingBytes(const nurbs::Brep& brep, const SamplingOptions& o) {
  return estimatePeakBytes(brep, o.voxelSize, MemoryStage::Cells, o.narrowBand, o.tessellationTolerance);
}

void refuseCoarseVoxels(const nurbs::Brep& brep, double h, const std::string& name) {
  const nurbs::Box3 box = brep.controlBounds();
  const Vec3 ext = box.hi - box.lo;
  if (h > ext.maxCoeff())
    throw InputError("voxel_size", "the voxel size " + formatNumber(h) + " is larger than feature '" + name + "' (" +
                                       formatNumber(ext.maxCoeff()) + " across): nothing would be sampled");
}

LevelSet sampleBrep(const nurbs::Brep& brep, const SamplingOptions& o, const std::string& name) {
  const double h = o.voxelSize;
  if (!(std::isfinite(h) && h > 0))
    throw InputError("voxel_size", "the voxel size must be a positive finite number (got " + formatNumber(h) + ")");
  if (o.refuseCoarse)
    refuseCoarseVoxels(brep, h, name);
  if (o.narrowBand < 1 || o.narrowBand > 64)
    throw InputError("narrow_band", "the narrow band must be 1 to 64 voxels");
  checkMemoryBudget({&brep}, h, MemoryStage::Cells, o.memoryBudget, o.narrowBand, o.tessellationTolerance);
  nurbs::TessellationOptions to;
  to.tolerance = o.tessellationTolerance > 0 ? o.tessellationTolerance : h / 20;
  nurbs::TriangleMesh mesh = nurbs::tessellate(brep, to);
  auto impl = std::make_shared<LevelSet::Impl>();
  impl->name = name;
  impl->voxelSize = h;
  impl->narrowBand = o.narrowBand;
  impl->distanceTolerance = o.distanceTolerance;
  impl->occupancy = scanConvert(std::move(mesh), h, 1e8, std::make_shared<const nurbs::Brep>(brep), to.tolerance);
  return LevelSet(std::move(impl));
}

std::vector<LevelSet> sampleBreps(const std::vector<SampleItem>& items, const SamplingOptions& o) {
  if (o.checkBudget) {
    std::vector<const nurbs::Brep*> breps;
    for (const auto& it : items)
      breps.push_back(it.brep);
    checkMemoryBudget(breps, o.voxelSize, MemoryStage::Cells, o.memoryBudget, o.narrowBand, o.tessellationTolerance);
  }
  std::vector<LevelSet> out(items.size());
  std::vector<std::exception_ptr> error(items.size());
  ProgressStage progress("sampling features", items.size());
  tbb::parallel_for(std::size_t{0}, items.size(), [&](std::size_t i) {
    try {
      out[i] = sampleBrep(*items[i].brep, o, items[i].name);
    } catch (...) {
      error[i] = std::current_exception();
    }
    progress.step();
  });
  for (std::size_t i = 0; i < items.size(); ++i)
    if (error[i]) {
      try {
        std::rethrow_exception(error[i]);
      } catch (const InputError& e) {
        throw InputError("feature '" + items[i].name + "'", e.what());
      }
    }
  return out;
}

} // namespace semform::implicit
