// Validity maintenance: full checks of generated models (10, 100, 500
// features), the latency of re-checking one parameter edit, and the
// cellular decomposition against Open CASCADE's BOPAlgo_CellsBuilder on the
// same shapes (time and which feature pairs overlap), in the same run.

#include "manifold_peer.h"
#include "semform/cells/cellular_model.h"
#include "semform/cells/overlaps.h"
#include "semform/cells/sampling.h"
#include "semform/nurbs/tessellation.h"
#include "semform/validity/checker.h"

#include <algorithm>
#include <benchmark/benchmark.h>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <sys/resource.h>

#ifdef SEMFORM_HAVE_OCCT
#include "occt_peer.h"
#include "occt_surface.h" // io/src: the STEP plugin's surface conversion

#include <BOPAlgo_CellsBuilder.hxx>
#include <BRepBuilderAPI_MakeFace.hxx>
#include <BRepGProp.hxx>
#include <BRepMesh_IncrementalMesh.hxx>
#include <BRepPrimAPI_MakeBox.hxx>
#include <BRepPrimAPI_MakeCylinder.hxx>
#include <BRepTools.hxx>
#include <BRep_Tool.hxx>
#include <GProp_GProps.hxx>
#include <Poly_Triangulation.hxx>
#include <TopExp_Explorer.hxx>
#include <TopTools_IndexedDataMapOfShapeListOfShape.hxx>
#include <TopTools_ListOfShape.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Face.hxx>
#include <gp_Ax2.hxx>
#endif

using namespace semform;
using json = nlohmann::json;

namespace {

/// One generated feature, also described as a primitive for OCCT.
struct Prim {
  bool cylinder = false;
  double x = 0, y = 0, z = 0; ///< cylinder: base centre; box: min corner
  double a = 0, b = 0, c = 0; ///< cylinder: radius, height (c unused); box: sizes
};

/// A plate with N features on a 10 mm grid — bosses, blind holes, ribs and
/// pockets in turn — a valid model; and the same solids as primitives.
struct Generated {
  std::shared_ptr<const FeatureModel> model;
  std::vector<Prim> prims;
};

Generated plate(int n) {
  const int cols = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
  const int rows = (n + cols - 1) / cols;
  const double L = 10.0 * cols, W = 10.0 * rows, H = 10;
  json feats = json::array();
  feats.push_back({{"id", "plate"},
                   {"class", "Block"},
                   {"params", {{"length", L}, {"width", W}, {"height", H}}},
                   {"placement", {{"origin", {0, 0, 0}}, {"rotation", {0, 0, 0}}}}});
  std::vector<Prim> prims{{false, 0, 0, 0, L, W, H}};
  for (int k = 0; k < n; ++k) {
    const double x = 10.0 * (k % cols) + 5, y = 10.0 * (k / cols) + 5;
    const std::string id = "f" + std::to_string(k);
    const auto at = [&](double px, double py) { return json{{"to", "plate.top"}, {"at", {px, py, H}}}; };
    switch (k % 4) {
    case 0:
      feats.push_back(
          {{"id", id}, {"class", "CylindricalBoss"}, {"params", {{"radius", 2}, {"height", 4}}}, {"attach", at(x, y)}});
      prims.push_back({true, x, y, H, 2, 4, 0});
      break;
    case 1:
      feats.push_back(
          {{"id", id}, {"class", "BlindHole"}, {"params", {{"radius", 1.5}, {"depth", 5}}}, {"attach", at(x, y)}});
      prims.push_back({true, x, y, H - 5, 1.5, 5, 0});
      break;
    case 2:
      feats.push_back({{"id", id},
                       {"class", "Rib"},
                       {"params", {{"length", 6}, {"thickness", 1.5}, {"height", 4}}},
                       {"attach", at(x - 3, y)}});
      prims.push_back({false, x - 3, y - 0.75, H, 6, 1.5, 4});
      break;
    default:
      feats.push_back({{"id", id},
                       {"class", "Pocket"},
                       {"params", {{"length", 5}, {"width", 4}, {"depth", 3}}},
                       {"attach", at(x, y)}});
      prims.push_back({false, x - 2.5, y - 2, H - 3, 5, 4, 3});
    }
  }
  const json doc = {{"semform", 1},
                    {"units", "mm"},
                    {"include", {std::string(SEMFORM_SOURCE_DIR) + "/examples/classes/standard.json"}},
                    {"sampling", {{"voxel_size", 0.5}}},
                    {"features", feats}};
  Generated g;
  g.model = std::make_shared<const FeatureModel>(
      parseModel(doc.dump(), std::string(SEMFORM_SOURCE_DIR) + "/bench/generated.json"));
  g.prims = prims;
  return g;
}

/// A rod of the overlap scene: axis (0 x, 1 y, 2 z), start of the axis, length.
struct Rod {
  int axis = 2;
  double x = 0, y = 0, z = 0, len = 0;
};

/// The overlap scene: a block 200 x 200 x 20 and n rods of radius 5, length
/// 40-120, along x, y or z, centred at random in the block's footprint with
/// z from -10 to 60 (seed 9), as a model document.
struct RodScene {
  std::string document;
  std::vector<Rod> rods;
};
RodScene rodScene(int n) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> U(0, 1);
  RodScene sc;
  json feats = json::array();
  feats.push_back({{"id", "base"},
                   {"class", "Block"},
                   {"params", {{"length", 200}, {"width", 200}, {"height", 20}}},
                   {"placement", {{"origin", {0, 0, 0}}, {"rotation", {0, 0, 0}}}}});
  const json rot[3] = {{0, 90, 0}, {-90, 0, 0}, {0, 0, 0}}; // the class's z axis onto x, y, z
  for (int k = 0; k < n; ++k) {
    Rod r;
    r.axis = static_cast<int>(U(rng) * 3) % 3;
    r.len = 40 + 80 * U(rng);
    double c[3] = {200 * U(rng), 200 * U(rng), -10 + 70 * U(rng)};
    c[r.axis] -= r.len / 2;
    r.x = c[0], r.y = c[1], r.z = c[2];
    sc.rods.push_back(r);
    feats.push_back({{"id", "rod" + std::to_string(k)},
                     {"class", "CylindricalBoss"},
                     {"params", {{"radius", 5}, {"height", r.len}}},
                     {"placement", {{"origin", {r.x, r.y, r.z}}, {"rotation", rot[r.axis]}}}});
  }
  sc.document = json{
      {"semform", 1},
      {"units", "mm"},
      {"include", {std::string(SEMFORM_SOURCE_DIR) + "/examples/classes/standard.json"}},
      {"sampling", {{"voxel_size", 0.5}}},
      {"features",
       feats}}.dump();
  return sc;
}

