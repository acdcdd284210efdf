// The exact overlap tier against closed forms: a rod lying d deep in a
// block, touching and barely overlapping rods, Steinmetz solids, pair sets
// of random rod models against closed-form cylinder/box predicates, thread
// counts and incremental updates.

#include "semform/cells/overlaps.h"
#include "test_solids.h"
#include "test_util.h"

#include <cmath>
#include <random>
#include <set>
#include <tbb/global_control.h>

using namespace semform;
using namespace semform::cells;
using semform::test::boxAt;
using semform::test::kPi;
using semform::test::rodAt;

namespace {

constexpr double kH = 0.5;

FeatureInput sampled(const std::string& id, const nurbs::Brep& b) {
  implicit::SamplingOptions o;
  o.voxelSize = kH;
  o.tessellationTolerance = kH * implicit::kExactTierTolerance;
  return {id, true, implicit::sampleBrep(b, o, id)};
}
const ExactOverlap* findPair(const std::vector<ExactOverlap>& v, int a, int b) {
  for (const auto& o : v)
    if (o.a == a && o.b == b)
      return &o;
  return nullptr;
}

} // namespace

// A rod of radius r lying d deep in a block's top: the overlap is a
// circular segment of the rod's section times its length.
TEST(ExactOverlaps, RodLyingInBlockMatchesCircularSegment) {
  const double r = 5, L = 100;
  for (double d : {0.1, 0.3, 2.0}) {
    SCOPED_TRACE("d = " + std::to_string(d));
    const nurbs::Brep block = boxAt(Vec3(0, 0, 0), Vec3(200, 200, 20));
    const nurbs::Brep rod = rodAt(Vec3(50.3, 73.7, 20 + r - d), 0, r, L);
    const auto ov = exactOverlaps({sampled("block", block), sampled("rod", rod)});
    const ExactOverlap* o = findPair(ov, 0, 1);
    ASSERT_NE(o, nullptr) << "the pair is found at every depth";
    const double exact = L * (r * r * std::acos((r - d) / r) - (r - d) * std::sqrt(2 * r * d - d * d));
    EXPECT_NEAR(o->volume, exact, 0.005 * exact);
    EXPECT_LE(std::abs(o->volume - exact), o->bound) << "the exact value lies inside the bound";
    EXPECT_NEAR(o->depth, d, 0.01);
  }
}

TEST(ExactOverlaps, TouchingIsNotOverlapping) {
  const double r = 5;
  // Parallel vertical rods whose axes are 2r apart: the surfaces touch along a line.
  const auto touch = exactOverlaps(
      {sampled("a", rodAt(Vec3(20.1, 30.2, 0), 2, r, 40)), sampled("b", rodAt(Vec3(30.1, 30.2, 0), 2, r, 40))});
  EXPECT_TRUE(touch.empty());
  // A rod standing on the block's top (coincident faces): no shared volume.
  const auto standing = exactOverlaps({sampled("block", boxAt(Vec3(0, 0, 0), Vec3(60, 60, 20))),
                                       sampled("rod", rodAt(Vec3(30.3, 30.1, 20), 2, r, 30))});
  EXPECT_TRUE(standing.empty());
  // 0.05 closer: a lens 0.05 wide, far thinner than a voxel.
  const auto over = exactOverlaps(
      {sampled("a", rodAt(Vec3(20.1, 30.2, 0), 2, r, 40)), sampled("b", rodAt(Vec3(30.05, 30.2, 0), 2, r, 40))});
  ASSERT_EQ(over.size(), 1u);
  // Lens of two circles of radius r at distance D, times the height.
  const double D = 9.95;
  const double lens = 2 * r * r * std::acos(D / (2 * r)) - 0.5 * D * std::sqrt(4 * r * r - D * D);
  EXPECT_LE(std::abs(over[0].volume - 40 * lens), over[0].bound);
  // Resolved at h / 16 across a lens 0.1 h wide: coarse, but inside its bound.
  EXPECT_NEAR(over[0].volume, 40 * lens, 0.15 * 40 * lens);
}

