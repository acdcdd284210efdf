// Sampling and labelling throughput. Baselines in the same run: OpenVDB's
// plain tools::meshToLevelSet on the same tessellation, and a dense-array
// union-find labelling over the same region.

#include "cellular_model_internal.h"
#include "semform/cells/cellular_model.h"
#include "semform/nurbs/construction.h"
#include "semform/nurbs/primitives.h"
#include "semform/nurbs/tessellation.h"
#include "union_find.h"

#include <benchmark/benchmark.h>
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
  // Timed: tessellation and scan conversion (what the cells need); the
  // distance grids, built on first use, are measured once afterwards.
  implicit::LevelSet ls;
  for (auto _ : state)
    ls = implicit::sampleBrep(s, {h}, "s");
  const std::size_t voxels = ls.activeVoxelCount(), bytes = ls.memoryBytes();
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

nurbs::Brep boxAt(const nurbs::Vec3& size, const nurbs::Vec3& at) {
  return nurbs::makeBox(size, 1e-9).transformed(Eigen::Affine3d(Eigen::Translation3d(at)));
}

/// Large solids whose interiors are tiles: two overlapping blocks and a
/// pocket in both, 8 × 6 × 4 in all.
std::vector<cells::FeatureInput> blocks(double h) {
  return {{"base", true, implicit::sampleBrep(boxAt({6, 6, 4}, {0, 0, 0}), {h}, "base")},
          {"wing", true, implicit::sampleBrep(boxAt({4, 4, 4}, {4, 1, 0}), {h}, "wing")},
          {"pocket", false, implicit::sampleBrep(boxAt({3, 2, 2}, {3.5, 2, 2.5}), {h}, "pocket")}};
}

std::vector<cells::FeatureInput> scene(int which, double h) {
  return which == 0 ? rods(h) : blocks(h);
}

/// The cellular model of scene range(0) (0: three rods, 1: blocks) at
/// h = 1 / range(1): voxels labelled per second, and the label grid's bytes
/// per active voxel (tiles count their voxels, as in OpenVDB).
void BM_Cells_semform(benchmark::State& state) {
  const auto in = scene(static_cast<int>(state.range(0)), 1.0 / static_cast<double>(state.range(1)));
  std::size_t voxels = 0, bytes = 0, active = 0;
  for (auto _ : state) {
    const auto m = cells::CellularModel::build(in);
    voxels = 0;
    for (const auto& c : m.cells())
      voxels += c.voxels;
    benchmark::DoNotOptimize(m.cellFaces().data());
    state.PauseTiming();
    const auto g = cells::labelGrid(m.impl());
    bytes = static_cast<std::size_t>(g->memUsage());
    active = static_cast<std::size_t>(g->activeVoxelCount());
    state.ResumeTiming();
  }
  std::size_t sdfBytes = 0, sdfActive = 0;
  for (const auto& f : in) {
    sdfBytes += static_cast<std::size_t>(f.levelSet.impl().sdf()->memUsage());
    sdfActive += static_cast<std::size_t>(f.levelSet.impl().sdf()->activeVoxelCount());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * voxels));
  state.counters["labelled_voxels"] = static_cast<double>(voxels);
  state.counters["label_bytes_per_voxel"] = static_cast<double>(bytes) / static_cast<double>(active);
  state.counters["sdf_bytes_per_active_voxel"] = static_cast<double>(sdfBytes) / static_cast<double>(sdfActive);
}

/// Baseline: a dense array over the features' bounding box, labelled voxel by
/// voxel from the distance grids, then a dense 6-neighbour union-find.
void BM_Cells_denseUnionFind(benchmark::State& state) {
  const auto in = scene(static_cast<int>(state.range(0)), 1.0 / static_cast<double>(state.range(1)));
  openvdb::CoordBBox box;
  for (const auto& f : in)
    box.expand(f.levelSet.impl().sdf()->evalActiveVoxelBoundingBox());
  const openvdb::Coord dim = box.dim();
  const std::size_t n =
      static_cast<std::size_t>(dim.x()) * static_cast<std::size_t>(dim.y()) * static_cast<std::size_t>(dim.z());
  std::size_t voxels = 0;
  for (auto _ : state) {
    std::vector<std::uint8_t> label(n, 0);
    std::vector<openvdb::FloatGrid::ConstAccessor> acc;
    for (const auto& f : in)
      acc.push_back(f.levelSet.impl().sdf()->getConstAccessor());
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
    cells::UnionFind uf(n);
    const std::size_t sy = static_cast<std::size_t>(dim.z()), sx = sy * static_cast<std::size_t>(dim.y());
    voxels = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!label[i])
        continue;
      ++voxels;
      for (std::size_t step : {std::size_t{1}, sy, sx})
        if (i + step < n && label[i + step] == label[i])
          uf.unite(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(i + step));
    }
    benchmark::DoNotOptimize(uf.parent.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * voxels));
  state.counters["labelled_voxels"] = static_cast<double>(voxels);
}

