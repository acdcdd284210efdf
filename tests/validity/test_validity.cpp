// Validity maintenance against small models where the answer is known: each
// interaction next to a near-identical valid model, the boundary-constraint
// kinds, geometric properties, the exactness cases, hints and rollback.

#include "semform/validity/checker.h"
#include "semform/validity/class_validation.h"
#include "semform/validity/document_check.h"
#include "test_util.h"

#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <tbb/global_control.h>

using namespace semform;
using namespace semform::validity;
using semform::test::throwsInputError;
using json = nlohmann::json;

namespace {

const std::string kLibrary = std::string(SEMFORM_SOURCE_DIR) + "/examples/classes/standard.json";

json standardClass(const std::string& name) {
  std::ifstream in(kLibrary);
  return json::parse(in)["classes"][name];
}

/// A model with the standard library, optional own classes, and features.
FeatureModel makeModel(const json& features, const json& classes = json::object(), double voxel = 0.5) {
  json doc = {{"semform", 1},
              {"units", "mm"},
              {"include", {kLibrary}},
              {"sampling", {{"voxel_size", voxel}}},
              {"features", features}};
  if (!classes.empty())
    doc["classes"] = classes;
  return FeatureModel(parseModel(doc.dump(), std::string(SEMFORM_SOURCE_DIR) + "/tests/model.json"));
}

json block(double l, double w, double h, const std::string& id = "base") {
  return {{"id", id},
          {"class", "Block"},
          {"params", {{"length", l}, {"width", w}, {"height", h}}},
          {"placement", {{"origin", {0, 0, 0}}, {"rotation", {0, 0, 0}}}}};
}
json attached(const std::string& id, const std::string& cls, const json& params, const std::string& to,
              const std::vector<double>& at) {
  return {{"id", id}, {"class", cls}, {"params", params}, {"attach", {{"to", to}, {"at", at}}}};
}
json placed(const std::string& id, const std::string& cls, const json& params, const std::vector<double>& origin,
            const std::vector<double>& rotation = {0, 0, 0}) {
  return {{"id", id}, {"class", cls}, {"params", params}, {"placement", {{"origin", origin}, {"rotation", rotation}}}};
}

Report check(const FeatureModel& m, bool exact = true) {
  CheckOptions o;
  o.exact = exact;
  Checker c(o);
  return c.check(m);
}

const Violation* find(const Report& r, const std::string& kind, const std::string& feature = "") {
  for (const auto& v : r.violations)
    if (kindName(v.kind) == kind && (feature.empty() || v.feature == feature))
      return &v;
  return nullptr;
}

std::string kinds(const Report& r) {
  std::string s;
  for (const auto& v : r.violations)
    s += std::string(kindName(v.kind)) + "(" + v.feature + ") ";
  return s.empty() ? "none" : s;
}

Operation modify(const std::string& feature, const std::string& param, double value) {
  Operation op;
  op.kind = Operation::Kind::Modify;
  op.feature = feature;
  op.params = {{param, value}};
  op.pointer = "/operations/0";
  return op;
}

} // namespace

TEST(Validity, ExampleModelsAreValid) {
  for (const char* name : {"freeform_boss", "bracket", "revolved_knob", "lofted_and_swept"}) {
    const FeatureModel m(readModel(std::string(SEMFORM_SOURCE_DIR) + "/examples/" + name + ".json"));
    const Report r = check(m);
    EXPECT_TRUE(r.valid()) << name << ": " << describe(r);
  }
}

TEST(Validity, DimensionAlgebraicAndModelConstraints) {
  // depth 1 < radius / 2 = 2.5 (algebraic), radius 150 outside [0.2, 100] (dimension).
  const FeatureModel m = makeModel(
      {block(40, 30, 10), attached("hole", "BlindHole", {{"radius", 5}, {"depth", 1}}, "base.top", {20, 15, 10}),
       attached("h2", "BlindHole", {{"radius", 150}, {"depth", 100}}, "base.top", {20, 15, 10})});
  const Report r = check(m);
  const Violation* alg = find(r, "algebraic", "hole");
  ASSERT_NE(alg, nullptr) << kinds(r);
  EXPECT_NE(alg->message.find("depth >= radius / 2"), std::string::npos) << alg->message;
  // Its hints: the values the class's relations allow for each of the
  // relation's parameters, the other as it is (depth >= 2.5 within [0.2,
  // 500]; radius <= 2 within [0.2, 100]), offered as within_range.
  ASSERT_EQ(alg->hints.size(), 2u) << describe(r);
  for (const auto& h : alg->hints) {
    EXPECT_EQ(h.action, "within_range");
    ASSERT_TRUE(h.interval.has_value());
    if (h.parameter == "depth") {
      EXPECT_NEAR(h.interval->first, 2.5, 1e-9);
      EXPECT_EQ(h.interval->second, 500);
    } else {
      EXPECT_EQ(h.parameter, "radius");
      EXPECT_EQ(h.interval->first, 0.2);
      EXPECT_NEAR(h.interval->second, 2, 1e-9);
    }
  }
  const Violation* dim = find(r, "dimension", "h2");
  ASSERT_NE(dim, nullptr) << kinds(r);
  ASSERT_FALSE(dim->hints.empty());
  EXPECT_EQ(dim->hints[0].action, "within_range"); // the declared range, not a checked interval
  EXPECT_EQ(dim->hints[0].parameter, "radius");
  EXPECT_EQ(*dim->hints[0].interval, std::make_pair(0.2, 100.0));
  EXPECT_EQ(find(r, "dimension", "hole"), nullptr);
  // A model constraint relation.
  json doc = {{"semform", 1},
              {"include", {kLibrary}},
              {"sampling", {{"voxel_size", 0.5}}},
              {"features",
               {block(40, 30, 10), attached("a", "BlindHole", {{"radius", 3}, {"depth", 4}}, "base.top", {10, 15, 10}),
                attached("b", "BlindHole", {{"radius", 4}, {"depth", 4}}, "base.top", {30, 15, 10})}},
              {"model_constraints", {{{"id", "same"}, {"relation", "a.radius == b.radius"}}}}};
  const FeatureModel m2(parseModel(doc.dump(), std::string(SEMFORM_SOURCE_DIR) + "/tests/m.json"));
  const Report r2 = check(m2);
  const Violation* mc = find(r2, "model_constraint");
  ASSERT_NE(mc, nullptr) << kinds(r2);
  EXPECT_EQ(mc->constraints, std::vector<std::string>{"same"});
  EXPECT_EQ(mc->feature, "a");
}