/// The rods scene's document solved, and the sampling `semform cells` makes
/// of it (h = 0.5, tessellations at h / 20; the exact tier refines each pair
/// where the two can meet).
FeatureModel rodModel(const std::string& document) {
  return FeatureModel(parseModel(document, std::string(SEMFORM_SOURCE_DIR) + "/bench/rods.json"));
}
implicit::SamplingOptions rodSampling() {
  implicit::SamplingOptions o;
  o.voxelSize = 0.5;
  return o;
}

/// Where the time went in the last call of semformRodOverlaps, in ms (shown as
/// counters so that a run says it: docs/benchmarks.md "where the time goes").
struct RodStages {
  double solve = 0, sample = 0, cells = 0, overlaps = 0;
  /// The process's CPU time (user + system, every thread) per stage: how
  /// parallel a stage is, and a figure steal time on a shared host moves
  /// less than the clock.
  double solveCpu = 0, sampleCpu = 0, cellsCpu = 0, overlapsCpu = 0;
} rodStages;

double processCpuMs() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  const auto ms = [](const timeval& t) {
    return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_usec) / 1e3;
  };
  return ms(u.ru_utime) + ms(u.ru_stime);
}
/// semform from the document to the cells and the exact overlaps (what `semform cells` does).
std::vector<cells::ExactOverlap> semformRodOverlaps(const std::string& document) {
  using clock = std::chrono::steady_clock;
  const auto ms = [](clock::time_point a, clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  const double c0 = processCpuMs();
  const auto t0 = clock::now();
  const FeatureModel m = rodModel(document);
  const auto t1 = clock::now();
  const double c1 = processCpuMs();
  const auto in = cells::sampleFeatures(m, rodSampling());
  const auto t2 = clock::now();
  const double c2 = processCpuMs();
  const auto cm = cells::CellularModel::build(in);
  benchmark::DoNotOptimize(cm.cells().data());
  const auto t3 = clock::now();
  const double c3 = processCpuMs();
  auto overlaps = cells::exactOverlaps(in);
  const auto t4 = clock::now();
  const double c4 = processCpuMs();
  rodStages = {ms(t0, t1), ms(t1, t2), ms(t2, t3), ms(t3, t4), c1 - c0, c2 - c1, c3 - c2, c4 - c3};
  return overlaps;
}

/// One run per rod count (up to `maxRods`), in milliseconds; the caller picks the clock.
void rodRuns(benchmark::internal::Benchmark* b, int maxRods) {
  for (int n : {50, 100, 200, 1000})
    if (n <= maxRods)
      b->Arg(n);
  b->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(1);
}
void rodCounts(benchmark::internal::Benchmark* b) {
  rodRuns(b, 1000);
}

/// semform's answer on the rods scene of n rods, kept from BM_Overlaps_rods_semform
/// (or computed once) for the peers' comparisons.
std::map<int, std::vector<cells::ExactOverlap>> semformRodAnswers;
const std::vector<cells::ExactOverlap>& semformRodAnswer(int n, const RodScene& sc) {
  auto it = semformRodAnswers.find(n);
  if (it == semformRodAnswers.end())
    it = semformRodAnswers.emplace(n, semformRodOverlaps(sc.document)).first;
  return it->second;
}

void BM_Overlaps_rods_semform(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const RodScene sc = rodScene(n);
  std::vector<cells::ExactOverlap> answer;
  for (auto _ : state)
    answer = semformRodOverlaps(sc.document);
  state.counters["overlapping_pairs"] = static_cast<double>(answer.size());
  state.counters["solve_ms"] = rodStages.solve;
  state.counters["sample_ms"] = rodStages.sample;
  state.counters["cells_ms"] = rodStages.cells;
  state.counters["overlaps_ms"] = rodStages.overlaps;
  state.counters["cpu_ms"] = rodStages.solveCpu + rodStages.sampleCpu + rodStages.cellsCpu + rodStages.overlapsCpu;
  state.counters["sample_cpu_ms"] = rodStages.sampleCpu;
  state.counters["cells_cpu_ms"] = rodStages.cellsCpu;
  state.counters["overlaps_cpu_ms"] = rodStages.overlapsCpu;
  semformRodAnswers[n] = std::move(answer);
}
BENCHMARK(BM_Overlaps_rods_semform)->Apply(rodCounts)->UseRealTime();

/// How semform's answer compares with a peer's on the same solids: the same
/// pairs, the largest volume difference relative to the peer's (beyond
/// 0.02 mm³), how many volumes agree within max(0.5 %, 0.02 mm³), and how many
/// peer volumes lie outside semform's bound.
void compareWithSemform(benchmark::State& state, const std::set<std::pair<int, int>>& pairs,
                        const std::map<std::pair<int, int>, double>& vol,
                        const std::vector<cells::ExactOverlap>& ours) {
  std::set<std::pair<int, int>> ourPairs;
  double worst = 0, outside = 0, within = 0;
  for (const auto& o : ours) {
    ourPairs.insert({o.a, o.b});
    const auto it = vol.find({o.a, o.b});
    if (it == vol.end())
      continue;
    const double d = std::abs(o.volume - it->second);
    if (d > 0.02)
      worst = std::max(worst, d / it->second);
    if (d > o.bound)
      ++outside;
    if (d <= std::max(0.005 * it->second, 0.02))
      ++within;
    if ((d > o.bound || d > std::max(0.005 * it->second, 0.02)) && std::getenv("SEMFORM_BENCH_VERBOSE"))
      std::fprintf(stderr, "pair %d %d: semform %.4f ± %.4f (depth %.4f), peer %.4f\n", o.a, o.b, o.volume, o.bound,
                   o.depth, it->second);
  }
  state.counters["overlapping_pairs"] = static_cast<double>(pairs.size());
  state.counters["same_pairs_as_semform"] = pairs == ourPairs ? 1 : 0;
  state.counters["pairs_only_peer"] =
      static_cast<double>(std::count_if(pairs.begin(), pairs.end(), [&](const auto& p) { return !ourPairs.count(p); }));
  state.counters["pairs_only_semform"] = static_cast<double>(
      std::count_if(ourPairs.begin(), ourPairs.end(), [&](const auto& p) { return !pairs.count(p); }));
  state.counters["worst_volume_rel_diff"] = worst;
  state.counters["volumes_within_target"] = within;
  state.counters["peer_outside_bound"] = outside;
}

/// Manifold (manifold-3d from npm, WASM, one thread) on the same solids as
/// mesh solids, 128 segments per circle: a box prefilter, then
/// intersect().volume() for each pair. scripts/bench installs it and names
/// its folder in SEMFORM_MANIFOLD_DIR; the time is the node program's own
/// (from the scene to the answers), without node's start-up.
void BM_Overlaps_rods_manifold(benchmark::State& state) {
  const char* dir = std::getenv("SEMFORM_MANIFOLD_DIR");
  if (!dir || !*dir) {
    state.SkipWithError("SEMFORM_MANIFOLD_DIR is not set (scripts/bench installs manifold-3d and sets it)");
    return;
  }
  const int n = static_cast<int>(state.range(0));
  const RodScene sc = rodScene(n);
  json scene{{"block", {200, 200, 20}}, {"radius", 5}, {"tolerance", 1e-9}, {"rods", json::array()}};
  for (const auto& r : sc.rods)
    scene["rods"].push_back({{"axis", r.axis}, {"x", r.x}, {"y", r.y}, {"z", r.z}, {"len", r.len}});
  const std::string base = std::string(dir) + "/rods_" + std::to_string(n);
  std::ofstream(base + ".scene.json") << scene.dump();
  std::ofstream(base + ".semform.json") << sc.document; // the same model for `semform cells`
  std::set<std::pair<int, int>> pairs;
  std::map<std::pair<int, int>, double> vol;
  for (auto _ : state) {
    std::string cmd;
    const auto answer = semform::bench::runManifold(dir, base + ".scene.json", cmd);
    if (!answer) {
      state.SkipWithError(("the Manifold peer failed: " + cmd).c_str());
      return;
    }
    const json& r = *answer;
    pairs.clear();
    vol.clear();
    for (const auto& q : r.at("pairs")) {
      const std::pair<int, int> k{q[0].get<int>(), q[1].get<int>()};
      pairs.insert(k);
      vol[k] = q[2].get<double>();
    }
    state.SetIterationTime(r.at("ms").get<double>() / 1000);
  }
  compareWithSemform(state, pairs, vol, semformRodAnswer(n, sc));
}
BENCHMARK(BM_Overlaps_rods_manifold)->Apply(rodCounts)->UseManualTime();

/// `semform solve` of the rods scene in process: the document read, every
/// feature's points solved and B-rep built, and its exact area and volume
/// (one quadrature pass per face). OCCT's BRepGProp on the same analytic
/// solids is the baseline (BM_Measures_rods_occt).
void BM_Solve_rods_semform(benchmark::State& state) {
  const RodScene sc = rodScene(static_cast<int>(state.range(0)));
  double volume = 0;
  for (auto _ : state) {
    const FeatureModel m = rodModel(sc.document);
    volume = 0;
    for (const auto& f : m.features())
      volume += f.brep.measures().volume;
  }
  state.counters["total_volume"] = volume;
}
BENCHMARK(BM_Solve_rods_semform)->Arg(100)->Unit(benchmark::kMillisecond)->UseRealTime();

/// The model sizes the decompositions are compared at (semform and OCCT alike).
void featureCounts(benchmark::internal::Benchmark* b) {
  for (int n : {10, 50, 100, 500})
    b->Arg(n);
  b->Unit(benchmark::kMillisecond)->UseRealTime();
}

void BM_Check_full(benchmark::State& state) {
  const Generated g = plate(static_cast<int>(state.range(0)));
  bool valid = false;
  for (auto _ : state) {
    validity::Checker checker; // nothing cached: sampling, exact solids, cells, every check
    const validity::Report r = checker.check(*g.model);
    valid = r.valid();
    benchmark::DoNotOptimize(r.violations.data());
  }
  state.counters["features"] = static_cast<double>(g.model->features().size());
  state.counters["valid"] = valid ? 1 : 0;
}

/// Issue 13's check-speed scene (bench/data/crowned_slab.json): a skinned
/// slab with a crowned top and a curvature limit, a boss standing on the
/// crown, a blind hole in the boss. From the document to the report, as
/// `semform check` does it (read, solve, every check, nothing cached).
/// Arg 1: as shipped; arg 0, the baseline: the exact tier tessellated at
/// tolerance / 4, its resolution before (four times the triangles of the
/// slab to tessellate, index and search).
void BM_Check_crownedSlab(benchmark::State& state) {
  const std::string path = std::string(SEMFORM_SOURCE_DIR) + "/bench/data/crowned_slab.json";
  validity::CheckOptions o;
  if (state.range(0) == 0)
    o.tolerances.exactTessellationOfTolerance = 0.25;
  bool valid = false;
  for (auto _ : state) {
    const FeatureModel model(readModel(path));
    validity::Checker checker(o);
    const validity::Report r = checker.check(model);
    valid = r.valid();
    benchmark::DoNotOptimize(r.violations.data());
  }
  state.counters["valid"] = valid ? 1 : 0;
}
BENCHMARK(BM_Check_crownedSlab)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

/// Issue 13's exact splitting (bench/data/split_boss.json): a freeform boss
/// on a block, cut in two by a slot, with a pocket leaving a floor of 0.2
/// (thinner than h) beside it; the split decided by CGAL booleans of the
/// certified tessellations. From the document to the report. Arg 0, the
/// baseline in the same run: the same check with --voxel-only (no exact
/// stage at all); arg 1: with it.
void BM_Check_splitBoss(benchmark::State& state) {
  const std::string path = std::string(SEMFORM_SOURCE_DIR) + "/bench/data/split_boss.json";
  validity::CheckOptions o;
  o.exact = state.range(0) != 0;
  bool split = false;
  for (auto _ : state) {
    const FeatureModel model(readModel(path));
    validity::Checker checker(o);
    const validity::Report r = checker.check(model);
    split = std::any_of(r.violations.begin(), r.violations.end(),
                        [](const validity::Violation& v) { return v.kind == validity::ViolationKind::Splitting; });
    benchmark::DoNotOptimize(r.violations.data());
  }
  state.counters["split"] = split ? 1 : 0;
}
BENCHMARK(BM_Check_splitBoss)->ArgName("exact")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

/// The crowned slab's B-rep tessellated at the error bound both the exact
/// tier and the sampling ask of it (tolerance / 2 = h / 20 = 0.025 mm), as
/// a check does it once per feature shape; beside it in the same run, the
/// baseline: Open CASCADE's BRepMesh_IncrementalMesh meshing the same NURBS
/// faces to that deflection (BM_Tessellate_crownedSlab_occt).
const nurbs::Brep& crownedSlabBrep(std::size_t feature = 0) {
  static const FeatureModel model(readModel(std::string(SEMFORM_SOURCE_DIR) + "/bench/data/crowned_slab.json"));
  return model.features()[feature].brep;
}
constexpr double kSlabTessellationTolerance = 0.025;

void BM_Tessellate_crownedSlab(benchmark::State& state) {
  const nurbs::Brep& b = crownedSlabBrep(static_cast<std::size_t>(state.range(0)));
  std::size_t triangles = 0;
  double bound = 0;
  for (auto _ : state) {
    const nurbs::TriangleMesh m = nurbs::tessellate(b, {kSlabTessellationTolerance});
    triangles = m.triangles.size();
    bound = m.errorBound;
    benchmark::DoNotOptimize(m.vertices.data());
  }
  state.counters["triangles"] = static_cast<double>(triangles);
  state.counters["bound"] = bound;
}
BENCHMARK(BM_Tessellate_crownedSlab)
    ->ArgName("feature")
    ->DenseRange(0, 2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

/// The rods scene's tessellations at the exact tier's tolerance, one feature
/// after another (one thread): the part of the overlap run's sampling that
/// is not scan conversion (docs/benchmarks.md "where the time goes").
void BM_Tessellate_rods(benchmark::State& state) {
  const FeatureModel m = rodModel(rodScene(static_cast<int>(state.range(0))).document);
  std::size_t triangles = 0;
  for (auto _ : state) {
    triangles = 0;
    for (const auto& f : m.features()) {
      const nurbs::TriangleMesh t = nurbs::tessellate(f.brep, {rodSampling().voxelSize / 20}); // the sampling's h / 20
      triangles += t.triangles.size();
      benchmark::DoNotOptimize(t.vertices.data());
    }
  }
  state.counters["triangles"] = static_cast<double>(triangles);
}
BENCHMARK(BM_Tessellate_rods)->Arg(100)->Unit(benchmark::kMillisecond)->UseRealTime();

/// The rods scene's whole sampling stage (tessellation and scan conversion
/// of every feature, in parallel across features), repeated: the stage's
/// steady cost, beside the one cold run inside BM_Overlaps_rods_semform.
void BM_Sample_rods(benchmark::State& state) {
  const FeatureModel m = rodModel(rodScene(static_cast<int>(state.range(0))).document);
  for (auto _ : state) {
    const auto in = cells::sampleFeatures(m, rodSampling());
    benchmark::DoNotOptimize(in.data());
  }
}
BENCHMARK(BM_Sample_rods)->Arg(100)->Unit(benchmark::kMillisecond)->UseRealTime();

/// One parameter edit on a checked model: re-solve, re-sample the changed
/// feature, update the cells, check the interaction scope.
void BM_Check_editLatency(benchmark::State& state) {
  const Generated g = plate(static_cast<int>(state.range(0)));
  validity::CheckOptions o;
  o.hints = false;
  validity::Checker checker(o);
  checker.check(*g.model);
  auto model = g.model;
  bool deeper = true, allValid = true;
  for (auto _ : state) {
    Operation op;
    op.kind = Operation::Kind::Modify;
    op.feature = "f1"; // a blind hole
    op.params = {{"depth", deeper ? 5.5 : 5.0}};
    deeper = !deeper;
    const validity::EditOutcome e = validity::applyOperation(model, op, checker);
    allValid = allValid && e.committed;
    model = e.model;
  }
  state.counters["features"] = static_cast<double>(g.model->features().size());
  state.counters["all_committed"] = allValid ? 1 : 0;
}

/// semform's cellular decomposition of the solved features (sampling + cells).
std::set<std::pair<int, int>> semformOverlaps(const FeatureModel& m) {
  const auto in = cells::sampleFeatures(m, {0.5});
  const auto cm = cells::CellularModel::build(in);
  std::set<std::pair<int, int>> out;
  for (const auto& o : cm.overlaps())
    out.insert({o.a, o.b});
  return out;
}

void BM_Cells_semformDecomposition(benchmark::State& state) {
  const Generated g = plate(static_cast<int>(state.range(0)));
  std::size_t pairs = 0;
  for (auto _ : state)
    pairs = semformOverlaps(*g.model).size();
  state.counters["features"] = static_cast<double>(g.prims.size());
  state.counters["overlapping_pairs"] = static_cast<double>(pairs);
}

/// The interactive case: one feature changed, its level set re-sampled and
/// the cellular model updated (the others are kept), against OCCT's full
/// decomposition (it has no incremental mode) in BM_Cells_occtCellsBuilder.
void BM_Cells_semformAfterOneEdit(benchmark::State& state) {
  const Generated g = plate(static_cast<int>(state.range(0)));
  const FeatureModel& m = *g.model;
  auto in = cells::sampleFeatures(m, {0.5});
  cells::CellularModel cm = cells::CellularModel::build(in);
  // The blind hole f1, 5 or 5.5 deep.
  const FeatureModel deeper = m.apply([] {
    Operation op;
    op.kind = Operation::Kind::Modify;
    op.feature = "f1";
    op.params = {{"depth", 5.5}};
    return op;
  }());
  const nurbs::Brep* shapes[2] = {&m.find("f1")->brep, &deeper.find("f1")->brep};
  int k = 0;
  std::size_t pairs = 0;
  for (auto _ : state) {
    in[2].levelSet = implicit::sampleBrep(*shapes[++k % 2], {0.5}, "f1");
    cm = cm.updated(in, {2});
    pairs = cm.overlaps().size();
  }
  state.counters["features"] = static_cast<double>(in.size());
  state.counters["overlapping_pairs"] = static_cast<double>(pairs);
}
BENCHMARK(BM_Cells_semformAfterOneEdit)->Apply(featureCounts);

#ifdef SEMFORM_HAVE_OCCT
TopoDS_Shape occtShape(const Prim& p) {
  if (p.cylinder)
    return BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(p.x, p.y, p.z), gp_Dir(0, 0, 1)), p.a, p.b).Shape();
  return BRepPrimAPI_MakeBox(gp_Pnt(p.x, p.y, p.z), p.a, p.b, p.c).Shape();
}

