// Clearance and contact (cells::gapAnalysis) against closed forms — posts
// on a block, parallel and crossing rods, a rod above a block, stacked
// blocks — and against Open CASCADE's BRepExtrema_DistShapeShape on
// freeform, revolved, swept and oblique features at random rotations, read
// back from semform's own STEP.

#include "semform/cells/clearance.h"
#include "semform/cells/sampling.h"
#include "semform/io/step.h"
#include "semform/kernel/feature_model.h"
#include "test_solids.h"
#include "test_util.h"

#include <BRepExtrema_DistShapeShape.hxx>
#include <IFSelect_ReturnStatus.hxx>
#include <STEPControl_Reader.hxx>
#include <TopoDS_Shape.hxx>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <random>
#include <tbb/global_control.h>
#include <unistd.h>

using namespace semform;
using namespace semform::cells;
using semform::test::boxAt;
using semform::test::kPi;
using semform::test::rodAt;

namespace {

constexpr double kH = 0.5;

/// Sampled as the sessions sample (h / 20: the analysis refines where it needs).
FeatureInput sampled(const std::string& id, const nurbs::Brep& b) {
  implicit::SamplingOptions o;
  o.voxelSize = kH;
  return {id, true, implicit::sampleBrep(b, o, id)};
}
GapReport gaps(const std::vector<FeatureInput>& in, double gap) {
  GapOptions o;
  o.gap = gap;
  return gapAnalysis(in, exactOverlaps(in), o);
}
const Clearance* clearance(const GapReport& r, int a, int b) {
  for (const auto& c : r.clearances)
    if (c.a == a && c.b == b)
      return &c;
  return nullptr;
}
const Contact* contact(const GapReport& r, int a, int b) {
  for (const auto& c : r.contacts)
    if (c.a == a && c.b == b)
      return &c;
  return nullptr;
}
/// The exact distance lies in [distance − bound, distance], the points are
/// that far apart, and the value is within `rel` of the truth.
void expectDistance(const Clearance* c, double exact, double rel = 1e-6) {
  ASSERT_NE(c, nullptr);
  EXPECT_TRUE(test::nearRel(c->distance, exact, rel));
  EXPECT_GE(c->distance, exact - 1e-9 * (1 + exact)) << "distance is that of two surface points";
  EXPECT_LE(c->distance - c->bound, exact + 1e-12) << "the bound holds";
  EXPECT_LE(c->bound, 0.03 * exact + 1e-6) << "the meshes certify to about 2 % of the distance";
  EXPECT_NEAR((c->pointA - c->pointB).norm(), c->distance, 1e-12);
}

} // namespace

TEST(Gap, PostsOnABlockTouchItAndClearEachOther) {
  const double r = 5;
  for (double D : {10.4, 10.05, 10.9}) {
    SCOPED_TRACE("axes " + std::to_string(D) + " apart");
    const nurbs::Brep base = boxAt(Vec3(0, 0, 0), Vec3(100, 100, 10));
    const nurbs::Brep posts[2] = {rodAt(Vec3(30.3, 30.1, 10), 2, r, 20), rodAt(Vec3(30.3 + D, 30.1, 10), 2, r, 20)};
    const auto in = std::vector<FeatureInput>{sampled("base", base), sampled("p1", posts[0]), sampled("p2", posts[1])};
    const GapReport g = gaps(in, 1.0);
    expectDistance(clearance(g, 1, 2), D - 2 * r);
    for (int p : {1, 2}) {
      const Contact* c = contact(g, 0, p);
      ASSERT_NE(c, nullptr) << "a post standing on the block touches it";
      EXPECT_LE(std::abs(c->area - kPi * r * r), c->areaBound) << c->area << " ± " << c->areaBound;
      EXPECT_LE(c->areaBound, 1e-3 * kPi * r * r);
      ASSERT_EQ(c->facesA.size(), 1u);
      ASSERT_EQ(c->facesB.size(), 1u);
      EXPECT_EQ(base.faces()[static_cast<std::size_t>(c->facesA[0])].role, "end");
      EXPECT_EQ(posts[p - 1].faces()[static_cast<std::size_t>(c->facesB[0])].role, "start");
    }
    EXPECT_EQ(g.contacts.size(), 2u);
    EXPECT_EQ(g.clearances.size(), 1u);
  }
}

TEST(Gap, StackedBlocksTouchOverTheirCommonRectangle) {
  // 40 x 30 on 100 x 100, hanging over one edge by 12.5: the common rectangle is 27.5 x 30.
  const auto in = std::vector<FeatureInput>{sampled("base", boxAt(Vec3(0, 0, 0), Vec3(100, 100, 10))),
                                            sampled("top", boxAt(Vec3(72.5, 20.25, 10), Vec3(40, 30, 5)))};
  const GapReport g = gaps(in, 0.5);
  ASSERT_EQ(g.contacts.size(), 1u);
  EXPECT_NEAR(g.contacts[0].area, 27.5 * 30, 1e-9);
  EXPECT_TRUE(g.clearances.empty());
}