TEST(Validity, TransmutationOfABlindHoleIntoAThroughHoleWithHints) {
  const auto m = std::make_shared<const FeatureModel>(makeModel(
      {block(40, 30, 10), attached("hole", "BlindHole", {{"radius", 3}, {"depth", 6}}, "base.top", {20, 15, 10})}));
  ASSERT_TRUE(check(*m).valid()) << describe(check(*m));
  Checker checker;
  const std::uint64_t before = modelStateHash(*m);
  const EditOutcome e = applyOperation(m, modify("hole", "depth", 14), checker);
  EXPECT_FALSE(e.committed);
  EXPECT_EQ(e.model.get(), m.get());
  EXPECT_EQ(modelStateHash(*e.model), before);
  const Violation* t = find(e.report, "transmutation", "hole");
  ASSERT_NE(t, nullptr) << describe(e.report);
  EXPECT_EQ(t->confirmed, Decision::Exact);
  // The bottom is off the boundary, and the part of the side below the block.
  EXPECT_EQ(t->faces, (std::vector<std::string>{"bottom", "side"}));
  const Hint* replace = nullptr;
  const Hint* interval = nullptr;
  for (const auto& h : t->hints) {
    if (h.action == "replace_class")
      replace = &h;
    if (h.action == "set_parameter")
      interval = &h;
  }
  ASSERT_NE(replace, nullptr);
  EXPECT_EQ(replace->className, "ThroughHole");
  ASSERT_NE(interval, nullptr);
  ASSERT_TRUE(interval->interval);
  const auto [lo, hi] = *interval->interval;
  const double tol = m->document().sampling.effectiveTolerance();
  // Valid depths: from radius / 2 (the algebraic constraint) to the block's height.
  EXPECT_NEAR(lo, 1.5, 2 * tol);
  EXPECT_NEAR(hi, 10.0, 2 * tol);
  // The ends just inside are valid, just outside are not.
  for (auto [value, valid] :
       {std::pair{lo, true}, std::pair{hi, true}, std::pair{lo - 2 * tol, false}, std::pair{hi + 2 * tol, false}}) {
    CheckOptions o;
    o.hints = false;
    Checker c(o);
    const EditOutcome probe = applyOperation(m, modify("hole", "depth", value), c);
    EXPECT_EQ(probe.report.valid(), valid) << "depth " << value << ": " << describe(probe.report);
  }
  // Replacing the class as hinted gives a valid model.
  json doc = modelToJson(m->document());
  doc["features"][1]["class"] = "ThroughHole";
  doc["features"][1]["params"]["depth"] = 10;
  const FeatureModel through(parseModel(doc.dump(), m->document().path));
  EXPECT_TRUE(check(through).valid()) << describe(check(through));
}

TEST(Validity, AbsorptionAndItsValidTwin) {
  const json boss = attached("boss", "CylindricalBoss", {{"radius", 3}, {"height", 4}}, "base.top", {20, 15, 10});
  // A later block swallows the boss.
  const FeatureModel bad = makeModel(
      {block(40, 30, 10), boss, placed("cover", "Block", {{"length", 20}, {"width", 20}, {"height", 10}}, {10, 5, 8})});
  const Report r = check(bad);
  const Violation* v = find(r, "absorption", "boss");
  ASSERT_NE(v, nullptr) << kinds(r);
  EXPECT_EQ(v->confirmed, Decision::Exact);
  ASSERT_FALSE(v->hints.empty());
  EXPECT_EQ(v->hints[0].action, "remove_feature");
  const FeatureModel ok = makeModel(
      {block(40, 30, 10), boss, placed("cover", "Block", {{"length", 8}, {"width", 8}, {"height", 10}}, {30, 20, 8})});
  const Report r2 = check(ok);
  EXPECT_EQ(find(r2, "absorption"), nullptr) << kinds(r2);
}

TEST(Validity, VolumeClearanceAndBoundaryClearance) {
  const json hole = attached("hole", "BlindHole", {{"radius", 4}, {"depth", 6}}, "base.top", {20, 15, 10});
  // A boss standing in the hole fills part of its volume.
  const FeatureModel filled = makeModel(
      {block(40, 30, 10), hole, placed("plug", "CylindricalBoss", {{"radius", 2}, {"height", 5}}, {20, 15, 6})});
  const Report r = check(filled);
  EXPECT_NE(find(r, "volume_clearance", "hole"), nullptr) << kinds(r);
  // A disc 0.2 thick (less than h = 0.5) on the hole's floor: no voxel
  // centre lies in it, the exact solids see it.
  const FeatureModel thin = makeModel(
      {block(40, 30, 10), hole, placed("shim", "CylindricalBoss", {{"radius", 2}, {"height", 0.6}}, {20, 15, 3.6})});
  EXPECT_EQ(find(check(thin, false), "volume_clearance", "hole"), nullptr) << "voxels alone";
  const Report rt = check(thin);
  const Violation* vt = find(rt, "volume_clearance", "hole");
  ASSERT_NE(vt, nullptr) << kinds(rt);
  EXPECT_EQ(vt->confirmed, Decision::Exact);
  // A boss covering the hole's entrance: the entrance is on the boundary.
  const FeatureModel covered = makeModel(
      {block(40, 30, 10), hole, placed("lid", "CylindricalBoss", {{"radius", 6}, {"height", 3}}, {20, 15, 10})});
  const Report r2 = check(covered);
  const Violation* bc = find(r2, "boundary_clearance", "hole");
  ASSERT_NE(bc, nullptr) << kinds(r2);
  EXPECT_EQ(bc->faces, std::vector<std::string>{"entrance"});
  EXPECT_EQ(find(r2, "volume_clearance", "hole"), nullptr) << kinds(r2); // touching, not overlapping
  // The same boss beside the hole: valid.
  const FeatureModel beside = makeModel(
      {block(40, 30, 10), hole, placed("lid", "CylindricalBoss", {{"radius", 3}, {"height", 3}}, {6, 6, 10})});
  const Report r3 = check(beside);
  EXPECT_TRUE(r3.valid()) << describe(r3);
}

namespace {
/// A subtractive cylinder meant to stay open: all its faces on the
/// boundary, the entrance partly (a channel may meet it), closure forbidden.
json cavityClass() {
  json c = standardClass("BlindHole");
  c["validity"] = {
      {"boundary", {{"bottom", "on_boundary"}, {"side", "on_boundary"}, {"entrance", "partly_on_boundary"}}},
      {"forbid", {"closure"}}};
  return c;
}
} // namespace

TEST(Validity, ClosureAndANarrowChannelThatKeepsItOpen) {
  const json classes = {{"Cavity", cavityClass()}};
  // A cavity inside the block: a closed void.
  const json cavity = placed("cavity", "Cavity", {{"radius", 4}, {"depth", 4}}, {20, 15, 7});
  const FeatureModel closed = makeModel({block(40, 30, 10), cavity}, classes);
  const Report r = check(closed);
  const Violation* v = find(r, "closure", "cavity");
  ASSERT_NE(v, nullptr) << kinds(r);
  EXPECT_EQ(v->confirmed, Decision::Exact);
  // A channel of diameter 0.4 (< h = 0.5) from the top face down to the
  // cavity, its axis on voxel corners: no voxel centre lies in it, so the
  // voxels alone see a closed void; the exact geometry sees it open.
  const json channel = attached("channel", "ThroughHole", {{"radius", 0.2}, {"depth", 3}}, "base.top", {20, 15, 10});
  const FeatureModel open = makeModel({block(40, 30, 10), cavity, channel}, classes);
  const Report voxelOnly = check(open, false);
  EXPECT_NE(find(voxelOnly, "closure", "cavity"), nullptr) << "voxels alone: " << kinds(voxelOnly);
  const Report exact = check(open);
  EXPECT_EQ(find(exact, "closure", "cavity"), nullptr) << describe(exact);
  EXPECT_TRUE(exact.valid()) << describe(exact);
}