using semform::bench::occtOverlaps;

std::vector<TopoDS_Shape> occtRodShapes(const RodScene& sc) {
  std::vector<TopoDS_Shape> shapes{BRepPrimAPI_MakeBox(gp_Pnt(0, 0, 0), 200, 200, 20).Shape()};
  for (const auto& r : sc.rods) {
    const gp_Dir d(r.axis == 0 ? 1 : 0, r.axis == 1 ? 1 : 0, r.axis == 2 ? 1 : 0);
    shapes.push_back(BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(r.x, r.y, r.z), d), 5, r.len).Shape());
  }
  return shapes;
}

/// OCCT's General Fuse cells on the same solids (analytic box and
/// cylinders: its best case), and how semform's answer compares: the same
/// pairs, the largest volume difference relative to OCCT's (beyond 0.02 mm³),
/// and whether each OCCT volume lies inside semform's bound.
void BM_Overlaps_rods_occt(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const RodScene sc = rodScene(n);
  const auto shapes = occtRodShapes(sc);
  std::map<std::pair<int, int>, double> vol;
  std::set<std::pair<int, int>> pairs;
  for (auto _ : state) {
    vol.clear();
    pairs = occtOverlaps(shapes, &vol);
  }
  compareWithSemform(state, pairs, vol, semformRodAnswer(n, sc));
}
// Up to 200 rods: General Fuse of 1000 would take many minutes.
BENCHMARK(BM_Overlaps_rods_occt)->Apply([](benchmark::internal::Benchmark* b) { rodRuns(b, 200); })->UseRealTime();

