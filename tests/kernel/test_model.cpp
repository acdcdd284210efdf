#include "semform/kernel/feature_model.h"
#include "test_util.h"

#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <tbb/global_control.h>

using namespace semform;
using semform::test::kPi;
using semform::test::nearRel;
using semform::test::throwsInputError;

namespace {
const std::string kExamples = std::string(SEMFORM_SOURCE_DIR) + "/examples";

/// A model text around the standard library, written next to it so the include resolves.
ModelDocument parse(const std::string& featuresAndMore) {
  const std::string text = R"({"semform": 1, "include": ["classes/standard.json"], )" + featuresAndMore + "}";
  return parseModel(text, kExamples + "/test_inline.json");
}

const std::string kBase = R"({"id": "base", "class": "Block", "params": {"length": 100, "width": 60, "height": 20},
                              "placement": {"origin": [0, 0, 0], "rotation": [0, 0, 0]}})";

/// Enclosed area of a closed planar curve in the xy plane (Green's theorem, dense midpoint rule).
double greenArea(const nurbs::NurbsCurve& c) {
  double a = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double u = c.domainStart() + (c.domainEnd() - c.domainStart()) * (i + 0.5) / n;
    const auto d = c.derivatives(u, 1);
    a += 0.5 * (d[0].x() * d[1].y() - d[0].y() * d[1].x()) * (c.domainEnd() - c.domainStart()) / n;
  }
  return std::abs(a);
}
} // namespace

TEST(ModelDocument, RoundTripKeepsTheModel) {
  for (const char* name :
       {"freeform_boss.json", "bracket.json", "perforated_plate.json", "revolved_knob.json", "lofted_and_swept.json"}) {
    const ModelDocument a = readModel(kExamples + "/" + name);
    const std::string out = kExamples + "/roundtrip_test_" + name;
    writeModel(a, out);
    const ModelDocument b = readModel(out);
    std::filesystem::remove(out);
    EXPECT_EQ(modelToJson(a).dump(), modelToJson(b).dump()) << name;
    const FeatureModel ma(a), mb(b);
    ASSERT_EQ(ma.features().size(), mb.features().size());
    for (std::size_t i = 0; i < ma.features().size(); ++i)
      EXPECT_DOUBLE_EQ(ma.features()[i].brep.volume(), mb.features()[i].brep.volume())
          << name << " " << ma.features()[i].id;
  }
}

TEST(ModelDocument, ErrorsNameFilePointerAndItem) {
  struct Case {
    std::string body, pointer, text;
  };
  const std::vector<Case> cases{
      {R"("features": [)" + kBase + R"(], "featurs": [])", "#/featurs", "unknown field 'featurs'"},
      {R"("features": [{"id": "base", "class": "Blok", "placement": {}}])", "#/features/0/class",
       "unknown class 'Blok'"},
      {R"("features": [{"id": "base", "class": "Block", "params": {"lenght": 3}, "placement": {}}])",
       "#/features/0/params/lenght", "no parameter 'lenght'"},
      {R"("features": [{"id": "base", "class": "Block", "params": {"length": "big"}, "placement": {}}])",
       "#/features/0/params/length", "expected a number"},
      {R"("features": [)" + kBase + "," + kBase + "]", "#/features/1/id", "duplicate feature id 'base'"},
      {R"("classes": {"Bent": {"nature": "additive", "points": {"a": [0, 0, 0]},
          "point_constraints": [{"id": "f", "fix": "a"}], "curves": {"c": {"circle": {"center": "a", "through": "a"}}},
          "shape": {"extrude": {"profile": "c", "direction": [0, 0, 1], "distance": 1}},
          "faces": {"s": "start", "e": "end", "l": "lateral"}, "attach_face": "s",
          "validity": {"curvature": {"l": {"min": -1}}}}}, "features": [)" +
           kBase + "]",
       "#/classes/Bent/validity/curvature/l/min", "must be at least 0, got -1"},
      {R"("features": [)" + kBase + R"(, {"id": "b", "class": "BlindHole", "attach": {"to": "c.top", "at": [1, 1, 1]}},
          {"id": "c", "class": "CylindricalBoss", "attach": {"to": "base.top", "at": [1, 1, 20]}}])",
       "#/features/1/attach/to", "comes later"},
      {R"("features": [)" + kBase +
           R"(, {"id": "h", "class": "BlindHole", "attach": {"to": "base.lid", "at": [1, 1, 1]}}])",
       "#/features/1/attach/to", "has no face 'lid'"},
      {R"("features": [{"id": "h", "class": "BlindHole", "attach": {"to": "x.top", "at": [0, 0, 0]}}])", "#/features/0",
       "needs a placement"},
      {R"("features": [)" + kBase +
           R"(], "model_constraints": [{"id": "m", "relation": "base.length <= hole.radius"}])",
       "#/model_constraints/0", "unknown name 'hole.radius'"},
      {R"("sampling": {"voxel_size": -1}, "features": [])", "#/sampling/voxel_size", "expected a number > 0"},
      {R"("features": [], "units": "furlong")", "#/units", "unknown units"},
      {R"("classes": {"X": {"nature": "additive", "points": {"a": [0, 0, 0], "b": [1, 0, 0], "c": [1, 1, 0]},
          "point_constraints": [{"id": "d", "distance": ["a", "q"], "value": 1}],
          "curves": {"o": {"through": ["a", "b", "c"], "degree": 1, "closed": true}},
          "shape": {"extrude": {"profile": "o", "distance": 1}}, "faces": {"s": "start", "e": "end", "l": "lateral"}}}, "features": [])",
       "#/classes/X/point_constraints/0/distance/1", "unknown point 'q'"},
      {R"("classes": {"X": {"nature": "additive", "parameters": {"h": {"default": 1}}, "points": {"a": [0, 0, 0], "b": [1, 0, 0], "c": [1, 1, 0]},
          "curves": {"o": {"through": ["a", "b", "c"], "degree": 1, "closed": true}},
          "shape": {"extrude": {"profile": "o", "distance": "2 * hh"}}, "faces": {"s": "start", "e": "end", "l": "lateral"}}}, "features": [])",
       "#/classes/X/shape/extrude/distance", "unknown name 'hh' at position 5"},
      {R"("classes": {"X": {"nature": "additive", "points": {"a": [0, 0, 0], "b": [1, 0, 0], "c": [1, 1, 0]},
          "curves": {"o": {"through": ["a", "b", "c"], "degree": 1, "closed": true}},
          "shape": {"extrude": {"profile": "o", "distance": 1}}, "faces": {"s": "start", "e": "end"}}}, "features": [])",
       "#/classes/X/faces", "'lateral' has no class face name"},
      {R"("classes": {"X": {"nature": "additive", "points": {"a": [0, 0, 0], "b": [1, 0, 0], "c": [1, 1, 0]},
          "curves": {"o": {"through": ["a", "b", "c"], "degree": 1, "closed": true}},
          "shape": {"extrude": {"profile": "o", "distance": 1}}, "faces": {"s": "start", "e": "end", "l": "lateral", "z": "end"}}}, "features": [])",
       "#/classes/X/faces/z", "named twice"},
      {R"("classes": {"X": {"nature": "hollow"}}, "features": [])", "#/classes/X/nature",
       "'additive' or 'subtractive'"},
      {R"("classes": {"Block": {"nature": "additive"}}, "features": [])", "#/classes/Block",
       "already defined by an include"},
  };
  for (const auto& c : cases)
    EXPECT_TRUE(throwsInputError([&] { parse(c.body); }, "test_inline.json" + c.pointer, c.text)) << c.body;
  // Duplicate keys, non-finite numbers, nesting, size.
  EXPECT_TRUE(throwsInputError([] { parse(R"("features": [], "features": [])"); }, "#/features", "duplicate key"));
  EXPECT_TRUE(throwsInputError([] { parse(R"("sampling": {"voxel_size": 1e400}, "features": [])"); },
                               "#/sampling/voxel_size", "overflow"));
  JsonLimits tiny;
  tiny.maxBytes = 100;
  EXPECT_TRUE(throwsInputError([&] { readModel(kExamples + "/bracket.json", tiny); }, "bracket.json", "limit"));
}