TEST(Validity, DisconnectionAndTouchingFaces) {
  const json params = {{"radius", 3}, {"height", 4}};
  // Touching the top face exactly (on a voxel face and off one): connected.
  for (double top : {10.0, 10.3}) {
    const FeatureModel touching =
        makeModel({block(40, 30, top), placed("boss", "CylindricalBoss", params, {20, 15, top})});
    const Report r = check(touching);
    EXPECT_TRUE(r.valid()) << "top " << top << ": " << describe(r);
  }
  // Floating 0.1 above it (a fifth of a voxel): the voxels see the two
  // touching, the exact geometry sees a gap.
  const FeatureModel gap = makeModel({block(40, 30, 10.3), placed("boss", "CylindricalBoss", params, {20, 15, 10.4})});
  const Report voxelOnly = check(gap, false);
  EXPECT_EQ(find(voxelOnly, "disconnection", "boss"), nullptr) << "voxels alone: " << kinds(voxelOnly);
  const Report exact = check(gap);
  const Violation* v = find(exact, "disconnection", "boss");
  ASSERT_NE(v, nullptr) << kinds(exact);
  EXPECT_EQ(v->confirmed, Decision::Exact);
  // Standing on the block, but a later pocket took the material under it.
  const FeatureModel undercut = makeModel(
      {block(40, 30, 10), attached("boss", "CylindricalBoss", params, "base.top", {20, 15, 10}),
       attached("pocket", "Pocket", {{"length", 10}, {"width", 10}, {"depth", 2}}, "base.top", {20, 15, 10})});
  const Report u = check(undercut);
  const Violation* vu = find(u, "disconnection", "boss");
  ASSERT_NE(vu, nullptr) << kinds(u);
  EXPECT_EQ(vu->confirmed, Decision::Exact);
  // Far above it: disconnected by any measure.
  const FeatureModel far = makeModel({block(40, 30, 10), placed("boss", "CylindricalBoss", params, {20, 15, 20})});
  EXPECT_NE(find(check(far), "disconnection", "boss"), nullptr);
}

TEST(Validity, ThinWallDecidedExactly) {
  // A blind hole leaving a floor of 0.1 (a fifth of a voxel): the voxels
  // see through it (a through hole), the exact geometry sees the floor.
  const FeatureModel thin = makeModel(
      {block(40, 30, 10), attached("hole", "BlindHole", {{"radius", 3}, {"depth", 9.9}}, "base.top", {20, 15, 10})});
  const Report voxelOnly = check(thin, false);
  EXPECT_NE(find(voxelOnly, "transmutation", "hole"), nullptr) << "voxels alone: " << kinds(voxelOnly);
  const Report exact = check(thin);
  EXPECT_TRUE(exact.valid()) << describe(exact);
}

TEST(Validity, SplittingAndGeometric) {
  // A slot deeper than the boss, right across it, cuts it in two (the
  // boss's interpolated outline overshoots its points a little: 40 long
  // clears it; a slot 30 long leaves a thin bridge at one end, which the
  // exact stage finds).
  const json boss =
      attached("boss", "FreeformBoss", {{"length", 30}, {"width", 20}, {"height", 6}}, "base.top", {5, 5, 10});
  const auto slot = [](double depth) {
    return placed("slot", "Slot", {{"length", 40}, {"width", 4}, {"depth", depth}}, {20, 15, 16}, {0, 0, 90});
  };
  const Report split = check(makeModel({block(40, 30, 10), boss, slot(8)}));
  EXPECT_NE(find(split, "splitting", "boss"), nullptr) << kinds(split);
  EXPECT_EQ(find(split, "splitting", "boss")->confirmed, Decision::Exact);
  const Report whole = check(makeModel({block(40, 30, 10), boss, slot(3)}));
  EXPECT_EQ(find(whole, "splitting"), nullptr) << kinds(whole);
  // A slot 5.8 deep leaves 0.2 of the boss under it (less than h = 0.5):
  // the voxels see two pieces, the exact geometry the layer joining them.
  const FeatureModel sliver = makeModel({block(40, 30, 10), boss, slot(5.8)});
  EXPECT_NE(find(check(sliver, false), "splitting", "boss"), nullptr) << "voxels alone";
  EXPECT_EQ(find(check(sliver), "splitting", "boss"), nullptr) << kinds(check(sliver));
  // A pocket cut around a hole's entrance: the hole is shallower than its depth says.
  const json hole = attached("hole", "BlindHole", {{"radius", 2}, {"depth", 6}}, "base.top", {20, 15, 10});
  const json pocket =
      attached("pocket", "Pocket", {{"length", 10}, {"width", 10}, {"depth", 2}}, "base.top", {20, 15, 10});
  const Report g = check(makeModel({block(40, 30, 10), hole, pocket}));
  const Violation* v = find(g, "geometric", "hole");
  ASSERT_NE(v, nullptr) << kinds(g);
  EXPECT_NE(v->message.find("only 4 deep"), std::string::npos) << v->message;
  json far = pocket;
  far["attach"]["at"] = {8, 8, 10};
  const Report g2 = check(makeModel({block(40, 30, 10), hole, far}));
  EXPECT_TRUE(g2.valid()) << describe(g2);
}

TEST(Validity, TheFourBoundaryConstraintKinds) {
  // A cylindrical boss whose faces carry each kind in turn.
  const auto bossClass = [](const std::string& face, const std::string& kind) {
    json c = standardClass("CylindricalBoss");
    c["validity"] = {{"boundary", {{face, kind}}}};
    return c;
  };
  struct Case {
    std::string face, kind;
    bool coverTop; // a later block lying on part of the boss top
    bool valid;
  };
  const Case cases[] = {{"top", "on_boundary", false, true},           {"top", "on_boundary", true, false},
                        {"top", "partly_not_on_boundary", true, true}, {"top", "partly_not_on_boundary", false, false},
                        {"bottom", "not_on_boundary", false, true},    {"side", "partly_on_boundary", false, true}};
  for (const Case& k : cases) {
    json feats = {block(40, 30, 10), attached("boss", "B", {{"radius", 4}, {"height", 4}}, "base.top", {20, 15, 10})};
    if (k.coverTop)
      feats.push_back(placed("cover", "Block", {{"length", 4}, {"width", 4}, {"height", 2}}, {19, 14, 14}));
    const Report r = check(makeModel(feats, {{"B", bossClass(k.face, k.kind)}}));
    const Violation* v = find(r, "boundary", "boss");
    EXPECT_EQ(v == nullptr, k.valid) << k.face << " " << k.kind << " cover " << k.coverTop << ": " << describe(r);
    if (v) {
      EXPECT_EQ(v->faces, std::vector<std::string>{k.face});
    }
  }
  // not_on_boundary broken: the boss floats, its bottom is on the boundary;
  // partly_on_boundary broken: the side is buried in a later block.
  const Report floating =
      check(makeModel({block(40, 30, 10), placed("boss", "B", {{"radius", 4}, {"height", 4}}, {20, 15, 12})},
                      {{"B", bossClass("bottom", "not_on_boundary")}}));
  EXPECT_NE(find(floating, "boundary", "boss"), nullptr) << kinds(floating);
  const Report buried = check(
      makeModel({block(40, 30, 10), attached("boss", "B", {{"radius", 4}, {"height", 4}}, "base.top", {20, 15, 10}),
                 placed("sleeve", "Block", {{"length", 12}, {"width", 12}, {"height", 4}}, {14, 9, 10})},
                {{"B", bossClass("side", "partly_on_boundary")}}));
  EXPECT_NE(find(buried, "boundary", "boss"), nullptr) << kinds(buried);
}

TEST(Validity, CurvatureLimitOfAFreeformBossBulge) {
  const auto boss = [](double bulge) {
    return attached("boss", "FreeformBoss", {{"length", 10}, {"width", 10}, {"height", 4}, {"bulge", bulge}},
                    "base.top", {10, 5, 10});
  };
  const Report ok = check(makeModel({block(40, 30, 10), boss(2)}));
  EXPECT_EQ(find(ok, "curvature"), nullptr) << describe(ok);
  const Report bad = check(makeModel({block(40, 30, 10), boss(8)}));
  const Violation* v = find(bad, "curvature", "boss");
  ASSERT_NE(v, nullptr) << kinds(bad);
  EXPECT_EQ(v->faces, std::vector<std::string>{"side"});
  ASSERT_TRUE(v->location);
  EXPECT_NE(v->message.find("above its limit 0.5"), std::string::npos) << v->message;
}