/// OCCT's exact area and volume of the rods scene's solids (the baseline of BM_Solve_rods_semform).
void BM_Measures_rods_occt(benchmark::State& state) {
  const auto shapes = occtRodShapes(rodScene(static_cast<int>(state.range(0))));
  double volume = 0;
  for (auto _ : state) {
    volume = 0;
    for (const auto& s : shapes) {
      GProp_GProps v, a;
      BRepGProp::VolumeProperties(s, v, 1e-9);
      BRepGProp::SurfaceProperties(s, a, 1e-9);
      volume += v.Mass();
      benchmark::DoNotOptimize(a.Mass());
    }
  }
  state.counters["total_volume"] = volume;
}
BENCHMARK(BM_Measures_rods_occt)->Arg(100)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Cells_occtCellsBuilder(benchmark::State& state) {
  const Generated g = plate(static_cast<int>(state.range(0)));
  std::vector<TopoDS_Shape> shapes;
  for (const auto& p : g.prims)
    shapes.push_back(occtShape(p));
  std::set<std::pair<int, int>> pairs;
  for (auto _ : state)
    pairs = occtOverlaps(shapes);
  state.counters["features"] = static_cast<double>(g.prims.size());
  state.counters["overlapping_pairs"] = static_cast<double>(pairs.size());
  // The same answer as semform's?
  state.counters["same_pairs_as_semform"] = pairs == semformOverlaps(*g.model) ? 1 : 0;
}
BENCHMARK(BM_Cells_occtCellsBuilder)->Apply(featureCounts);

