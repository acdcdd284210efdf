// Interference detection on geometry the rods scene never held (issue 26):
// benchmark families of a block and N features of one kind — oblique
// cylinders of mixed radii, skins through three ellipses, swept ribs,
// revolved knobs, freeform bosses — at random rotations (fixed seeds,
// bench/families/families.py writes the documents). semform runs what
// `semform cells` runs, from the document to the cells and the exact
// overlaps; Open CASCADE's General Fuse runs in the same process on the
// very solids semform exports (features.step, read back by OCCT's own STEP
// reader), with BRepGProp at an explicit precision for the shared volumes.

#include "manifold_peer.h"
#include "semform/cells/cellular_model.h"
#include "semform/cells/clearance.h"
#include "semform/cells/overlaps.h"
#include "semform/cells/sampling.h"
#include "semform/io/step.h"
#include "semform/kernel/model_document.h"

#include <algorithm>
#include <benchmark/benchmark.h>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#ifdef SEMFORM_HAVE_OCCT
#include "occt_peer.h"

#include <BRepBndLib.hxx>
#include <BRepExtrema_DistShapeShape.hxx>
#include <Bnd_Box.hxx>
#include <STEPControl_Reader.hxx>
#include <TopExp_Explorer.hxx>
#include <TopoDS.hxx>
#endif

using namespace semform;