TEST(ExactOverlaps, SteinmetzSolids) {
  const double r = 5, L = 30;
  const auto two = exactOverlaps(
      {sampled("x", rodAt(Vec3(-L / 2, 0.1, 0.2), 0, r, L)), sampled("y", rodAt(Vec3(0.1, -L / 2, 0.2), 1, r, L))});
  ASSERT_EQ(two.size(), 1u);
  const double v2 = 16.0 / 3.0 * r * r * r;
  EXPECT_NEAR(two[0].volume, v2, 0.001 * v2);
  EXPECT_LE(std::abs(two[0].volume - v2), two[0].bound);
  // Three perpendicular cylinders: every pair is a two-cylinder Steinmetz solid.
  const auto three = exactOverlaps({sampled("x", rodAt(Vec3(-L / 2, 0.1, 0.2), 0, r, L)),
                                    sampled("y", rodAt(Vec3(0.1, -L / 2, 0.2), 1, r, L)),
                                    sampled("z", rodAt(Vec3(0.1, 0.1, -L / 2 + 0.2), 2, r, L))});
  ASSERT_EQ(three.size(), 3u);
  for (const auto& o : three)
    EXPECT_NEAR(o.volume, v2, 0.001 * v2) << o.a << "," << o.b;
}

namespace {
struct RodSpec {
  Vec3 start;
  int axis;
  double len;
};
/// Closed form: do two axis-aligned rods of radius r (or the block) share volume?
bool rodsOverlap(const RodSpec& p, const RodSpec& q, double r) {
  const auto range = [&](const RodSpec& s, int k) {
    return s.axis == k ? std::make_pair(s.start[k], s.start[k] + s.len)
                       : std::make_pair(s.start[k] - r, s.start[k] + r);
  };
  for (int k = 0; k < 3; ++k) {
    const auto a = range(p, k), b = range(q, k);
    if (a.first >= b.second || b.first >= a.second)
      return false;
  }
  if (p.axis == q.axis) { // parallel: the sections' discs must overlap
    const int u = (p.axis + 1) % 3, v = (p.axis + 2) % 3;
    return std::hypot(p.start[u] - q.start[u], p.start[v] - q.start[v]) < 2 * r;
  }
  // Perpendicular: along the third axis the two axes must be closer than 2r.
  const int w = 3 - p.axis - q.axis;
  return std::abs(p.start[w] - q.start[w]) < 2 * r;
}
bool rodInBlock(const RodSpec& p, double r, const Vec3& lo, const Vec3& hi) {
  for (int k = 0; k < 3; ++k) {
    const double a = p.axis == k ? p.start[k] : p.start[k] - r;
    const double b = p.axis == k ? p.start[k] + p.len : p.start[k] + r;
    if (a >= hi[k] || b <= lo[k])
      return false;
  }
  return true; // a box and a rod whose boxes overlap share volume (the rod's box is its hull along its axis only)
}
} // namespace

TEST(ExactOverlaps, RandomRodPairsMatchClosedForm) {
  const double r = 2;
  std::mt19937 rng(20261215);
  std::uniform_real_distribution<double> U(0, 1);
  std::vector<RodSpec> rods;
  std::vector<FeatureInput> in;
  const Vec3 lo(0, 0, 0), hi(40, 40, 6);
  in.push_back(sampled("block", boxAt(lo, hi - lo)));
  for (int k = 0; k < 24; ++k) {
    RodSpec s{Vec3(40 * U(rng), 40 * U(rng), -4 + 16 * U(rng)), static_cast<int>(3 * U(rng)) % 3, 8 + 12 * U(rng)};
    s.start[s.axis] -= s.len / 2;
    rods.push_back(s);
    in.push_back(sampled("rod" + std::to_string(k), rodAt(s.start, s.axis, r, s.len)));
  }
  std::set<std::pair<int, int>> want, got;
  for (std::size_t a = 0; a < rods.size(); ++a) {
    // A rod meets the block when its section reaches into it: check the
    // section's disc against the block across the axis.
    const RodSpec& s = rods[a];
    bool meets = rodInBlock(s, r, lo, hi);
    if (meets) {
      const int u = (s.axis + 1) % 3, v = (s.axis + 2) % 3;
      const double du = std::max({lo[u] - s.start[u], 0.0, s.start[u] - hi[u]});
      const double dv = std::max({lo[v] - s.start[v], 0.0, s.start[v] - hi[v]});
      meets = std::hypot(du, dv) < r;
    }
    if (meets)
      want.insert({0, static_cast<int>(a) + 1});
    for (std::size_t b = a + 1; b < rods.size(); ++b)
      if (rodsOverlap(rods[a], rods[b], r))
        want.insert({static_cast<int>(a) + 1, static_cast<int>(b) + 1});
  }
  // Where a rod's whole section lies inside the block, the shared volume is
  // closed form too: π r² times the length of its axis inside the block.
  int closedForm = 0;
  for (const auto& o : exactOverlaps(in)) {
    got.insert({o.a, o.b});
    if (o.a != 0)
      continue;
    const RodSpec& s = rods[static_cast<std::size_t>(o.b - 1)];
    const int u = (s.axis + 1) % 3, v = (s.axis + 2) % 3;
    if (s.start[u] - r < lo[u] || s.start[u] + r > hi[u] || s.start[v] - r < lo[v] || s.start[v] + r > hi[v])
      continue;
    const double len = std::min(s.start[s.axis] + s.len, hi[s.axis]) - std::max(s.start[s.axis], lo[s.axis]);
    const double exact = kPi * r * r * len;
    EXPECT_NEAR(o.volume, exact, 2e-4 * exact) << "rod " << o.b - 1;
    EXPECT_LE(std::abs(o.volume - exact), o.bound) << "rod " << o.b - 1;
    ++closedForm;
  }
  EXPECT_EQ(got, want);
  EXPECT_GT(want.size(), 10u);
  EXPECT_GT(closedForm, 2) << "the seed must give rods wholly inside the block's section";
}