TEST(Gap, RodsAndBlocksAtKnownDistances) {
  const double r = 3;
  // A rod along x whose lowest line is g above the block's top; a rod along
  // y crossing above it (skew, perpendicular axes); a parallel rod beside
  // it, which y crosses above too.
  const double g = 0.37, s = 0.61, p = 0.23;
  const auto in = std::vector<FeatureInput>{sampled("base", boxAt(Vec3(0, 0, 0), Vec3(100, 100, 20))),
                                            sampled("x", rodAt(Vec3(10.2, 50.1, 20 + g + r), 0, r, 60)),
                                            sampled("y", rodAt(Vec3(40.3, 20.7, 20 + g + 3 * r + s), 1, r, 60)),
                                            sampled("x2", rodAt(Vec3(15.1, 50.1 + 2 * r + p, 20 + g + r), 0, r, 50))};
  const GapReport rep = gaps(in, 1.0);
  expectDistance(clearance(rep, 0, 1), g);
  expectDistance(clearance(rep, 0, 3), g);
  expectDistance(clearance(rep, 1, 2), s);
  expectDistance(clearance(rep, 1, 3), p);
  expectDistance(clearance(rep, 2, 3), s); // y crosses above x2 too
  EXPECT_EQ(clearance(rep, 0, 2), nullptr) << "y is 2r + s + g above the block: beyond the gap";
  ASSERT_EQ(rep.clearances.size(), 5u);
  for (std::size_t k = 1; k < rep.clearances.size(); ++k)
    EXPECT_LE(rep.clearances[k - 1].distance, rep.clearances[k].distance) << "closest first";
  EXPECT_TRUE(rep.contacts.empty());
}

TEST(Gap, OverlappingPairsAreLeftToTheOverlapsAndTheGapMustBePositive) {
  const auto in = std::vector<FeatureInput>{sampled("base", boxAt(Vec3(0, 0, 0), Vec3(60, 60, 20))),
                                            sampled("rod", rodAt(Vec3(5.1, 30.2, 18), 0, 4, 40))};
  const GapReport g = gaps(in, 2.0);
  EXPECT_TRUE(g.contacts.empty());
  EXPECT_TRUE(g.clearances.empty());
  for (double bad : {0.0, -1.0, std::nan("")}) {
    GapOptions o;
    o.gap = bad;
    EXPECT_TRUE(test::throwsInputError([&] { gapAnalysis(in, {}, o); }, "gap", "positive"));
  }
}

TEST(Gap, TheSameForAnyThreadCount) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(0, 1);
  std::vector<FeatureInput> in{sampled("base", boxAt(Vec3(0, 0, 0), Vec3(80, 80, 10)))};
  for (int k = 0; k < 24; ++k)
    in.push_back(sampled("r" + std::to_string(k),
                         rodAt(Vec3(80 * U(rng), 80 * U(rng), 10 + 12 * U(rng)), k % 2, 1 + 2 * U(rng), 20)));
  const auto run = [&](int threads) {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    return gaps(in, 1.5);
  };
  const GapReport one = run(1), two = run(2);
  ASSERT_EQ(one.clearances.size(), two.clearances.size());
  ASSERT_FALSE(one.clearances.empty());
  for (std::size_t k = 0; k < one.clearances.size(); ++k) {
    EXPECT_EQ(one.clearances[k].a, two.clearances[k].a);
    EXPECT_EQ(one.clearances[k].b, two.clearances[k].b);
    EXPECT_EQ(one.clearances[k].distance, two.clearances[k].distance);
    EXPECT_EQ(one.clearances[k].bound, two.clearances[k].bound);
  }
  ASSERT_EQ(one.contacts.size(), two.contacts.size());
  for (std::size_t k = 0; k < one.contacts.size(); ++k)
    EXPECT_EQ(one.contacts[k].area, two.contacts[k].area);
}

namespace {

/// The solid semform writes to STEP for `brep`, read back by OCCT.
TopoDS_Shape throughStep(const nurbs::Brep& brep, const std::string& name) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("semform_gap_" + std::to_string(::getpid()) + "_" + name + ".step"))
          .string();
  io::writeStep(path, {{name, &brep}}, "mm");
  STEPControl_Reader reader;
  EXPECT_EQ(reader.ReadFile(path.c_str()), IFSelect_RetDone);
  reader.TransferRoots();
  TopoDS_Shape s = reader.OneShape();
  std::filesystem::remove(path);
  return s;
}

} // namespace