TEST(Validity, ContinuityG1JoinAgainstG2AndG2JoinAccepted) {
  // The lofted-and-swept example has a rolling-ball blend (G1 to the faces
  // it joins) and a swept rib whose side must be G2 within itself.
  json doc = json::parse(std::ifstream(std::string(SEMFORM_SOURCE_DIR) + "/examples/lofted_and_swept.json"));
  const std::string path = std::string(SEMFORM_SOURCE_DIR) + "/examples/lofted_and_swept.json";
  const FeatureModel g1(parseModel(doc.dump(), path));
  const Report r = check(g1);
  EXPECT_EQ(find(r, "continuity"), nullptr) << describe(r);
  // The same blend held to G2: flagged, with where.
  json strict = standardClass("Blend");
  strict["validity"]["continuity"] = {{"blend|contact0", "G2"}};
  doc["classes"] = {{"StrictBlend", strict}};
  bool replaced = false;
  for (auto& f : doc["features"])
    if (f["class"] == "Blend") {
      f["class"] = "StrictBlend";
      replaced = true;
    }
  ASSERT_TRUE(replaced);
  const Report r2 = check(FeatureModel(parseModel(doc.dump(), path)));
  const Violation* v = find(r2, "continuity");
  ASSERT_NE(v, nullptr) << kinds(r2);
  EXPECT_EQ(v->faces, (std::vector<std::string>{"blend", "contact0"}));
  EXPECT_NE(v->message.find("reach only G1"), std::string::npos) << v->message;
  // A G2 join measured and accepted: the exact circle of a cylindrical boss
  // has double knots (only C1 in its parameters) where its arcs meet, yet
  // its curvature is the same on both sides; likewise its closed seam.
  json round = standardClass("CylindricalBoss");
  round["validity"]["continuity"] = {{"side", "G2"}};
  const Report r3 = check(makeModel(
      {block(40, 30, 10), attached("boss", "RoundBoss", {{"radius", 4}, {"height", 5}}, "base.top", {20, 15, 10})},
      {{"RoundBoss", round}}));
  EXPECT_EQ(find(r3, "continuity"), nullptr) << describe(r3);
  // ... while a square-cornered block side held to G1 is not.
  json sharp = standardClass("Block");
  sharp["validity"]["continuity"] = {{"side", "G1"}};
  json sharpBlock = block(10, 10, 4, "pad");
  sharpBlock["class"] = "SharpBlock";
  const Report r4 = check(makeModel({block(40, 30, 10), sharpBlock}, {{"SharpBlock", sharp}}));
  EXPECT_NE(find(r4, "continuity", "pad"), nullptr) << kinds(r4);
}

TEST(Validity, SolverFailuresAndBlockedRemovalsAreViolations) {
  const auto m = std::make_shared<const FeatureModel>(makeModel(
      {block(40, 30, 10), attached("hole", "BlindHole", {{"radius", 3}, {"depth", 6}}, "base.top", {20, 15, 10})}));
  CheckOptions o;
  o.hints = false;
  Checker checker(o);
  // A length of 0 is outside its range: refused on the document, before
  // solving (issue 29: ranges come first) ...
  const EditOutcome refused = applyOperation(m, modify("base", "length", 0), checker);
  EXPECT_FALSE(refused.committed);
  ASSERT_EQ(refused.report.violations.size(), 1u) << describe(refused.report);
  EXPECT_EQ(refused.report.violations[0].kind, ViolationKind::Dimension);
  // ... and to be kept (accept) it is solved: the solver fails on it too,
  // so nothing is committed, and both are reported.
  const EditOutcome e = applyOperation(m, modify("base", "length", 0), checker, true);
  EXPECT_FALSE(e.committed);
  const Violation* v = find(e.report, "solver", "base");
  ASSERT_NE(v, nullptr) << describe(e.report);
  EXPECT_STREQ(stageName(v->stage), "shape");
  const Violation* dim = find(e.report, "dimension", "base");
  ASSERT_NE(dim, nullptr) << describe(e.report);
  EXPECT_EQ(dim->hints[0].parameter, "length");
  Operation rm;
  rm.kind = Operation::Kind::Remove;
  rm.feature = "base";
  const EditOutcome e2 = applyOperation(m, rm, checker);
  EXPECT_FALSE(e2.committed);
  const Violation* d = find(e2.report, "topologic", "base");
  ASSERT_NE(d, nullptr) << describe(e2.report);
  EXPECT_STREQ(stageName(d->stage), "dependency");
  ASSERT_FALSE(d->hints.empty());
  EXPECT_EQ(d->hints[0].action, "remove_dependents");
  EXPECT_EQ(d->hints[0].features, std::vector<std::string>{"hole"});
  // Malformed operations are bad input, not violations.
  EXPECT_THROW(applyOperation(m, modify("nope", "depth", 1), checker), InputError);
}

// The cheapest checks first: a dimension outside its range is refused on
// the document alone, before anything is sampled — only the document's
// violations (the range, the class's relations), with the range as the hint, and no interval searched (which would run
// the geometric checks); the model is untouched, or, accepted, the edit kept.
TEST(Validity, AnOutOfRangeEditIsRefusedOnTheDocumentAlone) {
  const auto m = std::make_shared<const FeatureModel>(makeModel(
      {block(40, 30, 10), attached("hole", "BlindHole", {{"radius", 3}, {"depth", 6}}, "base.top", {20, 15, 10})}));
  Checker checker; // with hints
  // 350 breaks the range [0.2, 100] — and would swallow the block whole.
  const EditOutcome e = applyOperation(m, modify("hole", "radius", 350), checker);
  EXPECT_FALSE(e.committed);
  EXPECT_EQ(e.model, m);
  for (const auto& v : e.report.violations) // the range, and the class's relations it breaks
    EXPECT_TRUE(v.kind == ViolationKind::Dimension || v.kind == ViolationKind::Algebraic) << kinds(e.report);
  const Violation* dim = find(e.report, "dimension", "hole");
  ASSERT_NE(dim, nullptr) << kinds(e.report);
  ASSERT_EQ(dim->hints.size(), 1u);
  EXPECT_EQ(dim->hints[0].action, "within_range"); // not offered as valid: not checked on the geometry
  EXPECT_EQ(dim->hints[0].parameter, "radius");
  ASSERT_TRUE(dim->hints[0].interval.has_value());
  EXPECT_EQ(dim->hints[0].interval->first, 0.2);
  EXPECT_EQ(dim->hints[0].interval->second, 100);
  // Accepted, the edit is kept as asked.
  const EditOutcome a = applyOperation(m, modify("hole", "radius", 350), checker, true);
  EXPECT_TRUE(a.committed);
  ASSERT_NE(a.model->find("hole"), nullptr);
  bool set = false;
  for (const auto& [n, v] : a.model->find("hole")->parameters)
    set = set || (n == "radius" && v == 350);
  EXPECT_TRUE(set);
  // In range, the geometric checks run as before: a radius of 20 breaks
  // through the block's sides (its boundary), not a range.
  const EditOutcome g = applyOperation(m, modify("hole", "radius", 20), checker);
  EXPECT_FALSE(g.committed);
  EXPECT_EQ(find(g.report, "dimension", "hole"), nullptr) << kinds(g.report);
  EXPECT_FALSE(g.report.violations.empty());
}