TEST(ExactOverlaps, ThreadCountAndIncrementalUpdate) {
  std::vector<FeatureInput> in{sampled("block", boxAt(Vec3(0, 0, 0), Vec3(40, 40, 10)))};
  for (int k = 0; k < 8; ++k)
    in.push_back(sampled("r" + std::to_string(k), rodAt(Vec3(3.1 + 4.3 * k, -2, 8.7 - 0.9 * k), 1, 3, 44)));
  std::vector<ExactOverlap> ref;
  for (int threads : {1, 2, 8}) {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    const auto ov = exactOverlaps(in);
    if (ref.empty()) {
      ref = ov;
      continue;
    }
    ASSERT_EQ(ov.size(), ref.size());
    for (std::size_t i = 0; i < ov.size(); ++i) {
      EXPECT_EQ(ov[i].a, ref[i].a);
      EXPECT_EQ(ov[i].b, ref[i].b);
      EXPECT_EQ(ov[i].volume, ref[i].volume);
      EXPECT_EQ(ov[i].bound, ref[i].bound);
    }
  }
  // Move one rod away from the others and deeper into the block.
  in[3] = sampled("r2", rodAt(Vec3(25.2, -2, 2.5), 0, 3, 10));
  const auto upd = updatedOverlaps(ref, in, {3});
  const auto full = exactOverlaps(in);
  ASSERT_EQ(upd.size(), full.size());
  for (std::size_t i = 0; i < upd.size(); ++i) {
    EXPECT_EQ(upd[i].a, full[i].a);
    EXPECT_EQ(upd[i].b, full[i].b);
    EXPECT_EQ(upd[i].volume, full[i].volume);
  }
}

// Parallel horizontal rods whose axes are D apart, offset in y and z: their
// common part is a circular lens (2r² acos(D/2r) − (D/2)√(4r² − D²)) along
// the length they share; the z rays see it only one or two columns wide.
TEST(ExactOverlaps, ParallelRodsShareALens) {
  const double r = 5;
  for (const auto& [dy, dz] : {std::pair{9.01, 1.43}, std::pair{3.47, 6.2}, std::pair{9.8, 0.3}}) {
    SCOPED_TRACE("dy = " + std::to_string(dy) + ", dz = " + std::to_string(dz));
    const auto ov = exactOverlaps({sampled("a", rodAt(Vec3(41.8, 152.07, 40.83), 0, r, 98.5)),
                                   sampled("b", rodAt(Vec3(24.6, 152.07 + dy, 40.83 - dz), 0, r, 86.1))});
    ASSERT_EQ(ov.size(), 1u);
    const double D = std::hypot(dy, dz), shared = 24.6 + 86.1 - 41.8;
    const double exact = shared * (2 * r * r * std::acos(D / (2 * r)) - 0.5 * D * std::sqrt(4 * r * r - D * D));
    EXPECT_NEAR(ov[0].volume, exact, std::max(0.005 * exact, 0.02));
    EXPECT_LE(std::abs(ov[0].volume - exact), ov[0].bound) << "the exact value lies inside the bound";
  }
}