// Freeform bosses, revolved knobs, swept ribs and oblique cylinders at
// random rotations near a block and each other: every clearance semform
// lists is OCCT's distance between the same exact solids within 1e-6 of it,
// and every pair OCCT finds clearly inside the gap (and not touching) is listed.
TEST(Gap, AgreesWithOpenCascadeOnFreeformFeatures) {
  using nlohmann::json;
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> U(0, 1);
  json feats = json::array();
  feats.push_back({{"id", "base"},
                   {"class", "Block"},
                   {"params", {{"length", 60}, {"width", 60}, {"height", 10}}},
                   {"placement", {{"origin", {0, 0, 0}}, {"rotation", {0, 0, 0}}}}});
  const auto rotation = [&] { return json{360 * U(rng), 180 * U(rng), 360 * U(rng)}; };
  for (int k = 0; k < 12; ++k) {
    const json origin = {8 + 44 * U(rng), 8 + 44 * U(rng), 16 + 20 * U(rng)};
    json f = {{"id", "f" + std::to_string(k)}, {"placement", {{"origin", origin}, {"rotation", rotation()}}}};
    switch (k % 4) {
    case 0:
      f["class"] = "FreeformBoss";
      f["params"] = {
          {"length", 10 + 8 * U(rng)}, {"width", 8 + 6 * U(rng)}, {"height", 3 + 2 * U(rng)}, {"bulge", 3 * U(rng)}};
      break;
    case 1:
      f["class"] = "RevolvedBoss";
      f["params"] = {{"radius", 3 + 3 * U(rng)}, {"top_radius", 2}, {"height", 6 + 6 * U(rng)}, {"waist", 0.5}};
      break;
    case 2:
      f["class"] = "SweptRib";
      f["params"] = {{"radius", 1 + U(rng)}, {"span", 14 + 8 * U(rng)}, {"rise", 3 * U(rng)}};
      break;
    default: f["class"] = "CylindricalBoss"; f["params"] = {{"radius", 1.5 + 2 * U(rng)}, {"height", 12 + 10 * U(rng)}};
    }
    feats.push_back(f);
  }
  const json doc = {{"semform", 1},
                    {"units", "mm"},
                    {"include", {std::string(SEMFORM_SOURCE_DIR) + "/examples/classes/standard.json"}},
                    {"sampling", {{"voxel_size", kH}}},
                    {"features", feats}};
  const FeatureModel m(parseModel(doc.dump(), "gap_freeform.json"));
  implicit::SamplingOptions so;
  so.voxelSize = kH;
  const std::vector<FeatureInput> in = sampleFeatures(m, so);
  const double gap = 4;
  const auto overlaps = exactOverlaps(in);
  GapOptions go;
  go.gap = gap;
  const GapReport rep = gapAnalysis(in, overlaps, go);
  std::vector<TopoDS_Shape> solids;
  for (const auto& f : m.features())
    solids.push_back(throughStep(f.brep, f.id));
  std::set<std::pair<int, int>> listed, overlapping;
  for (const auto& o : overlaps)
    overlapping.insert({o.a, o.b});
  for (const auto& c : rep.contacts)
    listed.insert({c.a, c.b});
  int compared = 0;
  double worst = 0;
  for (const auto& c : rep.clearances) {
    listed.insert({c.a, c.b});
    BRepExtrema_DistShapeShape occt(solids[static_cast<std::size_t>(c.a)], solids[static_cast<std::size_t>(c.b)]);
    ASSERT_TRUE(occt.IsDone());
    SCOPED_TRACE(m.features()[static_cast<std::size_t>(c.a)].id + " & " +
                 m.features()[static_cast<std::size_t>(c.b)].id);
    EXPECT_TRUE(test::nearRel(c.distance, occt.Value(), 1e-6)) << "bound " << c.bound;
    EXPECT_LE(c.distance - c.bound, occt.Value() + 1e-7);
    worst = std::max(worst, std::abs(c.distance - occt.Value()) / occt.Value());
    ++compared;
  }
  std::printf("%d clearances compared with OCCT, worst relative difference %.2g; %zu contacts\n", compared, worst,
              rep.contacts.size());
  EXPECT_GE(compared, 4) << "the scene holds clearances of several kinds";
  std::vector<nurbs::Box3> boxes; // control nets' boxes: they hold the solids
  for (const auto& f : m.features()) {
    nurbs::Box3 box;
    for (const auto& face : f.brep.faces()) {
      const nurbs::Box3 c = face.surface.controlBounds();
      box.extend(c.lo);
      box.extend(c.hi);
    }
    boxes.push_back(box);
  }
  for (std::size_t a = 0; a < solids.size(); ++a)
    for (std::size_t b = a + 1; b < solids.size(); ++b) {
      const std::pair<int, int> key{static_cast<int>(a), static_cast<int>(b)};
      if (overlapping.count(key) || !boxes[a].meets(boxes[b], gap))
        continue;
      BRepExtrema_DistShapeShape occt(solids[a], solids[b]);
      if (occt.IsDone() && occt.Value() > 1e-6 && occt.Value() < gap * (1 - 1e-6)) {
        EXPECT_TRUE(listed.count(key)) << m.features()[a].id << " & " << m.features()[b].id << " are " << occt.Value()
                                       << " apart";
      }
    }
}

