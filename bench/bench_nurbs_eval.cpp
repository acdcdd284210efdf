// NURBS evaluation throughput (points/s): semform against a naive Cox-de Boor
// recursion and Open CASCADE's Geom_BSplineSurface / GeomAdaptor_Surface, on
// the same geometry in the same run. Grid order (u outer, v inner).

#include "semform/nurbs/curve.h"
#include "semform/nurbs/surface.h"

#include <benchmark/benchmark.h>
#include <cmath>
#include <random>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#ifdef SEMFORM_HAVE_OCCT
#include <GeomAdaptor_Surface.hxx>
#include <Geom_BSplineCurve.hxx>
#include <Geom_BSplineSurface.hxx>
#include <TColStd_Array1OfInteger.hxx>
#include <TColStd_Array1OfReal.hxx>
#include <TColStd_Array2OfReal.hxx>
#include <TColgp_Array1OfPnt.hxx>
#include <TColgp_Array2OfPnt.hxx>
#endif

using namespace semform::nurbs;

namespace {

constexpr int kGrid = 128; // 16384 points per iteration
constexpr int kN = 6;      // 6 x 6 control points, bicubic

std::vector<double> clampedUniform(int n, int p) {
  std::vector<double> k(static_cast<std::size_t>(p + 1), 0.0);
  for (int i = 1; i < n - p; ++i)
    k.push_back(static_cast<double>(i) / (n - p));
  k.insert(k.end(), static_cast<std::size_t>(p + 1), 1.0);
  return k;
}

struct Fixture {
  std::vector<std::vector<Vec3>> P;
  std::vector<std::vector<double>> W;
  std::vector<double> knots;
  Fixture() {
    std::mt19937 rng(42);
    std::uniform_real_distribution<double> z(-1, 1), w(0.5, 2);
    knots = clampedUniform(kN, 3);
    P.assign(kN, std::vector<Vec3>(kN));
    W.assign(kN, std::vector<double>(kN));
    for (int i = 0; i < kN; ++i)
      for (int j = 0; j < kN; ++j) {
        P[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] = Vec3(i, j, z(rng));
        W[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] = w(rng);
      }
  }
  NurbsSurface surface(bool rational) const {
    return NurbsSurface(3, 3, knots, knots, P, rational ? W : std::vector<std::vector<double>>{});
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

double param(int i) {
  return static_cast<double>(i) / (kGrid - 1);
}

// --- naive Cox-de Boor recursion (The NURBS Book eq. 2.5), every basis function ---
double coxDeBoor(const std::vector<double>& U, int i, int p, double u) {
  if (p == 0) {
    const bool last = u == U.back() && U[static_cast<std::size_t>(i + 1)] == U.back() &&
                      U[static_cast<std::size_t>(i)] < U[static_cast<std::size_t>(i + 1)];
    return (u >= U[static_cast<std::size_t>(i)] && u < U[static_cast<std::size_t>(i + 1)]) || last ? 1.0 : 0.0;
  }
  double a = 0, b = 0;
  const double d1 = U[static_cast<std::size_t>(i + p)] - U[static_cast<std::size_t>(i)];
  const double d2 = U[static_cast<std::size_t>(i + p + 1)] - U[static_cast<std::size_t>(i + 1)];
  if (d1 > 0)
    a = (u - U[static_cast<std::size_t>(i)]) / d1 * coxDeBoor(U, i, p - 1, u);
  if (d2 > 0)
    b = (U[static_cast<std::size_t>(i + p + 1)] - u) / d2 * coxDeBoor(U, i + 1, p - 1, u);
  return a + b;
}

Vec3 naiveSurfacePoint(const Fixture& f, bool rational, double u, double v) {
  Vec3 num = Vec3::Zero();
  double den = 0;
  for (int i = 0; i < kN; ++i) {
    const double Ni = coxDeBoor(f.knots, i, 3, u);
    if (Ni == 0)
      continue;
    for (int j = 0; j < kN; ++j) {
      const double Nj = coxDeBoor(f.knots, j, 3, v);
      const double w = rational ? f.W[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] : 1.0;
      num += Ni * Nj * w * f.P[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
      den += Ni * Nj * w;
    }
  }
  return num / den;
}

template <class Eval> void runGrid(benchmark::State& state, int threads, Eval&& eval) {
  tbb::task_arena arena(threads);
  for (auto _ : state) {
    double sink = 0;
    if (threads == 1) {
      for (int i = 0; i < kGrid; ++i)
        for (int j = 0; j < kGrid; ++j)
          sink += eval(param(i), param(j)).x();
    } else {
      std::vector<double> partial(kGrid, 0.0);
      arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<int>(0, kGrid), [&](const tbb::blocked_range<int>& r) {
          for (int i = r.begin(); i < r.end(); ++i) {
            double s = 0;
            for (int j = 0; j < kGrid; ++j)
              s += eval(param(i), param(j)).x();
            partial[static_cast<std::size_t>(i)] = s;
          }
        });
      });
      for (double s : partial)
        sink += s;
    }
    benchmark::DoNotOptimize(sink);
  }
  state.SetItemsProcessed(state.iterations() * kGrid * kGrid);
}

void BM_Surface_semform(benchmark::State& state) {
  const NurbsSurface s = fixture().surface(state.range(0) != 0);
  runGrid(state, static_cast<int>(state.range(1)), [&](double u, double v) { return s.point(u, v); });
}

void BM_Surface_semformGrid(benchmark::State& state) {
  const NurbsSurface s = fixture().surface(state.range(0) != 0);
  std::vector<double> us(kGrid), vs(kGrid);
  for (int i = 0; i < kGrid; ++i)
    us[static_cast<std::size_t>(i)] = vs[static_cast<std::size_t>(i)] = param(i);
  std::vector<Vec3> out(static_cast<std::size_t>(kGrid * kGrid));
  for (auto _ : state) {
    s.evaluateGrid(us, vs, out.data());
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * kGrid * kGrid);
}

void BM_Surface_naiveCoxDeBoor(benchmark::State& state) {
  const bool rational = state.range(0) != 0;
  runGrid(state, static_cast<int>(state.range(1)),
          [&](double u, double v) { return naiveSurfacePoint(fixture(), rational, u, v); });
}

void BM_Curve_semform(benchmark::State& state) {
  const Fixture& f = fixture();
  std::vector<Vec3> P(f.P[2]);
  const NurbsCurve c(3, f.knots, P, state.range(0) ? f.W[2] : std::vector<double>{});
  for (auto _ : state) {
    double sink = 0;
    for (int i = 0; i < kGrid * kGrid; ++i)
      sink += c.point(static_cast<double>(i) / (kGrid * kGrid - 1)).x();
    benchmark::DoNotOptimize(sink);
  }
  state.SetItemsProcessed(state.iterations() * kGrid * kGrid);
}

void BM_Curve_naiveCoxDeBoor(benchmark::State& state) {
  const Fixture& f = fixture();
  const bool rational = state.range(0) != 0;
  for (auto _ : state) {
    double sink = 0;
    for (int k = 0; k < kGrid * kGrid; ++k) {
      const double u = static_cast<double>(k) / (kGrid * kGrid - 1);
      Vec3 num = Vec3::Zero();
      double den = 0;
      for (int i = 0; i < kN; ++i) {
        const double w = rational ? f.W[2][static_cast<std::size_t>(i)] : 1.0;
        const double N = coxDeBoor(f.knots, i, 3, u) * w;
        num += N * f.P[2][static_cast<std::size_t>(i)];
        den += N;
      }
      sink += num.x() / den;
    }
    benchmark::DoNotOptimize(sink);
  }
  state.SetItemsProcessed(state.iterations() * kGrid * kGrid);
}

#ifdef SEMFORM_HAVE_OCCT
// The fixture's clamped uniform cubic knots in OCCT's (value, multiplicity) form.
constexpr int kOcctKnots = kN - 3 + 1;
TColStd_Array1OfReal occtKnots() {
  TColStd_Array1OfReal knots(1, kOcctKnots);
  for (int i = 0; i < kOcctKnots; ++i)
    knots.SetValue(i + 1, static_cast<double>(i) / (kOcctKnots - 1));
  return knots;
}
TColStd_Array1OfInteger occtMults() {
  TColStd_Array1OfInteger mults(1, kOcctKnots);
  for (int i = 0; i < kOcctKnots; ++i)
    mults.SetValue(i + 1, (i == 0 || i == kOcctKnots - 1) ? 4 : 1);
  return mults;
}

Handle(Geom_BSplineSurface) occtSurface(bool rational) {
  const Fixture& f = fixture();
  TColgp_Array2OfPnt poles(1, kN, 1, kN);
  TColStd_Array2OfReal weights(1, kN, 1, kN);
  for (int i = 0; i < kN; ++i)
    for (int j = 0; j < kN; ++j) {
      const Vec3& p = f.P[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
      poles.SetValue(i + 1, j + 1, gp_Pnt(p.x(), p.y(), p.z()));
      weights.SetValue(i + 1, j + 1, rational ? f.W[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] : 1.0);
    }
  const TColStd_Array1OfReal knots = occtKnots();
  const TColStd_Array1OfInteger mults = occtMults();
  if (rational)
    return new Geom_BSplineSurface(poles, weights, knots, knots, mults, mults, 3, 3);
  return new Geom_BSplineSurface(poles, knots, knots, mults, mults, 3, 3);
}

void BM_Surface_occtGeomAdaptor(benchmark::State& state) {
  const Handle(Geom_BSplineSurface) s = occtSurface(state.range(0) != 0);
  const int threads = static_cast<int>(state.range(1));
  // One adaptor per evaluation call site is what OCCT users write; the
  // adaptor caches spans, so give each thread its own.
  runGrid(state, threads, [&](double u, double v) {
    thread_local GeomAdaptor_Surface* ad = nullptr;
    thread_local const Geom_BSplineSurface* owner = nullptr;
    if (owner != s.get()) {
      delete ad;
      ad = new GeomAdaptor_Surface(s);
      owner = s.get();
    }
    const gp_Pnt p = ad->Value(u, v);
    return Vec3(p.X(), p.Y(), p.Z());
  });
}

void BM_Surface_occtGeomBSpline(benchmark::State& state) {
  const Handle(Geom_BSplineSurface) s = occtSurface(state.range(0) != 0);
  runGrid(state, 1, [&](double u, double v) {
    const gp_Pnt p = s->Value(u, v);
    return Vec3(p.X(), p.Y(), p.Z());
  });
}

void BM_Curve_occtGeomBSpline(benchmark::State& state) {
  const Fixture& f = fixture();
  TColgp_Array1OfPnt poles(1, kN);
  TColStd_Array1OfReal weights(1, kN);
  for (int i = 0; i < kN; ++i) {
    const Vec3& p = f.P[2][static_cast<std::size_t>(i)];
    poles.SetValue(i + 1, gp_Pnt(p.x(), p.y(), p.z()));
    weights.SetValue(i + 1, state.range(0) ? f.W[2][static_cast<std::size_t>(i)] : 1.0);
  }
  const TColStd_Array1OfReal knots = occtKnots();
  const TColStd_Array1OfInteger mults = occtMults();
  Handle(Geom_BSplineCurve) c = state.range(0) ? new Geom_BSplineCurve(poles, weights, knots, mults, 3)
                                               : new Geom_BSplineCurve(poles, knots, mults, 3);
  for (auto _ : state) {
    double sink = 0;
    for (int i = 0; i < kGrid * kGrid; ++i)
      sink += c->Value(static_cast<double>(i) / (kGrid * kGrid - 1)).X();
    benchmark::DoNotOptimize(sink);
  }
  state.SetItemsProcessed(state.iterations() * kGrid * kGrid);
}
#endif

} // namespace

// Args: {rational, threads}.
BENCHMARK(BM_Surface_semform)->ArgsProduct({{0, 1}, {1, 2}})->ArgNames({"rational", "threads"})->UseRealTime();
BENCHMARK(BM_Surface_semformGrid)->Arg(0)->Arg(1)->ArgName("rational")->UseRealTime();
BENCHMARK(BM_Surface_naiveCoxDeBoor)->ArgsProduct({{0, 1}, {1, 2}})->ArgNames({"rational", "threads"})->UseRealTime();
#ifdef SEMFORM_HAVE_OCCT
BENCHMARK(BM_Surface_occtGeomAdaptor)->ArgsProduct({{0, 1}, {1, 2}})->ArgNames({"rational", "threads"})->UseRealTime();
BENCHMARK(BM_Surface_occtGeomBSpline)->Args({0, 1})->Args({1, 1})->ArgNames({"rational", "threads"})->UseRealTime();
BENCHMARK(BM_Curve_occtGeomBSpline)->Arg(0)->Arg(1)->ArgName("rational");
#endif
BENCHMARK(BM_Curve_semform)->Arg(0)->Arg(1)->ArgName("rational");
BENCHMARK(BM_Curve_naiveCoxDeBoor)->Arg(0)->Arg(1)->ArgName("rational");

BENCHMARK_MAIN();
