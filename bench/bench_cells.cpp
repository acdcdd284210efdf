// Sampling and labelling throughput. Baselines in the same run: OpenVDB's
// plain tools::meshToLevelSet on the same tessellation, and a dense-array
// union-find labelling over the same region.

#include "level_set_internal.h"
#include "semform/cells/cellular_model.h"
#include "semform/nurbs/construction.h"
#include "semform/nurbs/primitives.h"
#include "semform/nurbs/tessellation.h"

#include <benchmark/benchmark.h>
#include <numeric>
#include <openvdb/tools/MeshToVolume.h>
#include <random>

using namespace semform;

namespace {

nurbs::Brep rod(double r, double L, const nurbs::Vec3& axis, const nurbs::Vec3& at = nurbs::Vec3::Zero()) {
  const nurbs::Vec3 a = axis.normalized();
  return nurbs::extrude(nurbs::makeCircle(at - 0.5 * L * a, a, r), a, L, 0, 1e-9);
}

void BM_Sample_semform(benchmark::State& state) {
  const double h = 1.0 / static_cast<double>(state.range(0));
  const nurbs::Brep s = nurbs::makeSphere(1.0, 1e-9);
  std::size_t voxels = 0, bytes = 0;
  for (auto _ : state) {
    const auto ls = implicit::sampleBrep(s, {h}, "s");
    voxels = ls.activeVoxelCount();
    bytes = ls.memoryBytes();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * voxels));
  state.counters["active_voxels"] = static_cast<double>(voxels);
  state.counters["bytes_per_voxel_both_grids"] = static_cast<double>(bytes) / static_cast<double>(voxels);
}

void BM_Sample_meshToLevelSet(benchmark::State& state) {
  const double h = 1.0 / static_cast<double>(state.range(0));
  const nurbs::Brep s = nurbs::makeSphere(1.0, 1e-9);
  // Same certified tessellation as semform uses (h / 20), converted once.
  const nurbs::TriangleMesh m = nurbs::tessellate(s, {h / 20});
  std::vector<openvdb::Vec3s> pts;
  for (const auto& v : m.vertices)
    pts.emplace_back(static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z()));
  std::vector<openvdb::Vec3I> tris;
  for (const auto& t : m.triangles)
    tris.emplace_back(static_cast<unsigned>(t[0]), static_cast<unsigned>(t[1]), static_cast<unsigned>(t[2]));
  const auto xf = implicit::sharedTransform(h);
  std::size_t voxels = 0, bytes = 0;
  for (auto _ : state) {
    auto g = openvdb::tools::meshToLevelSet<openvdb::FloatGrid>(*xf, pts, tris, 3.0f);
    voxels = static_cast<std::size_t>(g->activeVoxelCount());
    bytes = static_cast<std::size_t>(g->memUsage());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * voxels));
  state.counters["active_voxels"] = static_cast<double>(voxels);
  state.counters["bytes_per_voxel_sdf"] = static_cast<double>(bytes) / static_cast<double>(voxels);
}

std::vector<cells::FeatureInput> rods(double h) {
  return {{"x", true, implicit::sampleBrep(rod(1, 4, nurbs::Vec3::UnitX()), {h}, "x")},
          {"y", true, implicit::sampleBrep(rod(1, 4, nurbs::Vec3::UnitY()), {h}, "y")},
          {"z", true, implicit::sampleBrep(rod(1, 4, nurbs::Vec3::UnitZ()), {h}, "z")}};
}

void BM_Cells_semform(benchmark::State& state) {
  const auto in = rods(1.0 / static_cast<double>(state.range(0)));
  std::size_t voxels = 0;
  for (auto _ : state) {
    const auto m = cells::CellularModel::build(in);
    voxels = 0;
    for (const auto& c : m.cells())
      voxels += c.voxels;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * voxels));
  state.counters["labelled_voxels"] = static_cast<double>(voxels);
}

/// Baseline: a dense array over the features' bounding box, labelled voxel by
/// voxel from the distance grids, then a dense 6-neighbour union-find.
void BM_Cells_denseUnionFind(benchmark::State& state) {
  const auto in = rods(1.0 / static_cast<double>(state.range(0)));
  openvdb::CoordBBox box;
  for (const auto& f : in)
    box.expand(f.levelSet.impl().sdf->evalActiveVoxelBoundingBox());
  const openvdb::Coord dim = box.dim();
  const std::size_t n =
      static_cast<std::size_t>(dim.x()) * static_cast<std::size_t>(dim.y()) * static_cast<std::size_t>(dim.z());
  std::size_t voxels = 0;
  for (auto _ : state) {
    std::vector<std::uint8_t> label(n, 0);
    std::vector<openvdb::FloatGrid::ConstAccessor> acc;
    for (const auto& f : in)
      acc.push_back(f.levelSet.impl().sdf->getConstAccessor());
    std::size_t k = 0;
    for (int x = box.min().x(); x <= box.max().x(); ++x)
      for (int y = box.min().y(); y <= box.max().y(); ++y)
        for (int z = box.min().z(); z <= box.max().z(); ++z, ++k) {
          std::uint8_t l = 0;
          for (std::size_t f = 0; f < acc.size(); ++f)
            if (acc[f].getValue(openvdb::Coord(x, y, z)) < 0)
              l |= static_cast<std::uint8_t>(1u << f);
          label[k] = l;
        }
    std::vector<std::uint32_t> parent(n);
    std::iota(parent.begin(), parent.end(), 0u);
    const auto find = [&](std::uint32_t a) {
      while (parent[a] != a)
        a = parent[a] = parent[parent[a]];
      return a;
    };
    const std::size_t sy = static_cast<std::size_t>(dim.z()), sx = sy * static_cast<std::size_t>(dim.y());
    voxels = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!label[i])
        continue;
      ++voxels;
      for (std::size_t step : {std::size_t{1}, sy, sx})
        if (i + step < n && label[i + step] == label[i]) {
          const auto a = find(static_cast<std::uint32_t>(i)), b = find(static_cast<std::uint32_t>(i + step));
          if (a != b)
            parent[std::max(a, b)] = std::min(a, b);
        }
    }
    benchmark::DoNotOptimize(parent.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * voxels));
  state.counters["labelled_voxels"] = static_cast<double>(voxels);
}

void BM_Cells_featureCount(benchmark::State& state) {
  // N small rods scattered in a slab, h = 0.1.
  const int N = static_cast<int>(state.range(0));
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(0, 20);
  std::vector<cells::FeatureInput> in;
  in.push_back({"slab", true, implicit::sampleBrep(nurbs::makeBox(nurbs::Vec3(20, 20, 2), 1e-9), {0.1}, "slab")});
  for (int i = 0; i < N; ++i) {
    const nurbs::Vec3 at(U(rng), U(rng), 1);
    in.push_back({"r" + std::to_string(i), i % 2 == 0,
                  implicit::sampleBrep(rod(0.3, 3, nurbs::Vec3::UnitZ(), at), {0.1}, "r" + std::to_string(i))});
  }
  for (auto _ : state) {
    const auto m = cells::CellularModel::build(in);
    benchmark::DoNotOptimize(m.cells().data());
  }
  state.counters["features"] = N + 1;
}

} // namespace

BENCHMARK(BM_Sample_semform)->Arg(25)->Arg(50)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Sample_meshToLevelSet)->Arg(25)->Arg(50)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Cells_semform)->Arg(20)->Arg(40)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Cells_denseUnionFind)->Arg(20)->Arg(40)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Cells_featureCount)->Arg(10)->Arg(100)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