TEST(Validity, RollbackLeavesTheModelUnchangedOver200RandomEdits) {
  auto model = std::make_shared<const FeatureModel>(makeModel(
      {block(40, 30, 10), attached("boss", "CylindricalBoss", {{"radius", 5}, {"height", 4}}, "base.top", {12, 15, 10}),
       attached("hole", "BlindHole", {{"radius", 2}, {"depth", 5}}, "boss.top", {12, 15, 14})},
      json::object(), 1.0));
  CheckOptions o;
  o.hints = false;
  Checker checker(o);
  std::mt19937 rng(2026);
  const std::vector<std::pair<std::string, std::string>> params = {
      {"base", "height"}, {"boss", "radius"}, {"boss", "height"}, {"hole", "radius"}, {"hole", "depth"}};
  std::uniform_int_distribution<std::size_t> pick(0, params.size() - 1);
  std::uniform_real_distribution<double> scale(0.3, 2.2);
  int refused = 0, committed = 0;
  for (int k = 0; k < 200; ++k) {
    const auto& [f, p] = params[pick(rng)];
    double current = 0;
    for (const auto& [n, v] : model->find(f)->parameters)
      if (n == p)
        current = v;
    const std::uint64_t before = modelStateHash(*model);
    const EditOutcome e = applyOperation(model, modify(f, p, current * scale(rng)), checker);
    if (e.committed) {
      ++committed;
      EXPECT_TRUE(e.report.valid());
      model = e.model;
    } else {
      ++refused;
      EXPECT_FALSE(e.report.valid());
      EXPECT_EQ(modelStateHash(*e.model), before) << "edit " << k;
      EXPECT_EQ(modelStateHash(*model), before) << "edit " << k;
    }
  }
  // Both outcomes occur (the sequence exercises rollback and commit).
  EXPECT_GT(refused, 20);
  EXPECT_GT(committed, 20);
  // The last valid state checks valid from scratch.
  EXPECT_TRUE(check(*model).valid()) << describe(check(*model));
}

// A checker that keeps exact judgements between runs (boundary-status probes
// remembered by point and by the solids that decide them) reports after each
// edit what a fresh checker reports on the same model: rods crossing each
// other and a block, edited at random (kept with accept, so the invalid states
// and their exact evidence are compared too), full checks and scoped ones.
TEST(Validity, ReportsAfterEditsEqualThoseOfAFreshChecker) {
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> u(0, 1);
  json features = json::array({block(60, 60, 10)});
  const std::vector<std::vector<double>> rot = {{0, 90, 0}, {-90, 0, 0}, {0, 0, 0}};
  for (int k = 0; k < 12; ++k) {
    const int axis = k % 3;
    const double length = 20 + 30 * u(rng);
    std::vector<double> c = {60 * u(rng), 60 * u(rng), -5 + 25 * u(rng)};
    c[static_cast<std::size_t>(axis)] -= length / 2;
    features.push_back(placed("rod" + std::to_string(k), "CylindricalBoss", {{"radius", 3}, {"height", length}}, c,
                              rot[static_cast<std::size_t>(axis)]));
  }
  auto model = std::make_shared<const FeatureModel>(makeModel(features, json::object(), 1.0));
  CheckOptions o;
  o.hints = false;
  Checker kept(o);
  const auto same = [&](const FeatureModel& m, const std::vector<std::string>& scope, const std::string& what) {
    Checker fresh(o);
    const Report a = kept.check(m, scope), b = fresh.check(m, scope);
    EXPECT_EQ(toJson(a).dump(), toJson(b).dump()) << what;
    return a;
  };
  const Report first = same(*model, {}, "from nothing");
  ASSERT_FALSE(first.valid()); // crossing rods break the bosses' boundary rules
  std::uniform_int_distribution<int> pick(0, 11);
  for (int k = 0; k < 12; ++k) {
    const std::string rod = "rod" + std::to_string(pick(rng));
    const bool radius = k % 3 != 0;
    const double value = radius ? 1.5 + 3.5 * u(rng) : 15 + 40 * u(rng);
    const EditOutcome e = applyOperation(model, modify(rod, radius ? "radius" : "height", value), kept, true);
    ASSERT_TRUE(e.committed) << "edit " << k;
    model = e.model;
    same(*model, {rod}, "edit " + std::to_string(k) + ": " + rod + " alone");
    same(*model, {}, "edit " + std::to_string(k) + ": the whole model");
  }
}

TEST(Validity, SelfIntersectingSweepIsFlagged) {
  const auto rib = [](double rise) {
    return attached("rib", "SweptRib", {{"radius", 2.4}, {"span", 10}, {"rise", rise}}, "base.top", {10, 15, 10});
  };
  // A tube of radius 2.4 round a hairpin bend much tighter than that.
  const Report bad = check(makeModel({block(40, 30, 10), rib(20)}));
  const Violation* v = find(bad, "self_intersection", "rib");
  ASSERT_NE(v, nullptr) << kinds(bad);
  EXPECT_STREQ(stageName(v->stage), "geometry");
  ASSERT_TRUE(v->location);
  // A gentle arch: no self-intersection.
  const Report ok = check(makeModel({block(40, 30, 10), rib(2)}));
  EXPECT_EQ(find(ok, "self_intersection"), nullptr) << describe(ok);
}

TEST(Validity, ValidateClassFindsWhereAClassFails) {
  // The freeform boss held to a tighter curvature limit: small, strongly
  // bulged bosses break it.
  json tight = standardClass("FreeformBoss");
  tight["validity"]["curvature"]["side"]["max"] = 0.25;
  const json lib = {{"semform", 1}, {"classes", {{"TightBoss", tight}, {"Blend", standardClass("Blend")}}}};
  const ModelDocument doc = parseModel(lib.dump(), std::string(SEMFORM_SOURCE_DIR) + "/tests/lib.json");
  ClassValidation one, two;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = validateClass(doc, "TightBoss", 96, 7);
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = validateClass(doc, "TightBoss", 96, 7);
  }
  EXPECT_EQ(toJson(one).dump(), toJson(two).dump()); // independent of the thread count
  EXPECT_EQ(one.samples, 96);
  ASSERT_GT(one.failures["curvature"], 0);
  EXPECT_GT(one.valid, 0);
  EXPECT_EQ(one.failures.size(), 1u) << toJson(one).dump();
  ASSERT_FALSE(one.examples.empty());
  for (const auto& e : one.examples) {
    ASSERT_FALSE(e.violations.empty());
    EXPECT_STREQ(kindName(e.violations[0].kind), "curvature");
  }
  // An example, rebuilt as a model, fails the same way.
  json params = json::object();
  for (const auto& [n, x] : one.examples[0].parameters)
    params[n] = x;
  json m = lib;
  m["features"] = {placed("b", "TightBoss", params, {0, 0, 0})};
  const Report r = check(FeatureModel(parseModel(m.dump(), std::string(SEMFORM_SOURCE_DIR) + "/tests/lib.json")));
  EXPECT_NE(find(r, "curvature", "b"), nullptr) << kinds(r);
  EXPECT_TRUE(throwsInputError([&] { validateClass(doc, "Blend", 8); }, "class 'Blend'", "cannot be sampled"));
  EXPECT_TRUE(throwsInputError([&] { validateClass(doc, "Nope", 8); }, "class 'Nope'"));
}