// Boxes on a coarse grid, so that faces coincide everywhere (flush tops,
// shared walls, boxes standing on boxes, one inside another touching its
// faces): the shared volume is the product of the overlaps of the ranges,
// and pairs that only touch are not listed. Fixed seed.
TEST(ExactOverlaps, BoxesWithCoincidentFacesMatchTheProductOfRanges) {
  std::mt19937 rng(17);
  std::uniform_int_distribution<int> corner(0, 12), size(1, 8);
  std::vector<std::pair<Vec3, Vec3>> boxes;
  std::vector<FeatureInput> in;
  for (int k = 0; k < 40; ++k) {
    const Vec3 lo(2.0 * corner(rng), 2.0 * corner(rng), 2.0 * corner(rng));
    const Vec3 size3(2.0 * size(rng), 2.0 * size(rng), 2.0 * size(rng));
    boxes.emplace_back(lo, lo + size3);
    in.push_back(sampled("b" + std::to_string(k), boxAt(lo, size3)));
  }
  const auto ov = exactOverlaps(in);
  std::size_t expected = 0;
  for (std::size_t a = 0; a < boxes.size(); ++a)
    for (std::size_t b = a + 1; b < boxes.size(); ++b) {
      double v = 1;
      for (int k = 0; k < 3; ++k)
        v *= std::max(0.0, std::min(boxes[a].second[k], boxes[b].second[k]) -
                               std::max(boxes[a].first[k], boxes[b].first[k]));
      const ExactOverlap* o = findPair(ov, static_cast<int>(a), static_cast<int>(b));
      SCOPED_TRACE("boxes " + std::to_string(a) + ", " + std::to_string(b));
      if (v == 0) {
        EXPECT_EQ(o, nullptr) << "touching is not overlapping";
        continue;
      }
      ++expected;
      ASSERT_NE(o, nullptr);
      EXPECT_NEAR(o->volume, v, 1e-9 * v);
    }
  EXPECT_EQ(ov.size(), expected);
}

// Sessions sample at h / 20 and the exact tier refines each pair's meshes
// where the two can meet (to kExactTierTolerance·h at the finest, as far
// as the pair's bound needs). The answers against closed forms, nested
// solids no ray sees, thread counts, and the same pairs as sampling every
// feature at the finest tolerance.
namespace {
FeatureInput sampledCoarse(const std::string& id, const nurbs::Brep& b) {
  implicit::SamplingOptions o;
  o.voxelSize = kH; // tessellationTolerance 0: h / 20, the sessions' sampling
  return {id, true, implicit::sampleBrep(b, o, id)};
}
/// A cylinder of radius r from `start` along the unit direction `dir` over length L.
nurbs::Brep rodAlong(const Vec3& start, const Vec3& dir, double r, double L) {
  return nurbs::extrude(nurbs::makeCircle(start, dir, r), dir, L, 0, 1e-9);
}
void expectSameAnswer(const std::vector<ExactOverlap>& coarse, const std::vector<ExactOverlap>& fine) {
  ASSERT_EQ(coarse.size(), fine.size());
  for (std::size_t i = 0; i < coarse.size(); ++i) {
    EXPECT_EQ(coarse[i].a, fine[i].a);
    EXPECT_EQ(coarse[i].b, fine[i].b);
    EXPECT_LE(std::abs(coarse[i].volume - fine[i].volume), coarse[i].bound + fine[i].bound)
        << coarse[i].a << "," << coarse[i].b;
  }
}
} // namespace