/// N small rods (every other one subtractive) scattered in a slab, h = 0.1.
std::vector<cells::FeatureInput> slabWithRods(int N) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(0, 20);
  std::vector<nurbs::Brep> breps{nurbs::makeBox(nurbs::Vec3(20, 20, 2), 1e-9)};
  for (int i = 0; i < N; ++i)
    breps.push_back(rod(0.3, 3, nurbs::Vec3::UnitZ(), nurbs::Vec3(U(rng), U(rng), 1)));
  std::vector<implicit::SampleItem> items;
  for (std::size_t i = 0; i < breps.size(); ++i)
    items.push_back({&breps[i], i == 0 ? "slab" : "r" + std::to_string(i)});
  const auto sets = implicit::sampleBreps(items, {0.1});
  std::vector<cells::FeatureInput> in;
  for (std::size_t i = 0; i < sets.size(); ++i)
    in.push_back({items[i].name, i == 0 || i % 2 == 1, sets[i]});
  return in;
}

void BM_Cells_featureCount(benchmark::State& state) {
  const auto in = slabWithRods(static_cast<int>(state.range(0)));
  std::size_t cellCount = 0;
  for (auto _ : state) {
    const auto m = cells::CellularModel::build(in);
    cellCount = m.cells().size();
    benchmark::DoNotOptimize(m.cellFaces().data());
  }
  state.counters["features"] = static_cast<double>(in.size());
  state.counters["cells"] = static_cast<double>(cellCount);
}

/// Re-labelling after one rod of the slab moved, against a full rebuild
/// (BM_Cells_featureCount) of the same model.
void BM_Cells_incrementalUpdate(benchmark::State& state) {
  auto in = slabWithRods(static_cast<int>(state.range(0)));
  const auto m = cells::CellularModel::build(in);
  const nurbs::Brep moved = rod(0.3, 3, nurbs::Vec3::UnitZ(), nurbs::Vec3(10.05, 10.05, 1));
  in[1].levelSet = implicit::sampleBrep(moved, {0.1}, in[1].id);
  for (auto _ : state) {
    const auto u = m.updated(in, {1});
    benchmark::DoNotOptimize(u.cells().data());
  }
}

/// Sampling many features: in parallel (sampleBreps) against one by one.
void BM_Sample_features(benchmark::State& state) {
  std::vector<nurbs::Brep> breps;
  for (int i = 0; i < 32; ++i)
    breps.push_back(rod(0.3, 3, nurbs::Vec3::UnitZ(), nurbs::Vec3(i, 0, 0)));
  std::vector<implicit::SampleItem> items;
  for (std::size_t i = 0; i < breps.size(); ++i)
    items.push_back({&breps[i], "r" + std::to_string(i)});
  for (auto _ : state) {
    if (state.range(0)) {
      benchmark::DoNotOptimize(implicit::sampleBreps(items, {0.05}).data());
    } else {
      for (const auto& it : items)
        benchmark::DoNotOptimize(implicit::sampleBrep(*it.brep, {0.05}, it.name).occupancy().get());
    }
  }
}

} // namespace

BENCHMARK(BM_Sample_semform)->Arg(25)->Arg(50)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Sample_meshToLevelSet)->Arg(25)->Arg(50)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Sample_features)->ArgName("parallel")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
/// The same scenes and voxel sizes for semform and its baseline.
void sceneArgs(benchmark::internal::Benchmark* b) {
  b->ArgNames({"scene", "inv_h"});
  for (int invH : {20, 40, 80})
    b->Args({0, invH});
  for (int invH : {16, 32, 64})
    b->Args({1, invH});
  b->Unit(benchmark::kMillisecond)->UseRealTime();
}
BENCHMARK(BM_Cells_semform)->Apply(sceneArgs);
BENCHMARK(BM_Cells_denseUnionFind)->Apply(sceneArgs);
BENCHMARK(BM_Cells_featureCount)->Arg(10)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Cells_incrementalUpdate)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