TEST(Validity, TopologicWhenTheClassForbidsIt) {
  json strict = standardClass("CylindricalBoss");
  strict["validity"] = {{"boundary", {{"bottom", "not_on_boundary"}}}, {"forbid", {"topologic"}}};
  const json classes = {{"StrictBoss", strict}};
  const json params = {{"radius", 3}, {"height", 4}};
  const Report floating =
      check(makeModel({block(40, 30, 10), placed("boss", "StrictBoss", params, {20, 15, 12})}, classes));
  const Violation* v = find(floating, "topologic", "boss");
  ASSERT_NE(v, nullptr) << kinds(floating);
  EXPECT_EQ(v->faces, std::vector<std::string>{"bottom"});
  EXPECT_STREQ(stageName(v->stage), "interaction");
  const Report standing =
      check(makeModel({block(40, 30, 10), attached("boss", "StrictBoss", params, "base.top", {20, 15, 10})}, classes));
  EXPECT_TRUE(standing.valid()) << describe(standing);
}

TEST(Validity, ReportsDoNotDependOnTheThreadCount) {
  // An invalid model with several kinds of violation.
  const FeatureModel m = makeModel(
      {block(40, 30, 10), attached("hole", "BlindHole", {{"radius", 3}, {"depth", 14}}, "base.top", {10, 15, 10}),
       placed("boss", "CylindricalBoss", {{"radius", 3}, {"height", 4}}, {30, 15, 20}),
       attached("plugged", "BlindHole", {{"radius", 4}, {"depth", 6}}, "base.top", {25, 15, 10}),
       placed("plug", "CylindricalBoss", {{"radius", 2}, {"height", 5}}, {25, 15, 6})});
  std::string out[3];
  int k = 0;
  for (int threads : {1, 2, 8}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    out[k++] = toJson(check(m)).dump();
  }
  EXPECT_NE(out[0].find("transmutation"), std::string::npos) << out[0];
  EXPECT_NE(out[0].find("disconnection"), std::string::npos) << out[0];
  EXPECT_NE(out[0].find("volume_clearance"), std::string::npos) << out[0];
  EXPECT_EQ(out[0], out[1]);
  EXPECT_EQ(out[0], out[2]);
}

TEST(Validity, FeaturesSmallerThanAVoxelAreStillChecked) {
  // A 0.4 mm pin (h = 0.5) standing on the block, and one floating above it.
  json pinClass = standardClass("CylindricalBoss");
  pinClass["parameters"]["radius"]["range"] = {0.05, 10};
  pinClass["parameters"]["height"]["range"] = {0.05, 10};
  const json classes = {{"Pin", pinClass}};
  const json pin = {{"radius", 0.2}, {"height", 0.4}};
  const Report standing =
      check(makeModel({block(40, 30, 10), attached("pin", "Pin", pin, "base.top", {20, 15, 10})}, classes));
  EXPECT_TRUE(standing.valid()) << describe(standing);
  const Report floating = check(makeModel({block(40, 30, 10), placed("pin", "Pin", pin, {20, 15, 11})}, classes));
  EXPECT_NE(find(floating, "disconnection", "pin"), nullptr) << kinds(floating);
}

TEST(Validity, EveryStandardClassValidatesOverItsParameterSpace) {
  // Issue: the standard library must validate with 0 failures at 256
  // samples. scripts/test runs a quick pass (SEMFORM_CLASS_SAMPLES, default
  // 16); the full 256 is the opt-in `ctest -L heavy` test standard_library_256.
  const char* env = std::getenv("SEMFORM_CLASS_SAMPLES");
  const int samples = env ? std::atoi(env) : 16;
  ASSERT_GT(samples, 0);
  const ModelDocument lib = readModel(kLibrary);
  int validated = 0;
  for (const auto& [name, c] : lib.classes) {
    // Blends and wraps are built on other features' faces: validated in models.
    if (c->shape.kind == ShapeDef::Kind::Blend || c->shape.kind == ShapeDef::Kind::Wrap)
      continue;
    const ClassValidation v = validateClass(lib, name, samples, 1);
    EXPECT_EQ(v.samples, samples) << name << ": samples outside its algebraic constraints";
    EXPECT_EQ(v.valid, v.samples) << describe(v);
    ++validated;
  }
  EXPECT_EQ(validated, 11);
}

TEST(Validity, BoundaryFractionsAreFractionsOfArea) {
  // A boss (r 10) whose top must lie entirely on the model boundary, with a
  // smaller boss (r 6) standing on its middle: the ring 6 < r < 10 of the
  // top is on the boundary, 1 - 36/100 = 64 % of its area (the planar cap's
  // samples, even in its radial parameter, put 40 % of them there).
  json cls = standardClass("CylindricalBoss");
  cls["validity"]["boundary"]["top"] = "on_boundary";
  const FeatureModel m =
      makeModel({block(40, 40, 10), attached("big", "B", {{"radius", 10}, {"height", 5}}, "base.top", {20, 20, 10}),
                 attached("small", "CylindricalBoss", {{"radius", 6}, {"height", 3}}, "big.top", {20, 20, 15})},
                {{"B", cls}});
  const Report r = check(m);
  const Violation* v = find(r, "boundary", "big");
  ASSERT_NE(v, nullptr) << kinds(r);
  const auto at = v->message.find(" % of it lies on the model boundary");
  ASSERT_NE(at, std::string::npos) << v->message;
  const double percent = std::stod(v->message.substr(v->message.rfind(' ', at - 1) + 1));
  EXPECT_NEAR(percent, 64, 2) << v->message;
  // The reported box covers the offending region: the covered disc of r 6 about (20, 20) at z = 15.
  ASSERT_TRUE(v->bbox);
  EXPECT_LE(v->bbox->lo.x(), 14.5);
  EXPECT_GE(v->bbox->hi.x(), 25.5);
  EXPECT_LE(v->bbox->lo.y(), 14.5);
  EXPECT_GE(v->bbox->hi.y(), 25.5);
  EXPECT_LE(v->bbox->hi.x(), 26.5);
}

TEST(Validity, TheInteractionScopeGrowsByTheRunsVoxelSize) {
  // Document h = 0.5; a boss 4 mm beside the edited one is outside 3 h = 1.5
  // of it, inside 3 h = 6 when the run samples at --voxel-size 2.
  const FeatureModel before = makeModel(
      {block(60, 30, 10), attached("a", "CylindricalBoss", {{"radius", 4}, {"height", 5}}, "base.top", {10, 15, 10}),
       attached("b", "CylindricalBoss", {{"radius", 4}, {"height", 5}}, "base.top", {22, 15, 10})});
  const Operation op = modify("a", "height", 6);
  const FeatureModel after = before.apply(op);
  const auto has = [](const std::vector<std::string>& s, const char* id) {
    return std::find(s.begin(), s.end(), id) != s.end();
  };
  const auto at = [](double h) {
    CheckOptions o;
    o.voxelSize = h;
    return o;
  };
  EXPECT_FALSE(has(interactionScope(before, after, op), "b"));
  EXPECT_FALSE(has(interactionScope(before, after, op, at(0.5)), "b"));
  EXPECT_TRUE(has(interactionScope(before, after, op, at(2.0)), "b"));
  EXPECT_TRUE(has(interactionScope(before, after, op, at(2.0)), "a"));
}