TEST(ModelDocument, IncludesResolveRelativelyAndCyclesAreRefused) {
  const auto dir = std::filesystem::temp_directory_path() / "semform_include_test";
  std::filesystem::create_directories(dir / "lib");
  std::ofstream(dir / "lib" / "a.json") << R"({"semform": 1, "include": ["b.json"], "classes": {}})";
  std::ofstream(dir / "lib" / "b.json") << R"({"semform": 1, "include": ["a.json"], "classes": {}})";
  std::ofstream(dir / "m.json") << R"({"semform": 1, "include": ["lib/a.json"], "features": []})";
  EXPECT_TRUE(throwsInputError([&] { readModel((dir / "m.json").string()); }, "b.json#/include/0", "include cycle"));
  std::ofstream(dir / "n.json") << R"({"semform": 1, "include": ["lib/missing.json"], "features": []})";
  EXPECT_TRUE(throwsInputError([&] { readModel((dir / "n.json").string()); }, "n.json#/include/0", "cannot find"));
  std::filesystem::remove_all(dir);
}

TEST(FeatureSolving, VolumesMatchClosedForms) {
  const FeatureModel m(readModel(kExamples + "/revolved_knob.json"));
  EXPECT_TRUE(nearRel(m.find("base")->brep.volume(), 60.0 * 60 * 8, 1e-11));
  EXPECT_TRUE(nearRel(m.find("cap")->brep.volume(), kPi * 36 * 4, 1e-10));
  EXPECT_TRUE(nearRel(m.find("bore")->brep.volume(), kPi * 9 * 6, 1e-10));
  // The revolved knob: polygon profile (0,0)-(20,0)-m-(8,30)-(0,30) revolved,
  // by Pappus: V = 2π · Σ over the profile triangles of area · centroid radius.
  const auto* knob = m.find("knob");
  std::vector<Vec3> prof;
  for (const char* p : {"a", "b", "m", "t", "e"})
    for (const auto& [n, q] : knob->points)
      if (n == p)
        prof.push_back(knob->frame.inverse() * q);
  double V = 0;
  for (std::size_t i = 1; i + 1 < prof.size(); ++i) {
    const Vec3 &A = prof[0], &B = prof[i], &C = prof[i + 1];
    const double area = 0.5 * ((B - A).cross(C - A)).y();
    V += 2 * kPi * area * (A.x() + B.x() + C.x()) / 3;
  }
  EXPECT_TRUE(nearRel(knob->brep.volume(), std::abs(V), 1e-9));
  // The waist point sits 4 inside the b-t line.
  const Vec3 b = prof[1], t = prof[3], mm = prof[2];
  EXPECT_NEAR((mm - b).cross(t - b).norm() / (t - b).norm(), 4.0, 1e-8);
}

TEST(FeatureSolving, FreeformOutlineVolumeIsAreaTimesHeight) {
  const ModelDocument doc = parse(R"("features": [)" + kBase + R"(, {"id": "boss", "class": "FreeformBoss",
      "params": {"length": 44, "width": 18, "height": 7, "bulge": 5.5}, "attach": {"to": "base.top", "at": [10, 10, 20]}}])");
  const FeatureModel m(doc);
  const auto* boss = m.find("boss");
  // Rebuild the outline from the solved points and integrate its area independently.
  std::vector<Vec3> pts;
  for (const char* p : {"a", "m", "b", "c", "d"})
    for (const auto& [n, q] : boss->points)
      if (n == p)
        pts.push_back(q - Vec3(0, 0, 20));
  nurbs::InterpolationOptions o;
  o.closed = true;
  EXPECT_TRUE(nearRel(boss->brep.volume(), greenArea(nurbs::interpolate(pts, o)) * 7, 1e-7));
  // Solved dimensions hold in world space.
  std::map<std::string, Vec3> P(boss->points.begin(), boss->points.end());
  EXPECT_NEAR((P["b"] - P["a"]).norm(), 44, 1e-8);
  EXPECT_NEAR((P["c"] - P["b"]).norm(), 18, 1e-8);
  EXPECT_NEAR((P["m"] - P["a"]).norm(), (P["b"] - P["m"]).norm(), 1e-8);
  EXPECT_NEAR((P["m"] - P["a"]).cross(P["b"] - P["a"]).norm() / 44, 5.5, 1e-8);
}

TEST(FeatureSolving, AttachmentFrames) {
  const FeatureModel m(readModel(kExamples + "/freeform_boss.json"));
  const auto* boss = m.find("boss");
  std::map<std::string, Vec3> P(boss->points.begin(), boss->points.end());
  // at [40, 30, 20] on base.top, rotated 15 degrees: a there, ab along 15 degrees.
  EXPECT_LT((P["a"] - Vec3(40, 30, 20)).norm(), 1e-9);
  const Vec3 ab = (P["b"] - P["a"]).normalized();
  EXPECT_NEAR(ab.x(), std::cos(15 * kPi / 180), 1e-9);
  EXPECT_NEAR(ab.y(), std::sin(15 * kPi / 180), 1e-9);
  EXPECT_NEAR(ab.z(), 0, 1e-12);
  // The boss stands on the base (z >= 20), 10 high.
  const auto bb = boss->brep.controlBounds();
  EXPECT_NEAR(bb.lo.z(), 20, 1e-9);
  EXPECT_NEAR(bb.hi.z(), 30, 1e-9);
  // The hole goes into the boss from its top (z <= 30), its centre inside the top's outline.
  const auto* hole = m.find("hole");
  const auto hb = hole->brep.controlBounds();
  EXPECT_NEAR(hb.hi.z(), 30, 1e-9);
  EXPECT_NEAR(hb.lo.z(), 18, 1e-9);
  std::map<std::string, Vec3> H(hole->points.begin(), hole->points.end());
  EXPECT_GT(H["c"].x(), 40);
  EXPECT_LT(H["c"].x(), 75);
}