TEST(ExactOverlaps, CoarselySampledFeaturesAreRefinedWhereTheyMeet) {
  const double r = 5, h3 = kH * kH * kH;
  // A rod lying d deep in a block: the circular segment, inside the bound.
  for (double d : {0.1, 0.3, 2.0}) {
    SCOPED_TRACE("d = " + std::to_string(d));
    const nurbs::Brep block = boxAt(Vec3(0, 0, 0), Vec3(200, 200, 20));
    const nurbs::Brep rod = rodAt(Vec3(50.3, 73.7, 20 + r - d), 0, r, 100);
    const auto ov = exactOverlaps({sampledCoarse("block", block), sampledCoarse("rod", rod)});
    ASSERT_EQ(ov.size(), 1u);
    const double exact = 100 * (r * r * std::acos((r - d) / r) - (r - d) * std::sqrt(2 * r * d - d * d));
    EXPECT_LE(std::abs(ov[0].volume - exact), ov[0].bound) << "the exact value lies inside the bound";
    // The curvature correction: the flat triangles' volume alone is off by
    // about half the bound (up to 1 %).
    EXPECT_NEAR(ov[0].volume, exact, 1e-4 * exact);
    expectSameAnswer(ov, exactOverlaps({sampled("block", block), sampled("rod", rod)}));
  }
  // Cylinders crossing at 60°: 16 r³ / (3 sin 60°), the bound no wider
  // than 1 % of the volume, and at the refinement's target; the volume,
  // corrected for the curvature over each triangle, far closer.
  {
    const Vec3 d1(1, 0, 0), d2(0.5, std::sqrt(3.0) / 2, 0);
    const auto ov = exactOverlaps({sampledCoarse("a", rodAlong(Vec3(0.13, 0.07, 0.21) - 20 * d1, d1, r, 40)),
                                   sampledCoarse("b", rodAlong(Vec3(0.13, 0.07, 0.21) - 20 * d2, d2, r, 40))});
    ASSERT_EQ(ov.size(), 1u);
    const double exact = 16 * r * r * r / (3 * std::sin(kPi / 3));
    EXPECT_LE(std::abs(ov[0].volume - exact), ov[0].bound);
    EXPECT_LE(ov[0].bound, std::max(1e-2 * exact, 0.08 * h3));
    EXPECT_NEAR(ov[0].volume, exact, 1e-6 * exact);
    const auto fine = exactOverlaps({sampled("a", rodAlong(Vec3(0.13, 0.07, 0.21) - 20 * d1, d1, r, 40)),
                                     sampled("b", rodAlong(Vec3(0.13, 0.07, 0.21) - 20 * d2, d2, r, 40))});
    ASSERT_EQ(fine.size(), 1u);
    // The target max(10⁻² · volume, 0.08 h³), or about what the finest sampling reaches when that is wider.
    EXPECT_LE(ov[0].bound, std::max(1e-2 * ov[0].volume * 1.0001, fine[0].bound * 1.25));
    EXPECT_NEAR(fine[0].volume, exact, 1e-6 * exact);
  }
  // Touching rods share nothing; 0.05 closer they share a lens no voxel
  // centre lies in, found by the refined meshes' crossing.
  EXPECT_TRUE(exactOverlaps({sampledCoarse("a", rodAt(Vec3(20.1, 30.2, 0), 2, r, 40)),
                             sampledCoarse("b", rodAt(Vec3(30.1, 30.2, 0), 2, r, 40))})
                  .empty());
  {
    const auto ov = exactOverlaps({sampledCoarse("a", rodAt(Vec3(20.1, 30.2, 0), 2, r, 40)),
                                   sampledCoarse("b", rodAt(Vec3(30.05, 30.2, 0), 2, r, 40))});
    ASSERT_EQ(ov.size(), 1u);
    const double D = 9.95, lens = 2 * r * r * std::acos(D / (2 * r)) - 0.5 * D * std::sqrt(4 * r * r - D * D);
    EXPECT_LE(std::abs(ov[0].volume - 40 * lens), ov[0].bound);
  }
  // A ball of radius 0.3 inside a block, centred on a voxel corner (no
  // voxel centre is inside it, no ray through the centres meets it):
  // nested, 4/3 π r³.
  {
    const nurbs::Brep ball =
        nurbs::makeSphere(0.3, 1e-9).transformed(Eigen::Affine3d(Eigen::Translation3d(Vec3(10, 10, 10))));
    const auto ov =
        exactOverlaps({sampledCoarse("block", boxAt(Vec3(0, 0, 0), Vec3(20, 20, 20))), sampledCoarse("ball", ball)});
    ASSERT_EQ(ov.size(), 1u);
    const double exact = 4.0 / 3.0 * kPi * 0.027;
    EXPECT_LE(std::abs(ov[0].volume - exact), ov[0].bound);
    EXPECT_NEAR(ov[0].volume, exact, 1e-5 * exact);
  }
}