namespace {

const char* const kFamilies[] = {"oblique", "lofted", "swept", "knobs", "bosses", "rods"};

std::string familyName(const benchmark::State& state) {
  return kFamilies[state.range(0)];
}

/// The family's document, as bench/families/families.py writes it.
const std::string& familyDocument(const std::string& family, int n) {
  static std::map<std::pair<std::string, int>, std::string> docs;
  auto& doc = docs[{family, n}];
  if (doc.empty()) {
    const std::string cmd = "/usr/bin/python3 " + std::string(SEMFORM_SOURCE_DIR) + "/bench/families/families.py " +
                            family + " " + std::to_string(n);
    FILE* p = popen(cmd.c_str(), "r");
    if (!p)
      throw std::runtime_error("cannot run " + cmd);
    char buf[65536];
    for (std::size_t got; (got = fread(buf, 1, sizeof buf, p)) > 0;)
      doc.append(buf, got);
    if (pclose(p) != 0 || doc.empty())
      throw std::runtime_error(cmd + " failed");
  }
  return doc;
}

std::string documentPath(const std::string& family, int n) {
  return std::string(SEMFORM_SOURCE_DIR) + "/bench/families/" + family + "_" + std::to_string(n) + ".json";
}

struct Answer {
  std::vector<cells::ExactOverlap> overlaps;
  std::vector<std::string> ids;
  FeatureModel model;
};
std::map<std::pair<std::string, int>, Answer> answers;

/// semform from the document to the cells and the exact overlaps, as `semform cells` (a session: h / 20
/// sampling, the exact tier refining where features meet).
Answer semformRun(const std::string& family, int n, double stages[4]) {
  using clock = std::chrono::steady_clock;
  const auto ms = [](clock::time_point a, clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  const auto t0 = clock::now();
  FeatureModel m(parseModel(familyDocument(family, n), documentPath(family, n)));
  const auto t1 = clock::now();
  implicit::SamplingOptions so;
  so.voxelSize = m.document().sampling.voxelSize;
  const auto in = cells::sampleFeatures(m, so);
  const auto t2 = clock::now();
  const auto cm = cells::CellularModel::build(in);
  benchmark::DoNotOptimize(cm.cells().data());
  const auto t3 = clock::now();
  Answer a{cells::exactOverlaps(in), {}, std::move(m)};
  const auto t4 = clock::now();
  for (const auto& f : a.model.features())
    a.ids.push_back(f.id);
  stages[0] = ms(t0, t1);
  stages[1] = ms(t1, t2);
  stages[2] = ms(t2, t3);
  stages[3] = ms(t3, t4);
  return a;
}

void BM_Overlaps_family_semform(benchmark::State& state) {
  const std::string family = familyName(state);
  const int n = static_cast<int>(state.range(1));
  double stages[4] = {0, 0, 0, 0};
  for (auto _ : state)
    answers.insert_or_assign({family, n}, semformRun(family, n, stages));
  state.SetLabel(family);
  const Answer& a = answers.at({family, n});
  state.counters["overlapping_pairs"] = static_cast<double>(a.overlaps.size());
  state.counters["solve_ms"] = stages[0];
  state.counters["sample_ms"] = stages[1];
  state.counters["cells_ms"] = stages[2];
  state.counters["overlaps_ms"] = stages[3];
  double widest = 0;
  for (const auto& o : a.overlaps)
    widest = std::max(widest, o.bound / std::max(std::abs(o.volume), 1e-300));
  state.counters["widest_relative_bound"] = widest;
}

void familyRuns(benchmark::internal::Benchmark* b) {
  for (int f = 0; f < 5; ++f)
    for (int n : {20, 100, 200})
      b->Args({f, n});
  b->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(1)->ArgNames({"family", "n"});
}
BENCHMARK(BM_Overlaps_family_semform)->Apply(familyRuns)->UseRealTime();

/// Clearance and contact (`cells --gap 1`) on each family at N = 100: the
/// gap analysis alone, on the inputs and exact overlaps `cells` has already
/// made (sampled and found before the clock); OCCT's BRepExtrema on the same
/// solids is the peer (BM_Gap_family_occt).
constexpr double kGap = 1.0;
struct GapAnswer {
  cells::GapReport report;
  std::vector<cells::ExactOverlap> overlaps;
};
std::map<std::string, GapAnswer> gapAnswers;
void BM_Gap_family_semform(benchmark::State& state) {
  const std::string family = familyName(state);
  const int n = static_cast<int>(state.range(1));
  FeatureModel m(parseModel(familyDocument(family, n), documentPath(family, n)));
  implicit::SamplingOptions so;
  so.voxelSize = m.document().sampling.voxelSize;
  const auto in = cells::sampleFeatures(m, so);
  GapAnswer a;
  a.overlaps = cells::exactOverlaps(in);
  cells::GapOptions go;
  go.gap = kGap;
  for (auto _ : state)
    a.report = cells::gapAnalysis(in, a.overlaps, go);
  state.SetLabel(family);
  state.counters["contacts"] = static_cast<double>(a.report.contacts.size());
  state.counters["clearances"] = static_cast<double>(a.report.clearances.size());
  double widest = 0;
  for (const auto& c : a.report.clearances)
    widest = std::max(widest, c.bound);
  state.counters["widest_distance_bound"] = widest;
  gapAnswers[family + "/" + std::to_string(n)] = std::move(a);
}
void gapRuns(benchmark::internal::Benchmark* b) {
  for (int f = 0; f < 6; ++f)
    b->Args({f, 100});
  b->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(1)->ArgNames({"family", "n"});
}
BENCHMARK(BM_Gap_family_semform)->Apply(gapRuns)->UseRealTime();

/// Manifold (manifold-3d from npm, WASM, one thread) on the oblique family:
/// the block and the cylinders as mesh solids, 128 segments per circle, each
/// pair whose boxes meet intersected (bench/manifold/overlaps.mjs); the time
/// is the node program's own, from the scene to the answers. scripts/bench
/// installs it and names its folder in SEMFORM_MANIFOLD_DIR. Manifold's
/// polygons make its volumes smaller than the exact ones by about
/// 4·10⁻⁴ of a cylinder's, so only the pairs are compared.
void BM_Overlaps_family_manifold(benchmark::State& state) {
  const char* dir = std::getenv("SEMFORM_MANIFOLD_DIR");
  if (!dir || !*dir) {
    state.SkipWithError("SEMFORM_MANIFOLD_DIR is not set (scripts/bench installs manifold-3d and sets it)");
    return;
  }
  const std::string family = familyName(state);
  const int n = static_cast<int>(state.range(1));
  const nlohmann::json doc = nlohmann::json::parse(familyDocument(family, n));
  const auto& features = doc.at("features");
  const auto& base = features.at(0);
  nlohmann::json scene{
      {"block", {base.at("params").at("length"), base.at("params").at("width"), base.at("params").at("height")}},
      {"tolerance", 1e-9},
      {"cylinders", nlohmann::json::array()}};
  for (std::size_t i = 1; i < features.size(); ++i) {
    const auto& f = features[i];
    scene["cylinders"].push_back({{"origin", f.at("placement").at("origin")},
                                  {"rotation", f.at("placement").at("rotation")},
                                  {"radius", f.at("params").at("radius")},
                                  {"height", f.at("params").at("height")}});
  }
  const std::string path = std::string(dir) + "/" + family + "_" + std::to_string(n) + ".scene.json";
  std::ofstream(path) << scene.dump();
  std::set<std::pair<int, int>> pairs;
  for (auto _ : state) {
    std::string cmd;
    const auto answer = semform::bench::runManifold(dir, path, cmd);
    if (!answer) {
      state.SkipWithError(("the Manifold peer failed: " + cmd).c_str());
      return;
    }
    const nlohmann::json& r = *answer;
    pairs.clear();
    for (const auto& q : r.at("pairs"))
      pairs.insert({q[0].get<int>(), q[1].get<int>()});
    state.SetIterationTime(r.at("ms").get<double>() / 1000);
  }
  if (!answers.count({family, n})) {
    double stages[4];
    answers.insert_or_assign({family, n}, semformRun(family, n, stages));
  }
  std::set<std::pair<int, int>> ours;
  for (const auto& o : answers.at({family, n}).overlaps)
    ours.insert({o.a, o.b});
  state.SetLabel(family);
  state.counters["overlapping_pairs"] = static_cast<double>(pairs.size());
  state.counters["pairs_only_manifold"] =
      static_cast<double>(std::count_if(pairs.begin(), pairs.end(), [&](const auto& q) { return !ours.count(q); }));
  state.counters["pairs_only_semform"] =
      static_cast<double>(std::count_if(ours.begin(), ours.end(), [&](const auto& q) { return !pairs.count(q); }));
}
void manifoldRuns(benchmark::internal::Benchmark* b) {
  for (int n : {20, 100, 200})
    b->Args({0, n}); // the oblique family: cylinders, which Manifold can model
  b->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(1)->ArgNames({"family", "n"});
}
BENCHMARK(BM_Overlaps_family_manifold)->Apply(manifoldRuns)->UseManualTime();

#ifdef SEMFORM_HAVE_OCCT
/// The family's solids as semform exports them (features.step), read back by OCCT's STEP reader.
std::vector<TopoDS_Shape> stepShapes(const Answer& a, const std::string& family, int n) {
  std::vector<io::StepSolid> solids;
  for (const auto& f : a.model.features())
    solids.push_back({f.id, &f.brep});
  const auto dir = std::filesystem::temp_directory_path() / "semform-bench-families";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / (family + "_" + std::to_string(n) + ".step")).string();
  io::writeStep(path, solids, a.model.document().units);
  STEPControl_Reader reader;
  if (reader.ReadFile(path.c_str()) != IFSelect_RetDone)
    throw std::runtime_error("OCCT cannot read " + path);
  reader.TransferRoots();
  std::vector<TopoDS_Shape> shapes;
  for (int i = 1; i <= reader.NbShapes(); ++i)
    for (TopExp_Explorer ex(reader.Shape(i), TopAbs_SOLID); ex.More(); ex.Next())
      shapes.push_back(ex.Current());
  if (shapes.size() != solids.size())
    throw std::runtime_error(path + ": " + std::to_string(shapes.size()) + " solids read for " +
                             std::to_string(solids.size()) + " features");
  return shapes;
}

/// OCCT on the same solids, and how semform's answer compares (issue 26's
/// targets): the same pairs; volumes within max(0.1 %, 0.01 mm³) of OCCT's;
/// OCCT's volume inside semform's bound; bounds no wider than max(1 %, 0.01 mm³).
void BM_Overlaps_family_occt(benchmark::State& state) {
  const std::string family = familyName(state);
  const int n = static_cast<int>(state.range(1));
  if (!answers.count({family, n})) {
    double stages[4];
    answers.insert_or_assign({family, n}, semformRun(family, n, stages));
  }
  const Answer& ours = answers.at({family, n});
  const auto shapes = stepShapes(ours, family, n);
  std::map<std::pair<int, int>, double> vol;
  std::set<std::pair<int, int>> pairs;
  for (auto _ : state) {
    vol.clear();
    pairs = semform::bench::occtOverlaps(shapes, &vol);
  }
  state.SetLabel(family);
  std::set<std::pair<int, int>> ourPairs;
  double within = 0, outside = 0, wide = 0, worst = 0;
  for (const auto& o : ours.overlaps) {
    ourPairs.insert({o.a, o.b});
    const auto it = vol.find({o.a, o.b});
    if (it == vol.end())
      continue;
    const double d = std::abs(o.volume - it->second);
    worst = std::max(worst, d / std::max(it->second, 1e-300));
    const bool in = d <= std::max(1e-3 * it->second, 0.01);
    within += in;
    outside += d > o.bound;
    wide += o.bound > std::max(0.01 * std::abs(o.volume), 0.01);
    if ((!in || d > o.bound) && std::getenv("SEMFORM_BENCH_VERBOSE"))
      std::fprintf(stderr, "%s/%d %s %s: semform %.5f ± %.5f, OCCT %.5f\n", family.c_str(), n,
                   ours.ids[static_cast<std::size_t>(o.a)].c_str(), ours.ids[static_cast<std::size_t>(o.b)].c_str(),
                   o.volume, o.bound, it->second);
  }
  state.counters["overlapping_pairs"] = static_cast<double>(pairs.size());
  state.counters["same_pairs_as_semform"] = pairs == ourPairs ? 1 : 0;
  state.counters["pairs_only_occt"] =
      static_cast<double>(std::count_if(pairs.begin(), pairs.end(), [&](const auto& p) { return !ourPairs.count(p); }));
  state.counters["pairs_only_semform"] = static_cast<double>(
      std::count_if(ourPairs.begin(), ourPairs.end(), [&](const auto& p) { return !pairs.count(p); }));
  state.counters["volumes_within_target"] = within;
  state.counters["occt_outside_bound"] = outside;
  state.counters["bounds_too_wide"] = wide;
  state.counters["worst_volume_rel_diff"] = worst;
}
void occtRuns(benchmark::internal::Benchmark* b) {
  for (int f = 0; f < 5; ++f)
    for (int n : {20, 100, 200})
      b->Args({f, n});
  b->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(1)->ArgNames({"family", "n"});
}
BENCHMARK(BM_Overlaps_family_occt)->Apply(occtRuns)->UseRealTime();

/// OCCT's BRepExtrema_DistShapeShape on the same solids (features.step read
/// back), for every pair whose OCCT boxes come within the gap and that
/// semform does not list as overlapping; then how semform's clearances compare.
void BM_Gap_family_occt(benchmark::State& state) {
  const std::string family = familyName(state);
  const int n = static_cast<int>(state.range(1));
  const std::string key = family + "/" + std::to_string(n);
  if (!answers.count({family, n})) {
    double stages[4];
    answers.insert_or_assign({family, n}, semformRun(family, n, stages));
  }
  const Answer& ours = answers.at({family, n});
  const auto shapes = stepShapes(ours, family, n);
  std::set<std::pair<int, int>> overlapping;
  for (const auto& o : ours.overlaps)
    overlapping.insert({o.a, o.b});
  std::map<std::pair<int, int>, double> dist;
  for (auto _ : state) {
    dist.clear();
    std::vector<Bnd_Box> boxes(shapes.size());
    for (std::size_t i = 0; i < shapes.size(); ++i)
      BRepBndLib::Add(shapes[i], boxes[i]);
    for (std::size_t a = 0; a < shapes.size(); ++a)
      for (std::size_t b = a + 1; b < shapes.size(); ++b) {
        const std::pair<int, int> k{static_cast<int>(a), static_cast<int>(b)};
        if (overlapping.count(k) || boxes[a].Distance(boxes[b]) >= kGap)
          continue;
        BRepExtrema_DistShapeShape d(shapes[a], shapes[b]);
        if (d.IsDone() && d.Value() < kGap)
          dist[k] = d.Value();
      }
  }
  state.SetLabel(family);
  double worst = 0, outside = 0, missing = 0, clearances = 0;
  if (const auto it = gapAnswers.find(key); it != gapAnswers.end()) {
    std::map<std::pair<int, int>, const cells::Clearance*> mine;
    for (const auto& c : it->second.report.clearances)
      mine[{c.a, c.b}] = &c;
    for (const auto& [k, d] : dist) {
      if (d <= 1e-6)
        continue; // touching: a contact
      ++clearances;
      const auto m = mine.find(k);
      const bool verbose = std::getenv("SEMFORM_BENCH_VERBOSE") != nullptr;
      if (m == mine.end()) {
        missing += d < kGap * (1 - 1e-6);
        if (verbose)
          std::fprintf(stderr, "%s %s & %s: OCCT %.9f, semform none\n", key.c_str(),
                       ours.ids[static_cast<std::size_t>(k.first)].c_str(),
                       ours.ids[static_cast<std::size_t>(k.second)].c_str(), d);
        continue;
      }
      if (verbose && std::abs(m->second->distance - d) > 1e-6 * d)
        std::fprintf(stderr, "%s %s & %s: OCCT %.9f, semform %.9f ± %.2g\n", key.c_str(),
                     ours.ids[static_cast<std::size_t>(k.first)].c_str(),
                     ours.ids[static_cast<std::size_t>(k.second)].c_str(), d, m->second->distance, m->second->bound);
      worst = std::max(worst, std::abs(m->second->distance - d) / d);
      outside += m->second->distance - m->second->bound > d + 1e-7;
    }
  }
  state.counters["clearances"] = clearances;
  state.counters["pairs_only_occt"] = missing;
  state.counters["worst_distance_rel_diff"] = worst;
  state.counters["occt_below_semform_bound"] = outside;
}
BENCHMARK(BM_Gap_family_occt)->Apply(gapRuns)->UseRealTime();
#endif

} // namespace

BENCHMARK_MAIN();