TEST(FeatureModel, OperationsAreTransactional) {
  const FeatureModel m(readModel(kExamples + "/freeform_boss.json"));
  const std::string before = modelToJson(m.document()).dump();
  // Modify re-solves dependents: a taller boss lifts the hole.
  Operation mod;
  mod.kind = Operation::Kind::Modify;
  mod.feature = "boss";
  mod.params = {{"height", 14}};
  const FeatureModel m2 = m.apply(mod);
  EXPECT_NEAR(m2.find("hole")->brep.controlBounds().hi.z(), 34, 1e-9);
  EXPECT_EQ(modelToJson(m.document()).dump(), before);
  // Removing a feature with dependents is refused and names them.
  Operation rm;
  rm.kind = Operation::Kind::Remove;
  rm.feature = "base";
  EXPECT_TRUE(throwsInputError([&] { m.apply(rm); }, "#/feature", "boss, hole depend"));
  rm.feature = "boss";
  EXPECT_TRUE(throwsInputError([&] { m.apply(rm); }, "#/feature", "hole depend"));
  EXPECT_EQ(m.dependents("base"), (std::vector<std::string>{"boss", "hole"}));
  // A removal blocked by a model constraint.
  rm.feature = "hole";
  EXPECT_TRUE(throwsInputError([&] { m.apply(rm); }, "#/feature", "model constraint(s) r"));
  Operation rc;
  rc.kind = Operation::Kind::RemoveConstraint;
  rc.constraintId = "r";
  const FeatureModel m3 = m.apply(rc).apply(rm);
  EXPECT_EQ(m3.features().size(), 2u);
  // A modify that cannot be solved leaves the model as it was.
  Operation bad;
  bad.kind = Operation::Kind::Modify;
  bad.feature = "boss";
  bad.params = {{"width", 1e-9}, {"length", 1e-9}};
  EXPECT_THROW(m.apply(bad), InputError);
  bad.params = {{"heigth", 3}};
  EXPECT_TRUE(throwsInputError([&] { m.apply(bad); }, "#/params/heigth", "no parameter"));
  EXPECT_EQ(modelToJson(m.document()).dump(), before);
  // Add with a forward reference is refused.
  Operation add;
  add.kind = Operation::Kind::Add;
  FeatureInstance f;
  f.id = "x";
  f.className = "BlindHole";
  f.attach = Attachment{"nothere", "top", Vec3(0, 0, 0), std::nullopt, 0};
  add.added = f;
  EXPECT_TRUE(throwsInputError([&] { m.apply(add); }, "#/feature/attach/to", "unknown feature 'nothere'"));
  f.attach = Attachment{"boss", "top", Vec3(50, 40, 30), std::nullopt, 0};
  add.added = f;
  EXPECT_EQ(m.apply(add).features().size(), 4u);
}

TEST(FeatureModel, DistanceConstraintsTakePrecedenceOverAttachments) {
  const FeatureModel m(readModel(kExamples + "/bracket.json"));
  const auto centre = [](const FeatureModel& mm, const std::string& id) {
    for (const auto& [n, p] : mm.find(id)->points)
      if (n == "c")
        return p;
    return Vec3(Vec3::Constant(NAN));
  };
  EXPECT_NEAR((centre(m, "hole_right") - centre(m, "hole_left")).norm(), 90, 1e-8);
  // Tighten the spacing: the later hole moves towards the earlier one, on the base's top.
  Operation rc;
  rc.kind = Operation::Kind::RemoveConstraint;
  rc.constraintId = "spacing";
  Operation ac;
  ac.kind = Operation::Kind::AddConstraint;
  ModelConstraint c;
  c.id = "spacing";
  c.kind = ModelConstraint::Kind::Distance;
  c.pointA = "hole_left.c";
  c.pointB = "hole_right.c";
  c.valueText = "7 * hole_left.radius * 2";
  ac.constraint = c;
  const FeatureModel m3 = m.apply(rc).apply(ac);
  EXPECT_NEAR((centre(m3, "hole_right") - centre(m3, "hole_left")).norm(), 70, 1e-8);
  EXPECT_NEAR(centre(m3, "hole_right").z(), 12, 1e-9);
  EXPECT_NEAR(centre(m3, "hole_right").y(), 10, 1e-8);
  // The document keeps what the user wrote.
  EXPECT_NEAR(m3.document().features[3].attach->at->x(), 105, 1e-12);
}

TEST(FeatureModel, DependencyGraphAndPrecedence) {
  const FeatureModel m(readModel(kExamples + "/bracket.json"));
  const auto g = m.dependencyGraph();
  ASSERT_EQ(g.size(), 6u);
  EXPECT_EQ(g[1], (std::vector<int>{0}));    // rib on base
  EXPECT_EQ(g[3], (std::vector<int>{0, 2})); // hole_right: base, and hole_left via the model constraints
  EXPECT_LT(m.precedence("base"), m.precedence("rib"));
  EXPECT_EQ(m.constraintsOn("hole_left"), (std::vector<std::string>{"same_holes", "spacing"}));
}