// A split is decided on the exact solids however much of the feature the
// voxels miss elsewhere: a pocket leaving a floor of 0.2 (less than h = 0.5)
// beside the slot used to dismiss the slot's real split (material beyond the
// pocket's bottom that no voxel piece is near "may join them"). Both ways:
// a slot leaving a 0.2 layer under it joins the pieces, pocket or not.
TEST(Validity, ASplitIsDecidedExactlyBesideALayerTheVoxelsDoNotSee) {
  const json boss =
      attached("boss", "FreeformBoss", {{"length", 30}, {"width", 20}, {"height", 6}}, "base.top", {5, 5, 10});
  const auto slot = [](double depth) {
    return placed("slot", "Slot", {{"length", 40}, {"width", 4}, {"depth", depth}}, {20, 15, 16}, {0, 0, 90});
  };
  const json pocket =
      attached("pocket", "Pocket", {{"length", 5}, {"width", 6}, {"depth", 5.8}}, "boss.top", {11, 15, 16});
  const FeatureModel cut = makeModel({block(40, 30, 10), boss, slot(8), pocket});
  const Report split = check(cut);
  const Violation* v = find(split, "splitting", "boss");
  ASSERT_NE(v, nullptr) << describe(split);
  EXPECT_EQ(v->confirmed, Decision::Exact) << v->evidence;
  const FeatureModel joined = makeModel({block(40, 30, 10), boss, slot(5.8), pocket});
  EXPECT_NE(find(check(joined, false), "splitting", "boss"), nullptr) << "voxels alone";
  const Report r = check(joined);
  EXPECT_EQ(find(r, "splitting", "boss"), nullptr) << describe(r);
}

// A slot thinner than a voxel (0.5 wide at h = 1) right through a boss: no
// voxel centre lies in it, so the voxels see one piece; a cutter that thin
// is checked on the exact solids anyway. Both ways: the same slot 5.8 deep
// leaves 0.2 of the boss under it, one piece.
TEST(Validity, ASlotThinnerThanAVoxelSplitsExactly) {
  const json boss =
      attached("boss", "FreeformBoss", {{"length", 30}, {"width", 20}, {"height", 6}}, "base.top", {5, 5, 10});
  const auto slot = [](double depth) {
    return placed("slot", "Slot", {{"length", 40}, {"width", 0.5}, {"depth", depth}}, {20, 15, 16}, {0, 0, 90});
  };
  const FeatureModel cut = makeModel({block(40, 30, 10), boss, slot(8)}, json::object(), 1.0);
  EXPECT_EQ(find(check(cut, false), "splitting", "boss"), nullptr) << "voxels alone see one piece";
  const Report split = check(cut);
  const Violation* v = find(split, "splitting", "boss");
  ASSERT_NE(v, nullptr) << describe(split);
  EXPECT_EQ(v->confirmed, Decision::Exact) << v->evidence;
  EXPECT_NE(v->evidence.find("1 piece"), std::string::npos) << v->evidence;
  const Report r = check(makeModel({block(40, 30, 10), boss, slot(5.8)}, json::object(), 1.0));
  EXPECT_EQ(find(r, "splitting", "boss"), nullptr) << describe(r);
}

TEST(Validity, ANeckThinnerThanAVoxelWithNoCutterIsNotASplit) {
  // An hourglass boss (a meridian revolve): two cones joined by a neck of
  // radius 0.15 and length 1, thinner than the voxels (h = 0.5: no voxel
  // centre lies within 0.35 of the axis). Nothing removes material from it
  // (no later subtractive feature): one solid, exactly.
  json cls = standardClass("CylindricalBoss");
  cls.erase("parameters");
  cls.erase("algebraic");
  const std::vector<std::pair<const char*, std::array<double, 3>>> pts{{"a", {0, 0, 0}},      {"b", {5, 0, 0}},
                                                                       {"c", {0.15, 0, 4.5}}, {"d", {0.15, 0, 5.5}},
                                                                       {"e", {5, 0, 10}},     {"f", {0, 0, 10}}};
  json points = json::object(), fixes = json::array(), through = json::array();
  for (const auto& [n, p] : pts) {
    points[n] = {p[0], p[1], p[2]};
    fixes.push_back({{"id", std::string("f") + n}, {"fix", n}});
    through.push_back(n);
  }
  cls["points"] = points;
  cls["point_constraints"] = fixes;
  cls["curves"] = {{"meridian", {{"through", through}, {"degree", 1}}}};
  cls["shape"] = {{"revolve", {{"profile", "meridian"}, {"axis", {{"point", {0, 0, 0}}, {"direction", {0, 0, 1}}}}}}};
  cls["faces"] = {{"surface", "lateral"}};
  cls["attach_face"] = "surface";
  cls["validity"] = {{"boundary", json::object()}, {"forbid", {"splitting"}}};
  const FeatureModel m =
      makeModel({block(40, 20, 10), placed("glass", "Hourglass", json::object(), {20, 10, 10})}, {{"Hourglass", cls}});
  // The voxels see two pieces ...
  EXPECT_NE(find(check(m, false), "splitting", "glass"), nullptr) << "voxels alone: " << kinds(check(m, false));
  // ... the exact geometry one.
  const Report r = check(m);
  EXPECT_EQ(find(r, "splitting"), nullptr) << describe(r);
}

// Issue 29: parameters tied by a model relation change together. One of
// them alone is refused on the document (nothing solved), naming the
// relation, with the hint to set the other in the same group; the group
// commits; a group with a value out of range is refused whole.
TEST(Validity, TiedParametersChangeTogetherInAGroup) {
  const auto m =
      std::make_shared<const FeatureModel>(readModel(std::string(SEMFORM_SOURCE_DIR) + "/examples/bracket.json"));
  Checker checker;
  const std::uint64_t before = modelStateHash(*m);
  const EditOutcome alone = applyOperation(m, modify("hole_left", "radius", 6), checker);
  EXPECT_FALSE(alone.committed);
  EXPECT_EQ(modelStateHash(*alone.model), before);
  ASSERT_EQ(alone.report.violations.size(), 1u) << describe(alone.report);
  const Violation& v = alone.report.violations[0];
  EXPECT_EQ(v.kind, ViolationKind::ModelConstraint);
  EXPECT_EQ(v.constraints, std::vector<std::string>{"same_holes"});
  ASSERT_EQ(v.hints.size(), 1u);
  EXPECT_EQ(v.hints[0].action, "set_together");
  EXPECT_EQ(v.hints[0].feature, "hole_right");
  EXPECT_EQ(v.hints[0].parameter, "radius");
  EXPECT_EQ(v.hints[0].interval, std::make_pair(6.0, 6.0));
  // Its hint applied: one group of both.
  const Operation both = groupOf({modify("hole_left", "radius", 6), modify("hole_right", "radius", 6)});
  const EditOutcome together = applyOperation(m, both, checker);
  EXPECT_TRUE(together.committed) << describe(together.report);
  for (const auto& [name, value] : together.model->find("hole_right")->parameters)
    if (name == "radius") {
      EXPECT_EQ(value, 6);
    }
  const EditOutcome tooBig =
      applyOperation(m, groupOf({modify("hole_left", "radius", 600), modify("hole_right", "radius", 600)}), checker);
  EXPECT_FALSE(tooBig.committed);
  EXPECT_EQ(modelStateHash(*tooBig.model), before);
  EXPECT_EQ(find(tooBig.report, "dimension", "hole_left")->kind, ViolationKind::Dimension) << describe(tooBig.report);
  EXPECT_NE(find(tooBig.report, "dimension", "hole_right"), nullptr) << describe(tooBig.report);
  EXPECT_NE(tooBig.report.violations[0].message.find("after the group of 2 operation(s)"), std::string::npos)
      << tooBig.report.violations[0].message;
}

