// Definition-point solving: the prototype-driven solver against a plain
// Gauss–Newton baseline on the same systems in the same run, and the
// 53-feature example model solved as a whole.

#include "semform/kernel/feature_model.h"

#include <benchmark/benchmark.h>
#include <cmath>

using namespace semform;

namespace {

/// A planar chain of n points (a freeform outline's definition points):
/// first fixed, distances between neighbours, angles at interior points,
/// all in the z = 0 plane. One rotational degree of freedom stays open.
PointSystem chain(int n, double scale) {
  PointSystem s;
  for (int i = 0; i < n; ++i) {
    const double a = 0.8 * i / n * 3.14159265358979323846;
    s.names.push_back("p" + std::to_string(i));
    s.prototype.emplace_back(10 * std::cos(a) + 0.3 * i, 10 * std::sin(a), 0);
  }
  PointConstraint f;
  f.id = "fix";
  f.kind = PointConstraint::Kind::Fix;
  f.points = {0};
  f.at = s.prototype[0];
  s.constraints.push_back(f);
  for (int i = 0; i + 1 < n; ++i) {
    PointConstraint d;
    d.id = "d" + std::to_string(i);
    d.kind = PointConstraint::Kind::Distance;
    d.points = {i, i + 1};
    d.value = (s.prototype[static_cast<std::size_t>(i + 1)] - s.prototype[static_cast<std::size_t>(i)]).norm() * scale;
    s.constraints.push_back(d);
  }
  for (int i = 1; i + 1 < n; ++i) {
    PointConstraint a;
    a.id = "a" + std::to_string(i);
    a.kind = PointConstraint::Kind::Angle;
    a.points = {i - 1, i, i + 1};
    const Vec3 u = s.prototype[static_cast<std::size_t>(i - 1)] - s.prototype[static_cast<std::size_t>(i)];
    const Vec3 v = s.prototype[static_cast<std::size_t>(i + 1)] - s.prototype[static_cast<std::size_t>(i)];
    a.value = std::atan2(u.cross(v).norm(), u.dot(v)) * 180 / 3.14159265358979323846 - (scale - 1) * 10;
    s.constraints.push_back(a);
  }
  PointConstraint pl;
  pl.id = "plane";
  pl.kind = PointConstraint::Kind::Plane;
  for (int i = 0; i < n; ++i)
    pl.points.push_back(i);
  pl.hasNormal = true;
  pl.normal = Vec3::UnitZ();
  s.constraints.push_back(pl);
  return s;
}

std::vector<double> prototypeValues(int n) {
  const PointSystem proto = chain(n, 1.0);
  std::vector<double> v;
  for (const auto& c : proto.constraints)
    v.push_back(c.value);
  return v;
}

void BM_SolvePoints_prototypeDriven(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const PointSystem s = chain(n, 1.3);
  const auto pv = prototypeValues(n);
  for (auto _ : state) {
    const auto r = solvePoints(s, pv);
    if (r.status != PointSolveStatus::Solved)
      state.SkipWithError("not solved");
    benchmark::DoNotOptimize(r.points.data());
  }
  state.counters["points"] = n;
}

void BM_SolvePoints_plainGaussNewton(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const PointSystem s = chain(n, 1.3);
  const auto pv = prototypeValues(n);
  PointSolveOptions o;
  o.plainGaussNewton = true;
  for (auto _ : state) {
    const auto r = solvePoints(s, pv, o);
    benchmark::DoNotOptimize(r.points.data());
  }
  state.counters["points"] = n;
}

void BM_SolveModel_53features(benchmark::State& state) {
  const ModelDocument doc = readModel(std::string(SEMFORM_SOURCE_DIR) + "/examples/perforated_plate.json");
  for (auto _ : state) {
    const FeatureModel m(doc);
    benchmark::DoNotOptimize(m.features().data());
  }
  state.counters["features"] = static_cast<double>(doc.features.size());
}

} // namespace

BENCHMARK(BM_SolvePoints_prototypeDriven)->Arg(5)->Arg(20)->Arg(50)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SolvePoints_plainGaussNewton)->Arg(5)->Arg(20)->Arg(50)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SolveModel_53features)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