TEST(FeatureSolving, AttachFaceConformsToACurvedParent) {
  // A cylindrical boss on the curved side of a freeform boss, and a blind
  // hole into the lofted dome's side: their attach faces follow the parent
  // surface (no gap), the rest of the shape is as designed.
  const ModelDocument doc = parse(R"("sampling": {"voxel_size": 0.1}, "features": [)" + kBase + R"(,
      {"id": "boss", "class": "FreeformBoss", "params": {"length": 40, "width": 30, "height": 14, "bulge": 7},
       "attach": {"to": "base.top", "at": [20, 10, 20]}},
      {"id": "peg", "class": "CylindricalBoss", "params": {"radius": 6, "height": 5},
       "attach": {"to": "boss.side", "at": [40, 5, 27]}},
      {"id": "dome", "class": "LoftedBoss", "params": {"base": 30, "top": 6, "height": 20},
       "attach": {"to": "base.top", "at": [80, 40, 20]}},
      {"id": "dimple", "class": "BlindHole", "params": {"radius": 3, "depth": 3},
       "attach": {"to": "dome.side", "at": [80, 33, 30]}}])");
  const FeatureModel m(doc);
  const double tol = doc.sampling.effectiveTolerance();
  for (const auto& [child, parentFace, face] :
       std::vector<std::tuple<std::string, std::pair<std::string, std::string>, std::string>>{
           {"peg", {"boss", "side"}, "bottom"}, {"dimple", {"dome", "side"}, "entrance"}}) {
    const auto* c = m.find(child);
    const auto* p = m.find(parentFace.first);
    const auto& S = p->brep.faces()[static_cast<std::size_t>(p->brep.findFace(parentFace.second))].surface;
    const auto& F = c->brep.faces()[static_cast<std::size_t>(c->brep.findFace(face))].surface;
    // Along the attach face's boundary and inside it: on the parent surface.
    double worst = 0;
    for (int k = 0; k <= 64; ++k)
      for (double v : {0.0, 0.5, 0.9}) {
        const double u = F.uStart() + (F.uEnd() - F.uStart()) * k / 64.0;
        worst = std::max(worst, S.closestPoint(F.point(u, F.vStart() + v * (F.vEnd() - F.vStart()))).distance);
      }
    EXPECT_LE(worst, tol) << child;
    // And the parent is really curved there: a planar bottom would leave a gap.
    const Vec3 o = c->frame.translation(), z = c->frame.linear().col(2);
    double sag = 0;
    for (int k = 0; k <= 64; ++k) {
      const double u = F.uStart() + (F.uEnd() - F.uStart()) * k / 64.0;
      sag = std::max(sag, std::abs((F.point(u, F.vStart()) - o).dot(z)));
    }
    EXPECT_GT(sag, 10 * tol) << child;
    EXPECT_TRUE(nurbs::Brep::checkWatertight(c->brep.faces(), 1e-6).watertight) << child;
  }
}

TEST(FeatureSolving, AnOutlineOverhangingACurvedParentIsRefused) {
  const ModelDocument doc = parse(R"("sampling": {"voxel_size": 0.1}, "features": [)" + kBase + R"(,
      {"id": "boss", "class": "FreeformBoss", "params": {"length": 40, "width": 30, "height": 14, "bulge": 7},
       "attach": {"to": "base.top", "at": [20, 10, 20]}},
      {"id": "peg", "class": "CylindricalBoss", "params": {"radius": 9, "height": 5},
       "attach": {"to": "boss.side", "at": [40, 5, 27]}}])");
  EXPECT_TRUE(throwsInputError([&] { FeatureModel m(doc); }, "feature 'peg'", "overhangs"));
}

TEST(FeatureSolving, UpToAParentFace) {
  const ModelDocument doc = parse(R"("classes": {"DrillThrough": {"nature": "subtractive",
      "parameters": {"radius": {"default": 3}},
      "points": {"c": [0, 0, 0], "r": [3, 0, 0]},
      "point_constraints": [{"id": "fc", "fix": "c"}, {"id": "rad", "distance": ["c", "r"], "value": "radius"},
                            {"id": "pl", "plane": ["r"], "normal": [0, 0, 1], "through": [0, 0, 0]}],
      "curves": {"rim": {"circle": {"center": "c", "through": "r"}}},
      "shape": {"extrude": {"profile": "rim", "direction": [0, 0, -1], "up_to": "bottom"}},
      "faces": {"entrance": "start", "exit": "end", "side": "lateral"}, "attach_face": "entrance"}},
      "features": [)" + kBase + R"(, {"id": "d", "class": "DrillThrough", "params": {"radius": 2.5},
        "attach": {"to": "base.top", "at": [50, 30, 20]}}])");
  const FeatureModel m(doc);
  const auto* d = m.find("d");
  EXPECT_TRUE(nearRel(d->brep.volume(), kPi * 2.5 * 2.5 * 20, 1e-10));
  EXPECT_NEAR(d->brep.controlBounds().lo.z(), 0, 1e-9);
  // Outside the attached state the class cannot be built.
  EXPECT_TRUE(throwsInputError([&] { solveClassShape(*doc.findClass("DrillThrough"), {2.5}, "x"); }, "feature 'x'",
                               "must be attached"));
}

TEST(FeatureSolving, RandomEditsOfAFreeformClassNeverFlip) {
  // FreeformBoss's bulge point m could sit on either side of a-b (distance
  // to a line is unsigned): 200 random parameter sets within the ranges keep
  // it on the prototype's side (outside the outline).
  const ModelDocument doc = readModel(kExamples + "/freeform_boss.json");
  const FeatureClass& c = *doc.findClass("FreeformBoss");
  std::mt19937 rng(42);
  for (int k = 0; k < 200; ++k) {
    std::vector<std::pair<std::string, double>> params;
    for (const auto& p : c.parameters)
      params.emplace_back(p.name, std::uniform_real_distribution<double>(p.range->first, p.range->second)(rng));
    const auto values = parameterValues(c, params);
    const SolvedFeature sf = solveClassShape(c, values, "boss");
    std::map<std::string, Vec3> P(sf.points.begin(), sf.points.end());
    const double bulge = values[static_cast<std::size_t>(c.parameterIndex("bulge"))];
    const double side = (P["b"] - P["a"]).cross(P["m"] - P["a"]).z();
    if (bulge > 1e-6) {
      EXPECT_LT(side, 0) << "flipped at sample " << k;
    }
    EXPECT_NEAR((P["b"] - P["a"]).norm(), values[static_cast<std::size_t>(c.parameterIndex("length"))], 1e-8);
  }
}