/// OCCT face of a semform NURBS surface (the STEP plugin's conversion).
TopoDS_Face occtFace(const nurbs::NurbsSurface& s) {
  return BRepBuilderAPI_MakeFace(io::detail::toOcct(s), 1e-7).Face();
}

void BM_Tessellate_crownedSlab_occt(benchmark::State& state) {
  std::vector<TopoDS_Face> faces;
  for (const auto& f : crownedSlabBrep().faces())
    faces.push_back(occtFace(f.surface));
  std::size_t triangles = 0;
  for (auto _ : state) {
    triangles = 0;
    for (auto& f : faces) {
      state.PauseTiming();
      BRepTools::Clean(f);
      state.ResumeTiming();
      BRepMesh_IncrementalMesh mesh(f, kSlabTessellationTolerance, false, 0.5, false);
      TopLoc_Location loc;
      const Handle(Poly_Triangulation) t = BRep_Tool::Triangulation(f, loc);
      triangles += t.IsNull() ? 0 : static_cast<std::size_t>(t->NbTriangles());
    }
  }
  state.counters["triangles"] = static_cast<double>(triangles);
}
BENCHMARK(BM_Tessellate_crownedSlab_occt)->Unit(benchmark::kMillisecond)->UseRealTime();
#endif

} // namespace

BENCHMARK(BM_Check_full)->Arg(10)->Arg(100)->Arg(500)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Check_editLatency)->Arg(100)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Cells_semformDecomposition)->Apply(featureCounts);

BENCHMARK_MAIN();