namespace {
/// An example model solved and sampled as the sessions sample it.
struct Example {
  FeatureModel model;
  std::vector<FeatureInput> in;
};
Example example(const std::string& name) {
  const std::string path = std::string(SEMFORM_SOURCE_DIR) + "/examples/" + name;
  std::ifstream file(path);
  Example e{FeatureModel(parseModel(std::string(std::istreambuf_iterator<char>(file), {}), path)), {}};
  implicit::SamplingOptions so;
  so.voxelSize = e.model.document().sampling.voxelSize;
  e.in = sampleFeatures(e.model, so);
  return e;
}
} // namespace

// A knob whose revolved face's flat bottom (a disc of radius 20, then a C0
// crease) stands on a block, and a cap of radius 6 beside it
// (examples/revolved_knob.json): contact areas 400π and 36π within their bounds.
TEST(Gap, AFlatPartOfACurvedFaceTouchesOverItsDisc) {
  const Example e = example("revolved_knob.json");
  GapOptions go;
  go.gap = 1;
  const GapReport rep = gapAnalysis(e.in, exactOverlaps(e.in), go);
  ASSERT_EQ(rep.contacts.size(), 2u);
  for (const auto& [b, r] : {std::pair<int, double>{1, 20}, {2, 6}}) {
    const Contact* c = contact(rep, 0, b);
    ASSERT_NE(c, nullptr);
    EXPECT_LE(std::abs(c->area - kPi * r * r), c->areaBound) << c->area << " ± " << c->areaBound;
    EXPECT_LE(c->areaBound, 2e-4 * kPi * r * r);
  }
}

// A blend lies on the base's top and on the boss's curved side
// (examples/lofted_and_swept.json): each contact's area is the area of the
// blend's face lying there (its exact quadrature), within the bound.
TEST(Gap, ContactAreasOfABlendAreItsContactFaces) {
  const Example e = example("lofted_and_swept.json");
  const FeatureModel& m = e.model;
  const std::vector<FeatureInput>& in = e.in;
  GapOptions go;
  go.gap = 1;
  const GapReport rep = gapAnalysis(in, exactOverlaps(in), go);
  const auto index = [&](const std::string& id) {
    for (std::size_t i = 0; i < m.features().size(); ++i)
      if (m.features()[i].id == id)
        return static_cast<int>(i);
    return -1;
  };
  const int fillet = index("fillet");
  const nurbs::Brep& blend = m.features()[static_cast<std::size_t>(fillet)].brep;
  int checked = 0;
  for (const auto& [other, role] : {std::pair<std::string, std::string>{"base", "contact0"}, {"boss", "contact1"}}) {
    SCOPED_TRACE(other + " & fillet." + role);
    const Contact* c = contact(rep, std::min(index(other), fillet), std::max(index(other), fillet));
    ASSERT_NE(c, nullptr);
    double exact = 0;
    for (std::size_t f = 0; f < blend.faces().size(); ++f)
      if (blend.faces()[f].role == role)
        exact = blend.faceArea(f);
    ASSERT_GT(exact, 0);
    EXPECT_LE(std::abs(c->area - exact), c->areaBound) << c->area << " ± " << c->areaBound << " against " << exact;
    EXPECT_LE(c->areaBound, 1e-3 * exact);
    ++checked;
  }
  EXPECT_EQ(checked, 2);
}

// Parallel rods whose axes are 2r apart touch along a line: a contact of
// no area, naming the two sides.
TEST(Gap, TangentRodsTouchAlongALine) {
  const double r = 5;
  const nurbs::Brep a = rodAt(Vec3(20.1, 30.2, 0), 2, r, 40), b = rodAt(Vec3(30.1, 30.2, 0), 2, r, 40);
  const auto in = std::vector<FeatureInput>{sampled("a", a), sampled("b", b)};
  const GapReport g = gaps(in, 0.5);
  ASSERT_EQ(g.contacts.size(), 1u);
  EXPECT_TRUE(g.clearances.empty());
  EXPECT_LT(g.contacts[0].area, 1e-3) << "a line has no area";
  ASSERT_EQ(g.contacts[0].facesA.size(), 1u);
  EXPECT_EQ(a.faces()[static_cast<std::size_t>(g.contacts[0].facesA[0])].role, "lateral") << "the sides, not the caps";
  EXPECT_NEAR(g.contacts[0].point.y(), 30.2, 1e-6);
  EXPECT_NEAR(g.contacts[0].point.x(), 25.1, 1e-6);
}