TEST(FeatureSolving, WrapFollowsTheParentSurface) {
  const ModelDocument doc = parse(R"("sampling": {"voxel_size": 0.1}, "features": [)" + kBase + R"(,
      {"id": "dome", "class": "LoftedBoss", "params": {"base": 40, "top": 10, "height": 20},
       "attach": {"to": "base.top", "at": [50, 30, 20]}},
      {"id": "logo", "class": "WrapEmboss", "params": {"size": 6, "thickness": 0.8},
       "attach": {"to": "dome.side", "at": [50, 18, 28]}},
      {"id": "flat", "class": "WrapEmboss", "params": {"size": 6, "thickness": 0.8},
       "attach": {"to": "base.top", "at": [10, 10, 20]}}])");
  const FeatureModel m(doc);
  const double tol = doc.sampling.effectiveTolerance();
  const auto* dome = m.find("dome");
  const auto& S = dome->brep.faces()[static_cast<std::size_t>(dome->brep.findFace("side"))].surface;
  const auto* logo = m.find("logo");
  const auto face = [&](const SolvedFeature* f, const char* n) -> const nurbs::NurbsSurface& {
    return f->brep.faces()[static_cast<std::size_t>(f->brep.findFace(n))].surface;
  };
  double bottomGap = 0, topLo = 1e9, topHi = 0;
  for (int i = 0; i <= 32; ++i)
    for (double v : {0.0, 0.4, 0.8}) {
      const auto& B = face(logo, "bottom");
      const auto& T = face(logo, "top");
      const double u = static_cast<double>(i) / 32;
      bottomGap = std::max(bottomGap, S.closestPoint(B.point(B.uStart() + u * (B.uEnd() - B.uStart()),
                                                             B.vStart() + v * (B.vEnd() - B.vStart())))
                                          .distance);
      const double d =
          S.closestPoint(T.point(T.uStart() + u * (T.uEnd() - T.uStart()), T.vStart() + v * (T.vEnd() - T.vStart())))
              .distance;
      topLo = std::min(topLo, d);
      topHi = std::max(topHi, d);
    }
  EXPECT_LE(bottomGap, tol);
  EXPECT_NEAR(topLo, 0.8, tol);
  EXPECT_NEAR(topHi, 0.8, tol);
  EXPECT_GT(logo->brep.volume(), 0);
  // On a plane the wrap is an exact extrusion of the outline by the thickness.
  const auto* flat = m.find("flat");
  const auto& fb = face(flat, "bottom");
  EXPECT_TRUE(nearRel(flat->brep.volume(),
                      std::abs(flat->brep.faceArea(static_cast<std::size_t>(flat->brep.findFace("bottom")))) * 0.8,
                      1e-9));
  EXPECT_NEAR(fb.controlBounds().lo.z(), 20, 1e-9);
  EXPECT_NEAR(face(flat, "top").controlBounds().hi.z(), 20.8, 1e-9);
  // Not attached: refused.
  EXPECT_TRUE(throwsInputError(
      [&] {
        solveClassShape(*doc.findClass("WrapEmboss"), {6, 1}, "w");
      },
      "feature 'w'", "must be attached"));
}

TEST(FeatureSolving, BlendFilletsTheCornerTangentially) {
  const ModelDocument doc = parse(R"("sampling": {"voxel_size": 0.1}, "features": [)" + kBase + R"(,
      {"id": "boss", "class": "CylindricalBoss", "params": {"radius": 10, "height": 8}, "attach": {"to": "base.top", "at": [50, 30, 20]}},
      {"id": "fillet", "class": "Blend", "params": {"radius": 2}}])");
  const FeatureModel m(doc);
  const auto* fillet = m.find("fillet");
  const double r = 2, R = 10;
  // Pappus: section area r^2 (1 - π/4), centroid r (10 - 3π) / (12 - 3π) from the boss side.
  const double area = r * r * (1 - kPi / 4), xbar = r * (10 - 3 * kPi) / (12 - 3 * kPi);
  EXPECT_TRUE(nearRel(fillet->brep.volume(), 2 * kPi * (R + xbar) * area, 1e-4));
  EXPECT_TRUE(nurbs::Brep::checkWatertight(fillet->brep.faces(), 1e-6).watertight);
  // Tangent to both faces along its contact edges (G1).
  const auto& arc = fillet->brep.faces()[static_cast<std::size_t>(fillet->brep.findFace("blend"))];
  const auto* boss = m.find("boss");
  const auto& side = boss->brep.faces()[static_cast<std::size_t>(boss->brep.findFace("side"))];
  for (int k = 0; k <= 16; ++k) {
    const double u = arc.surface.uStart() + (arc.surface.uEnd() - arc.surface.uStart()) * k / 16.0;
    const Vec3 p0 = arc.surface.point(u, arc.surface.vStart()), p1 = arc.surface.point(u, arc.surface.vEnd());
    EXPECT_NEAR(p0.z(), 20, 1e-6);
    EXPECT_NEAR(std::abs(arc.surface.normal(u, arc.surface.vStart()).z()), 1, 1e-4);
    const auto cp = side.surface.closestPoint(p1);
    EXPECT_LE(cp.distance, 1e-3);
    EXPECT_NEAR(std::abs(arc.surface.normal(u, arc.surface.vEnd()).dot(side.surface.normal(cp.u, cp.v))), 1, 1e-4);
  }
  // The blend depends on what it joins.
  EXPECT_EQ(m.dependents("boss"), (std::vector<std::string>{"fillet"}));
  // G2 is refused with a clear message.
  const ModelDocument g2 =
      parse(R"("classes": {"Fillet2": {"nature": "additive", "parameters": {"radius": {"default": 1}},
      "shape": {"blend": {"faces": ["base.top", "boss.side"], "radius": "radius", "continuity": "G2"}},
      "faces": {"blend": "blend", "contact0": "contact0", "contact1": "contact1"}}},
      "features": [)" +
            kBase + R"(, {"id": "boss", "class": "CylindricalBoss", "attach": {"to": "base.top", "at": [50, 30, 20]}},
      {"id": "f", "class": "Fillet2"}])");
  EXPECT_TRUE(throwsInputError([&] { FeatureModel mm(g2); }, "feature 'f'", "G2 blends"));
}

TEST(ModelDocument, OperationListsAreReadStrictly) {
  const auto path = std::filesystem::temp_directory_path() / ("semform_ops_" + std::to_string(::getpid()) + ".json");
  std::ofstream(path) << R"([
    {"op": "modify", "feature": "hole", "params": {"depth": 30}},
    {"op": "add", "feature": {"id": "rib", "class": "Rib", "attach": {"to": "base.top", "at": [10, 5, 20]}}},
    {"op": "remove", "feature": "boss"},
    {"op": "add_constraint", "constraint": {"id": "c1", "relation": "rib.height == boss.height"}},
    {"op": "remove_constraint", "constraint": "c1"}])";
  const auto ops = readOperations(path.string());
  ASSERT_EQ(ops.size(), 5u);
  EXPECT_EQ(ops[0].kind, Operation::Kind::Modify);
  EXPECT_EQ(ops[0].params, (std::vector<std::pair<std::string, double>>{{"depth", 30}}));
  EXPECT_EQ(ops[1].added->attach->toFace, "top");
  EXPECT_EQ(ops[2].feature, "boss");
  EXPECT_EQ(ops[3].constraint->relationText, "rib.height == boss.height");
  EXPECT_EQ(ops[4].constraintId, "c1");
  EXPECT_EQ(ops[4].pointer, "/4");
  // Applied to the example model in order: the model follows.
  FeatureModel m(readModel(kExamples + "/freeform_boss.json"));
  m = m.apply(ops[0]);
  EXPECT_NEAR(m.find("hole")->brep.controlBounds().lo.z(), 0, 1e-9); // 30 deep from z = 30
  std::ofstream(path) << R"([{"op": "rename", "feature": "hole"}])";
  EXPECT_TRUE(throwsInputError([&] { readOperations(path.string()); }, "#/0/op", "unknown operation 'rename'"));
  std::ofstream(path) << R"([{"op": "modify", "feature": "hole", "parms": {}}])";
  EXPECT_TRUE(throwsInputError([&] { readOperations(path.string()); }, "#/0/parms", "unknown field"));
  std::filesystem::remove(path);
}