// Issue 29: a rib 60 x 6 x 10 on a block, cut across by a slot 10 wide that
// goes through the rib (12 deep, 2 into the block), is split into two pieces:
// decided exactly, both when checked whole and when the slot is deepened from
// 8 (a 2 mm floor of rib left under it: one piece) by an edit, which is
// refused and leaves the model as it was.
TEST(Validity, ARibCutAcrossByASlotIntoTheBlockIsSplit) {
  json rib = standardClass("Rib");
  rib["validity"]["forbid"].push_back("splitting");
  const auto model = [&](double depth) {
    return makeModel(
        {block(80, 40, 20),
         attached("rib", "CutRib", {{"length", 60}, {"thickness", 6}, {"height", 10}}, "base.top", {10, 20, 20}),
         placed("slot", "Slot", {{"length", 20}, {"width", 10}, {"depth", depth}}, {40, 20, 30}, {0, 0, 90})},
        {{"CutRib", rib}});
  };
  const Report cut = check(model(12));
  const Violation* v = find(cut, "splitting", "rib");
  ASSERT_NE(v, nullptr) << describe(cut);
  EXPECT_EQ(v->confirmed, Decision::Exact) << v->evidence;
  EXPECT_NE(v->message.find("2 separate pieces"), std::string::npos) << v->message;
  EXPECT_NE(find(check(model(12), false), "splitting", "rib"), nullptr) << "voxels alone";
  const auto floor = std::make_shared<const FeatureModel>(model(8));
  ASSERT_TRUE(check(*floor).valid()) << describe(check(*floor));
  Checker checker;
  const std::uint64_t before = modelStateHash(*floor);
  const EditOutcome e = applyOperation(floor, modify("slot", "depth", 12), checker);
  EXPECT_FALSE(e.committed);
  EXPECT_EQ(modelStateHash(*e.model), before);
  const Violation* s = find(e.report, "splitting", "rib");
  ASSERT_NE(s, nullptr) << describe(e.report);
  EXPECT_EQ(s->confirmed, Decision::Exact) << s->evidence;
}

// Issue 29: hints you can trust. A slot deepened through a rib (10 high)
// splits it: the interval offered is the same whatever depth was refused,
// its end at least the model tolerance inside the boundary (exact: 10),
// rounded as a person types it, and valid when applied.
TEST(Validity, IntervalHintsAreTheSameForEveryRefusedValueAndValid) {
  json rib = standardClass("Rib");
  rib["validity"]["forbid"].push_back("splitting");
  const auto m = std::make_shared<const FeatureModel>(makeModel(
      {block(80, 40, 20),
       attached("rib", "CutRib", {{"length", 60}, {"thickness", 6}, {"height", 10}}, "base.top", {10, 20, 20}),
       placed("slot", "Slot", {{"length", 20}, {"width", 10}, {"depth", 5}}, {40, 20, 30}, {0, 0, 90})},
      {{"CutRib", rib}}));
  const double tol = m->document().sampling.effectiveTolerance();
  std::optional<std::pair<double, double>> first;
  for (const double refused : {10.5, 12.0, 15.0, 40.0}) {
    Checker checker;
    const EditOutcome e = applyOperation(m, modify("slot", "depth", refused), checker);
    ASSERT_FALSE(e.committed) << refused;
    const Violation* v = find(e.report, "splitting", "rib");
    ASSERT_NE(v, nullptr) << describe(e.report);
    ASSERT_FALSE(v->hints.empty());
    ASSERT_EQ(v->hints[0].action, "set_parameter");
    const auto iv = *v->hints[0].interval;
    if (!first)
      first = iv;
    EXPECT_EQ(iv, *first) << "refused " << refused;
    EXPECT_LE(iv.second, 10 - tol) << refused;
    EXPECT_GE(iv.second, 10 - 0.02 * (10 - 5) - 2 * tol) << refused;
    EXPECT_LE(shortNumber(iv.second).size(), 4u) << iv.second; // "9.9", not 9.96094
  }
  CheckOptions o;
  o.hints = false;
  Checker c(o);
  EXPECT_TRUE(applyOperation(m, modify("slot", "depth", first->second), c).committed) << first->second;
}

TEST(Validity, AThroughHoleReachingASliverUnderARibIsFoundAtEveryDepth) {
  // Issue 13: a through hole (r 4) beside a rib (4 thick, 180 long) whose
  // rim reaches d under the rib's foot. The rib's bottom must not lie on
  // the model boundary and the hole's entrance must not either: over a
  // sliver d wide (a chord of 2 sqrt(8 d - d^2), 3.0 mm at d = 0.3) the
  // hole exposes the rib's bottom and the rib caps the hole's entrance.
  // The sliver is thinner than the sample spacing of a 10 x 10 grid over
  // the rib's bottom (18 x 0.4 mm cells) and away from its sample rows:
  // found only when the faces are examined where another feature's
  // surface crosses them. 0.3 mm clear of the rib, the model is valid.
  const auto model = [](double d) {
    return makeModel(
        {block(200, 150, 12, "plate"),
         attached("rib", "Rib", {{"length", 180}, {"thickness", 4}, {"height", 8}}, "plate.top", {10, 75, 12}),
         attached("hole", "ThroughHole", {{"radius", 4}, {"depth", 13}}, "plate.top", {100, 73 - 4 + d, 12})});
  };
  const Report clear = check(model(-0.3));
  EXPECT_TRUE(clear.valid()) << describe(clear);
  for (const double d : {0.3, 0.9}) {
    const Report r = check(model(d));
    const Violation* rib = find(r, "boundary", "rib");
    ASSERT_NE(rib, nullptr) << "d = " << d << ": " << kinds(r);
    EXPECT_EQ(rib->faces, std::vector<std::string>{"bottom"});
    EXPECT_EQ(rib->confirmed, Decision::Exact);
    // The reported region is the sliver: around x = 100, y in [73, 73 + d].
    ASSERT_TRUE(rib->bbox);
    EXPECT_LE(rib->bbox->lo.x(), 100);
    EXPECT_GE(rib->bbox->hi.x(), 100);
    EXPECT_GT(rib->bbox->lo.x(), 90) << "d = " << d;
    EXPECT_LT(rib->bbox->hi.x(), 110) << "d = " << d;
    const Violation* hole = find(r, "boundary_clearance", "hole");
    ASSERT_NE(hole, nullptr) << "d = " << d << ": " << kinds(r);
    EXPECT_EQ(hole->faces, std::vector<std::string>{"entrance"});
  }
}

TEST(Validity, TheCrownedSlabSceneIsValid) {
  // Issue 13's check-speed scene (bench BM_Check_crownedSlab): a boss on a
  // skinned, crowned slab (its bottom follows the crown, lying along the
  // slab within the tolerance) with a hole in it. Valid, and the slab's
  // self-intersection test is settled on a coarse mesh without a false alarm.
  const FeatureModel m(readModel(std::string(SEMFORM_SOURCE_DIR) + "/bench/data/crowned_slab.json"));
  const Report r = check(m);
  EXPECT_TRUE(r.valid()) << describe(r);
}

TEST(Validity, AViolationsDecisionComesFromItsVerdict) {
  // The one way a violation gets `confirmed` (and its evidence): the
  // verdict it is made with; the report names the three decisions as CLI.md does.
  for (const auto& [verdict, name] :
       {std::pair{Verdict::exact("on the NURBS"), "exact"}, std::pair{Verdict::voxel("voxels: 3 cells"), "voxel"},
        std::pair{Verdict::undecided("no exact solid"), "undecided"}}) {
    const Violation v = makeViolation(ViolationKind::Splitting, Stage::Interaction, verdict);
    EXPECT_EQ(v.confirmed, verdict.decision);
    const auto j = toJson(v);
    EXPECT_EQ(j["confirmed"], name);
    EXPECT_EQ(j["evidence"], verdict.evidence);
  }
  // A violation nobody decided is not "exact" by default.
  EXPECT_EQ(Violation{}.confirmed, Decision::Undecided);
}