// Equal cylinders crossing at an angle θ along directions off every axis
// (long enough that no cap meets the other): 16 r³ / (3 sin θ). Their side
// strips are long diagonal slivers, looked at only where they reach the
// other's oriented box; a small angle makes a long, thin crossing.
TEST(ExactOverlaps, ObliqueSteinmetzSolidsMatchTheClosedForm) {
  const double r = 3;
  const Eigen::Matrix3d turn =
      (Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()) * Eigen::AngleAxisd(0.3, Vec3(0, 1, 0))).toRotationMatrix();
  const Vec3 centre(20.13, 18.07, 9.21);
  for (const double degrees : {20.0, 45.0, 80.0}) {
    SCOPED_TRACE("angle " + std::to_string(degrees));
    const double theta = degrees * kPi / 180;
    const Vec3 d1 = turn * Vec3(1, 0, 0), d2 = turn * Vec3(std::cos(theta), std::sin(theta), 0);
    const double L = 2 * (r / std::sin(theta / 2) + 2 * r);
    const auto ov = exactOverlaps({sampledCoarse("a", rodAlong(centre - 0.5 * L * d1, d1, r, L)),
                                   sampledCoarse("b", rodAlong(centre - 0.5 * L * d2, d2, r, L))});
    ASSERT_EQ(ov.size(), 1u);
    const double exact = 16 * r * r * r / (3 * std::sin(theta));
    EXPECT_LE(std::abs(ov[0].volume - exact), ov[0].bound) << "the exact value lies inside the bound";
    EXPECT_LE(ov[0].bound, 1e-2 * exact * 1.0001);
    EXPECT_NEAR(ov[0].volume, exact, 1e-4 * exact);
  }
}

// Oblique rods of mixed radii at random (fixed seed): the same pairs as
// sampling every feature at the finest tolerance, volumes within the two
// bounds, and the same answer at every thread count and after an edit.
TEST(ExactOverlaps, CoarselySampledObliqueRodsMatchTheFinestSampling) {
  std::mt19937 rng(26);
  std::uniform_real_distribution<double> U(0, 1);
  std::vector<nurbs::Brep> breps{boxAt(Vec3(0, 0, 0), Vec3(60, 60, 10))};
  for (int k = 0; k < 14; ++k) {
    Vec3 d(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5);
    d.normalize();
    const double radius = std::vector<double>{1.5, 2, 3, 5}[static_cast<std::size_t>(k % 4)];
    breps.push_back(rodAlong(Vec3(60 * U(rng), 60 * U(rng), 15 * U(rng) - 3) - 15 * d, d, radius, 30));
  }
  std::vector<FeatureInput> coarse, fine;
  for (std::size_t k = 0; k < breps.size(); ++k) {
    coarse.push_back(sampledCoarse("f" + std::to_string(k), breps[k]));
    fine.push_back(sampled("f" + std::to_string(k), breps[k]));
  }
  const auto ref = exactOverlaps(coarse);
  EXPECT_GE(ref.size(), 10u) << "the scene has overlaps to compare";
  expectSameAnswer(ref, exactOverlaps(fine));
  for (int threads : {1, 2}) {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    const auto ov = exactOverlaps(coarse);
    ASSERT_EQ(ov.size(), ref.size());
    for (std::size_t i = 0; i < ov.size(); ++i) {
      EXPECT_EQ(ov[i].volume, ref[i].volume);
      EXPECT_EQ(ov[i].bound, ref[i].bound);
    }
  }
  coarse[5] = sampledCoarse("f5", rodAlong(Vec3(30, 30, 5), Vec3(0, 0.6, 0.8), 2, 20));
  const auto upd = updatedOverlaps(ref, coarse, {5});
  const auto full = exactOverlaps(coarse);
  ASSERT_EQ(upd.size(), full.size());
  for (std::size_t i = 0; i < upd.size(); ++i) {
    EXPECT_EQ(upd[i].a, full[i].a);
    EXPECT_EQ(upd[i].b, full[i].b);
    EXPECT_EQ(upd[i].volume, full[i].volume);
  }
}