namespace {
/// Two solutions of the same document agree: every feature's definition
/// points within 1e-9 and its exact volume within 1e-9 relative.
void expectSameSolution(const FeatureModel& got, const FeatureModel& full, const std::string& label) {
  ASSERT_EQ(got.features().size(), full.features().size()) << label;
  for (std::size_t i = 0; i < full.features().size(); ++i) {
    const auto& a = got.features()[i];
    const auto& b = full.features()[i];
    ASSERT_EQ(a.points.size(), b.points.size()) << label << " " << a.id;
    for (std::size_t k = 0; k < a.points.size(); ++k)
      EXPECT_LT((a.points[k].second - b.points[k].second).norm(), 1e-9)
          << label << " " << a.id << "." << a.points[k].first;
    EXPECT_NEAR(a.brep.volume(), b.brep.volume(), 1e-9 * std::max(1.0, b.brep.volume())) << label << " " << a.id;
  }
}
} // namespace

// MODEL_FORMAT.md's group: one transaction, read with its operations'
// pointers, applied to the document whole or not at all, solved once (as a
// full solve of the final document would), and groupOf (edit --atomic).
TEST(FeatureModel, AGroupIsReadAppliedAndSolvedAsOneOperation) {
  const auto path = std::filesystem::temp_directory_path() / "semform_group_ops.json";
  std::ofstream(path) << R"([{"op": "group", "ops": [
    {"op": "modify", "feature": "hole_left", "params": {"radius": 6}},
    {"op": "modify", "feature": "hole_right", "params": {"radius": 6}}]}])";
  const auto ops = readOperations(path.string());
  ASSERT_EQ(ops.size(), 1u);
  ASSERT_EQ(ops[0].kind, Operation::Kind::Group);
  ASSERT_EQ(ops[0].ops.size(), 2u);
  EXPECT_EQ(ops[0].ops[1].pointer, "/0/ops/1");
  const ModelDocument doc = readModel(kExamples + "/bracket.json");
  const FeatureModel m(doc);
  const FeatureModel g = m.apply(ops[0]);
  ModelDocument edited = doc;
  applyToDocument(edited, ops[0].ops[0]);
  applyToDocument(edited, ops[0].ops[1]);
  const FeatureModel full(edited);
  expectSameSolution(g, full, "group");
  EXPECT_NEAR(g.find("hole_right")->brep.volume(), M_PI * 36 * 12, 1e-6); // r 6 through a 12 base
  for (const auto& [name, value] : g.find("hole_right")->parameters)
    if (name == "radius") {
      EXPECT_EQ(value, 6);
    }
  // A bad name anywhere refuses the whole group and leaves the document as it was.
  std::ofstream(path) << R"([{"op": "group", "ops": [
    {"op": "modify", "feature": "hole_left", "params": {"radius": 6}},
    {"op": "modify", "feature": "hole_rihgt", "params": {"radius": 6}}]}])";
  const auto bad = readOperations(path.string());
  ModelDocument untouched = doc;
  EXPECT_TRUE(throwsInputError([&] { applyToDocument(untouched, bad[0]); }, "#/0/ops/1/feature", "hole_right"));
  EXPECT_EQ(modelToJson(untouched).dump(), modelToJson(doc).dump());
  // A group removing a feature with what depends on it; without them, refused.
  std::ofstream(path) << R"([{"op": "group", "ops": [{"op": "remove", "feature": "rib"},
    {"op": "remove", "feature": "slot"}]}, {"op": "group", "ops": [{"op": "remove", "feature": "base"}]}])";
  const auto rm = readOperations(path.string());
  EXPECT_EQ(m.apply(rm[0]).features().size(), m.features().size() - 2);
  EXPECT_TRUE(throwsInputError([&] { (void)m.apply(rm[1]); }, "#/1/ops/0/feature", "depend(s) on it"));
  // Empty and nested groups are refused where they are.
  std::ofstream(path) << R"([{"op": "group", "ops": []}])";
  EXPECT_TRUE(throwsInputError([&] { readOperations(path.string()); }, "#/0/ops", "at least one operation"));
  std::ofstream(path) << R"([{"op": "group", "ops": [{"op": "group", "ops": []}]}])";
  EXPECT_TRUE(throwsInputError([&] { readOperations(path.string()); }, "#/0/ops/0/op", "cannot hold a group"));
  // groupOf: the list as one group, groups in line.
  const Operation all = groupOf({ops[0], rm[0]});
  EXPECT_EQ(all.kind, Operation::Kind::Group);
  EXPECT_EQ(all.ops.size(), 4u);
  std::filesystem::remove(path);
}

TEST(FeatureModel, ModifyResolvesOnlyWhatDependsOnTheFeatureAndMatchesAFullSolve) {
  // Attachments (bracket: base → holes, slot, pocket; a distance constraint
  // between the holes) and a blend of two features' faces (lofted_and_swept).
  for (const char* name : {"bracket", "lofted_and_swept", "freeform_boss"}) {
    FeatureModel m(readModel(kExamples + "/" + name + ".json"));
    std::mt19937 rng(11);
    for (int step = 0; step < 6; ++step) {
      const auto& f = m.features()[static_cast<std::size_t>(rng() % m.features().size())];
      const FeatureClass* c = m.document().findClass(f.className);
      const auto& p = c->parameters[rng() % c->parameters.size()];
      double v = 0;
      for (const auto& [n, x] : f.parameters)
        if (n == p.name)
          v = x;
      Operation op;
      op.kind = Operation::Kind::Modify;
      op.feature = f.id;
      op.params = {{p.name, v * (0.9 + 0.2 * std::uniform_real_distribution<double>(0, 1)(rng))}};
      FeatureModel next = [&] {
        try {
          return m.apply(op);
        } catch (const InputError&) {
          return m; // an edit the shape cannot take: try another
        }
      }();
      expectSameSolution(next, FeatureModel(next.document()), std::string(name) + " step " + std::to_string(step));
      m = next;
    }
  }
}

namespace {
/// A class whose definition points are all fixed at their prototypes, with
/// the given curves and shape (MODEL_FORMAT.md JSON fragments).
std::string fixedClass(const std::string& name, const std::vector<std::pair<std::string, Vec3>>& points,
                       const std::string& curves, const std::string& shape, const std::string& faces,
                       const std::string& nature = "additive") {
  std::string pts, fixes;
  for (const auto& [n, p] : points) {
    char buf[128];
    std::snprintf(buf, sizeof buf, "\"%s\": [%.17g, %.17g, %.17g]", n.c_str(), p.x(), p.y(), p.z());
    pts += (pts.empty() ? "" : ", ") + std::string(buf);
    fixes += (fixes.empty() ? "" : ", ") + std::string("{\"id\": \"f") + n + "\", \"fix\": \"" + n + "\"}";
  }
  const std::string attach =
      faces.substr(faces.find('"') + 1, faces.find('"', faces.find('"') + 1) - faces.find('"') - 1);
  return "\"" + name + "\": {\"nature\": \"" + nature + "\", \"points\": {" + pts + "}, \"point_constraints\": [" +
         fixes + "], \"curves\": {" + curves + "}, \"shape\": {" + shape + "}, \"faces\": {" + faces +
         "}, \"attach_face\": \"" + attach + "\"}";
}

ModelDocument oneFeature(const std::string& classJson, const std::string& className) {
  return parse(R"("classes": {)" + classJson + R"(}, "features": [{"id": "f", "class": ")" + className +
               R"(", "placement": {"origin": [0, 0, 0], "rotation": [0, 0, 0]}}])");
}
} // namespace

TEST(FeatureSolving, FeaturesOnAPocketFloorGoIntoTheMaterialAndStandInThePocket) {
  // MODEL_FORMAT.md: "outward" is out of the material, into a subtractive
  // parent's void. Block 100 x 60 x 20, pocket 40 x 25 x 8 (floor at z = 12).
  const FeatureModel m(parse(R"("features": [)" + kBase + R"(,
      {"id": "pocket", "class": "Pocket", "params": {"length": 40, "width": 25, "depth": 8},
       "attach": {"to": "base.top", "at": [50, 30, 20]}},
      {"id": "hole", "class": "ThroughHole", "params": {"radius": 4, "depth": 12},
       "attach": {"to": "pocket.floor", "at": [45, 30, 12]}},
      {"id": "boss", "class": "CylindricalBoss", "params": {"radius": 3, "height": 5},
       "attach": {"to": "pocket.floor", "at": [60, 30, 12]}},
      {"id": "wrap", "class": "WrapEmboss", "attach": {"to": "pocket.floor", "at": [45, 25, 12]}}])"));
  const auto hb = m.find("hole")->brep.controlBounds();
  EXPECT_NEAR(hb.hi.z(), 12, 1e-9) << "the hole starts at the floor";
  EXPECT_NEAR(hb.lo.z(), 0, 1e-9) << "and goes down through the material below it";
  const auto bb = m.find("boss")->brep.controlBounds();
  EXPECT_NEAR(bb.lo.z(), 12, 1e-9) << "the boss stands on the floor";
  EXPECT_NEAR(bb.hi.z(), 17, 1e-9) << "up inside the pocket";
  // An additive wrap grows out of the material: up from the floor.
  const auto wb = m.find("wrap")->brep.controlBounds();
  EXPECT_GE(wb.lo.z(), 12 - 1e-6);
  EXPECT_GT(wb.hi.z(), 12.1);
  // On an additive parent nothing changed: a hole on the block's top goes down.
  const FeatureModel plain(parse(R"("features": [)" + kBase + R"(,
      {"id": "hole", "class": "ThroughHole", "params": {"radius": 4, "depth": 20},
       "attach": {"to": "base.top", "at": [45, 30, 20]}}])"));
  EXPECT_NEAR(plain.find("hole")->brep.controlBounds().lo.z(), 0, 1e-9);
}

TEST(FeatureSolving, MeridianRevolvesMakeBallsAndFrustums) {
  // A ball from a 7-point cubic meridian (MODEL_FORMAT.md revolve): within 0.5 %.
  std::vector<std::pair<std::string, Vec3>> pts;
  for (int k = 0; k < 7; ++k) {
    const double t = kPi * k / 6;
    pts.emplace_back("p" + std::to_string(k), Vec3(10 * std::sin(t), 0, -10 * std::cos(t)));
  }
  std::string through;
  for (const auto& p : pts)
    through += (through.empty() ? "\"" : ", \"") + p.first + "\"";
  const std::string axis = R"("axis": {"point": [0, 0, 0], "direction": [0, 0, 1]})";
  const FeatureModel ball(
      oneFeature(fixedClass("Ball", pts, R"("m": {"through": [)" + through + R"(], "degree": 3})",
                            R"("revolve": {"profile": "m", )" + axis + "}", R"("surface": "lateral")"),
                 "Ball"));
  const double sphere = 4.0 / 3.0 * kPi * 1000;
  EXPECT_TRUE(nearRel(ball.find("f")->brep.volume(), sphere, 0.005));
  EXPECT_EQ(ball.find("f")->brep.faces().size(), 1u);
  // A polyline meridian: a frustum (r 10 -> 6 over 10) and a cone (r 6 -> 0 over 5), exactly.
  const std::vector<std::pair<std::string, Vec3>> poly{
      {"a", {0, 0, 0}}, {"b", {10, 0, 0}}, {"c", {6, 0, 10}}, {"d", {0, 0, 15}}};
  const double frustums = kPi * 10 / 3 * (100 + 60 + 36) + kPi * 5 / 3 * 36;
  const std::string curve = R"("m": {"through": ["a", "b", "c", "d"], "degree": 1})";
  const FeatureModel vase(oneFeature(
      fixedClass("Vase", poly, curve, R"("revolve": {"profile": "m", )" + axis + "}", R"("surface": "lateral")"),
      "Vase"));
  EXPECT_TRUE(nearRel(vase.find("f")->brep.volume(), frustums, 1e-9));
  // A quarter of it: the caps are the planar regions between the meridian and the axis.
  const FeatureModel quarter(
      oneFeature(fixedClass("Quarter", poly, curve, R"("revolve": {"profile": "m", "angle": 90, )" + axis + "}",
                            R"("surface": "lateral", "s": "start", "e": "end")"),
                 "Quarter"));
  EXPECT_TRUE(nearRel(quarter.find("f")->brep.volume(), frustums / 4, 1e-9));
  EXPECT_EQ(quarter.find("f")->brep.faces().size(), 3u);
  // An open profile that does not end on the axis is refused with the reason.
  const std::vector<std::pair<std::string, Vec3>> off{{"a", {0, 0, 0}}, {"b", {10, 0, 0}}, {"c", {6, 0, 10}}};
  const ModelDocument bad =
      oneFeature(fixedClass("Off", off, R"("m": {"through": ["a", "b", "c"], "degree": 1})",
                            R"("revolve": {"profile": "m", )" + axis + "}", R"("surface": "lateral")"),
                 "Off");
  try {
    FeatureModel fm(bad);
    FAIL() << "an open profile off the axis was revolved";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("must start and end on the axis"), std::string::npos) << e.what();
  }
}

TEST(FeatureSolving, SkinSectionsJoinCornerToCorner) {
  // Three rectangles of different proportions (100 x 20, 80 x 25, 100 x 20)
  // 50 apart: lofted corner to corner (degree 1) the slab's section at s is
  // the rectangle of the interpolated sizes, so V = 2 · 50 · ∫(100 - 20s)(20 + 5s) ds.
  std::vector<std::pair<std::string, Vec3>> pts;
  const double x0[3] = {0, 10, 0}, x1[3] = {100, 90, 100}, h[3] = {20, 25, 20};
  std::string curves;
  for (int s = 0; s < 3; ++s) {
    const double y = 50.0 * s;
    const std::string k = std::to_string(s);
    pts.emplace_back("a" + k, Vec3(x0[s], y, 0));
    pts.emplace_back("b" + k, Vec3(x1[s], y, 0));
    pts.emplace_back("c" + k, Vec3(x1[s], y, h[s]));
    pts.emplace_back("d" + k, Vec3(x0[s], y, h[s]));
    curves += (s ? ", " : "") + std::string("\"s") + k + "\": {\"through\": [\"a" + k + "\", \"b" + k + "\", \"c" + k +
              "\", \"d" + k + "\"], \"degree\": 1, \"closed\": true}";
  }
  const FeatureModel m(
      oneFeature(fixedClass("Slab", pts, curves, R"("skin": {"sections": ["s0", "s1", "s2"], "degree": 1})",
                            R"("bottom": "first", "top": "last", "side": "lateral")"),
                 "Slab"));
  const double exact = 2 * 50 * (2000 + 100.0 / 2 - 100.0 / 3);
  const auto& brep = m.find("f")->brep;
  EXPECT_TRUE(nearRel(brep.volume(), exact, 1e-9));
  // The middle section's top front corner lies on the lateral surface.
  const auto& lateral = brep.faces()[static_cast<std::size_t>(brep.findFace("side"))].surface;
  EXPECT_LT((lateral.closestPoint(Vec3(10, 50, 25)).point - Vec3(10, 50, 25)).norm(), 1e-7);
  // The same with degree 2 through the three: corners still correspond, the
  // top edge is a parabola through z = 20, 25, 20.
  const FeatureModel q(
      oneFeature(fixedClass("Slab2", pts, curves, R"("skin": {"sections": ["s0", "s1", "s2"], "degree": 2})",
                            R"("bottom": "first", "top": "last", "side": "lateral")"),
                 "Slab2"));
  const auto& l2 = q.find("f")->brep.faces()[static_cast<std::size_t>(q.find("f")->brep.findFace("side"))].surface;
  EXPECT_LT((l2.closestPoint(Vec3(90, 50, 25)).point - Vec3(90, 50, 25)).norm(), 1e-7);
}

// Features placed in the world are solved side by side before the others:
// the model is the same whatever the thread count (every control point and
// weight, bit for bit), and a failure is reported where the order meets it
// — the first failing feature, placed or attached, not the first to fail on
// some thread.
TEST(FeatureModel, PlacedFeaturesSolvedInParallelGiveTheSameModelAndTheFirstFailure) {
  std::string features = kBase;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  for (int k = 0; k < 24; ++k)
    features += R"(, {"id": "rod)" + std::to_string(k) + R"(", "class": "CylindricalBoss", "params": {"radius": )" +
                std::to_string(1 + 3 * u(rng)) + R"(, "height": )" + std::to_string(5 + 20 * u(rng)) +
                R"(}, "placement": {"origin": [)" + std::to_string(100 * u(rng)) + ", " + std::to_string(60 * u(rng)) +
                R"(, 10], "rotation": [)" + std::to_string(90 * u(rng)) + R"(, 0, 0]}})";
  features += R"(, {"id": "peg", "class": "CylindricalBoss", "params": {"radius": 2, "height": 4},
                    "attach": {"to": "base.top", "at": [50, 30, 20]}})";
  const ModelDocument doc = parse(R"("features": [)" + features + "]");
  const auto solveWith = [&](int threads) {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    return FeatureModel(doc);
  };
  const FeatureModel one = solveWith(1), many = solveWith(8);
  ASSERT_EQ(one.features().size(), many.features().size());
  for (std::size_t i = 0; i < one.features().size(); ++i) {
    const auto& a = one.features()[i].brep.faces();
    const auto& b = many.features()[i].brep.faces();
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t f = 0; f < a.size(); ++f)
      EXPECT_TRUE(a[f].surface.homogeneous() == b[f].surface.homogeneous()) << one.features()[i].id << " face " << f;
    EXPECT_EQ(one.features()[i].brep.volume(), many.features()[i].brep.volume());
  }
  ASSERT_NE(one.find("peg"), nullptr); // the attached feature, solved in order on its placed parent

  // Two placed features fail (a zero radius): the earlier one is reported,
  // on any number of threads; an attached one failing before both is
  // reported instead.
  const std::string zero = R"({"id": "%", "class": "CylindricalBoss", "params": {"radius": 0, "height": 5},
                               "placement": {"origin": [10, 10, 20], "rotation": [0, 0, 0]}})";
  const auto named = [&](const std::string& id) {
    std::string z = zero;
    z.replace(z.find('%'), 1, id);
    return z;
  };
  for (int threads : {1, 2, 8}) {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    const ModelDocument placedFail =
        parse(R"("features": [)" + kBase + ", " + named("first") + ", " + named("second") + "]");
    try {
      FeatureModel m(placedFail);
      ADD_FAILURE() << "the model solved";
    } catch (const FeatureError& e) {
      EXPECT_EQ(e.feature(), "first") << threads << " threads";
    }
    const ModelDocument attachedFirst = parse(R"("features": [)" + kBase + R"(,
        {"id": "early", "class": "CylindricalBoss", "params": {"radius": 0, "height": 5},
         "attach": {"to": "base.top", "at": [50, 30, 20]}}, )" +
                                              named("late") + "]");
    try {
      FeatureModel m(attachedFirst);
      ADD_FAILURE() << "the model solved";
    } catch (const FeatureError& e) {
      EXPECT_EQ(e.feature(), "early") << threads << " threads";
    }
  }
}
