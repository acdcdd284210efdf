// `semform sweep` in process (CLI.md §sweep): the sweep document read with
// pointers, the samples' order and values, each sample's answer against a
// fresh session on the same document, and violations carried between
// processes as they were.

#include "semform/kernel/model_document.h"
#include "semform/session/session.h"
#include "semform/session/sweep.h"
#include "semform/validity/class_validation.h"
#include "semform/validity/report.h"
#include "test_util.h"

#include <gtest/gtest.h>

namespace semform {
namespace {

using json = nlohmann::json;
using semform::test::throwsInputError;
const std::string kExamples = SEMFORM_SOURCE_DIR "/examples";

session::SweepSpec spec(const std::string& text, const ModelDocument& model) {
  return session::readSweep(json::parse(text), "sweep.json", model);
}

TEST(Sweep, TheDocumentIsReadStrictlyWithPointers) {
  const ModelDocument m = readModel(kExamples + "/blind_hole.json");
  const auto bad = [&](const std::string& text, const std::string& item, const std::string& message) {
    return throwsInputError([&] { (void)spec(text, m); }, item, message);
  };
  EXPECT_TRUE(bad(R"({"parameters": {"hole.dpeth": {"values": [1]}}})", "sweep.json#/parameters/hole.dpeth",
                  "did you mean 'depth'"));
  EXPECT_TRUE(
      bad(R"({"parameters": {"hoel.depth": {"values": [1]}}})", "#/parameters/hoel.depth", "did you mean 'hole'"));
  EXPECT_TRUE(bad(R"({"parameters": {"depth": {"values": [1]}}})", "#/parameters/depth", "<feature>.<parameter>"));
  EXPECT_TRUE(bad(R"({"parameters": {}})", "#/parameters", "at least one"));
  EXPECT_TRUE(bad(R"({"parameters": {"hole.depth": {"range": [5, 1], "samples": 3}}})", "#/parameters/hole.depth/range",
                  "a <= b"));
  EXPECT_TRUE(bad(R"({"parameters": {"hole.depth": {"range": [1, 5]}}})", "#/parameters/hole.depth", "samples"));
  EXPECT_TRUE(bad(R"({"parameters": {"hole.depth": {"range": [1, 5], "samples": 2.5}}})",
                  "#/parameters/hole.depth/samples", "whole number"));
  EXPECT_TRUE(bad(R"({"parameters": {"hole.depth": {"range": [1, 5], "samples": 1}}})",
                  "#/parameters/hole.depth/samples", "at least 2"));
  EXPECT_TRUE(
      bad(R"({"parameters": {"hole.depth": {"range": [1, 5], "values": [1]}}})", "#/parameters/hole.depth", "either"));
  EXPECT_TRUE(bad(R"({"parameters": {"hole.depth": {"values": []}}})", "#/parameters/hole.depth/values", ""));
  EXPECT_TRUE(
      bad(R"({"parameters": {"hole.depth": {"values": [1]}}, "method": "grdi"})", "#/method", "did you mean 'grid'"));
  EXPECT_TRUE(bad(R"({"parameters": {"hole.depth": {"range": [1, 5]}}, "method": "random"})", "sweep.json#/",
                  "needs \"samples\""));
  EXPECT_TRUE(bad(R"({"parameters": {"hole.depth": {"range": [1, 5], "samples": 3}}, "method": "random",
                      "samples": 4})",
                  "#/parameters/hole.depth/samples", "for a grid"));
  EXPECT_TRUE(bad(R"({"parameters": {"hole.depth": {"values": [1]}}, "seed": -1})", "#/seed", "whole number"));
  EXPECT_TRUE(bad(R"({"parameters": {"hole.depth": {"values": [1]}}, "smaples": 3})", "#/smaples", "unknown"));
  EXPECT_TRUE(bad(R"({"parameters": {"hole.depth": {"range": [1, 5], "samples": 10000},
                                     "hole.radius": {"range": [1, 5], "samples": 10000}}})",
                  "#/parameters", "more than"));
}

TEST(Sweep, AGridWalksNestedLoopsWithTheFirstParameterSlowest) {
  const ModelDocument m = readModel(kExamples + "/bracket.json");
  const auto s = spec(R"({"parameters": {"hole_left.radius": {"range": [2, 4], "samples": 3},
                                         "hole_right.radius": {"values": [7, 9]}}})",
                      m);
  ASSERT_EQ(s.samples, 6u);
  const std::vector<std::vector<double>> expected = {{2, 7}, {2, 9}, {3, 7}, {3, 9}, {4, 7}, {4, 9}};
  for (std::size_t k = 0; k < 6; ++k)
    EXPECT_EQ(session::sampleValues(s, k), expected[k]) << k;
  // Evenly spaced with both ends exact; the top-level count where a range has none.
  const auto t = spec(R"({"parameters": {"hole_left.radius": {"range": [0.1, 0.7]}}, "samples": 7})", m);
  ASSERT_EQ(t.samples, 7u);
  EXPECT_EQ(session::sampleValues(t, 0)[0], 0.1);
  EXPECT_EQ(session::sampleValues(t, 6)[0], 0.7);
  EXPECT_NEAR(session::sampleValues(t, 3)[0], 0.4, 1e-15);
}

TEST(Sweep, RandomSamplesDependOnTheSeedAndTheirIndexAlone) {
  const ModelDocument m = readModel(kExamples + "/bracket.json");
  const auto s = spec(R"({"parameters": {"hole_left.radius": {"range": [2, 4]},
                                         "hole_right.radius": {"values": [7, 9, 11]}},
                          "method": "random", "samples": 200, "seed": 5})",
                      m);
  ASSERT_EQ(s.samples, 200u);
  std::set<double> seen;
  for (std::size_t k = 0; k < 200; ++k) {
    const auto v = session::sampleValues(s, k);
    EXPECT_EQ(v, session::sampleValues(s, k)); // the same sample whenever it is drawn, by whichever rank
    EXPECT_GE(v[0], 2);
    EXPECT_LE(v[0], 4);
    EXPECT_TRUE(v[1] == 7 || v[1] == 9 || v[1] == 11) << v[1];
    seen.insert(v[1]);
  }
  EXPECT_EQ(seen.size(), 3u);
  const auto other = spec(R"({"parameters": {"hole_left.radius": {"range": [2, 4]}}, "method": "random",
                              "samples": 3, "seed": 6})",
                          m);
  EXPECT_NE(session::sampleValues(other, 0)[0], session::sampleValues(s, 0)[0]);
}

// The issue's acceptance case: 24 depths of a blind hole in a 20 mm block
// are valid exactly below 20 (at 20 the bottom opens: a through hole).
TEST(Sweep, ABlindHoleIsValidExactlyBelowTheBlocksHeight) {
  const ModelDocument m = readModel(kExamples + "/blind_hole.json");
  const auto s = session::loadSweep(kExamples + "/sweeps/blind_hole_depths.json", m);
  ASSERT_EQ(s.samples, 24u);
  const auto answer = session::runSweep(m, s, {});
  ASSERT_TRUE(answer);
  const auto& samples = answer->at("samples");
  ASSERT_EQ(samples.size(), 24u);
  int valid = 0;
  for (std::size_t k = 0; k < 24; ++k) {
    const auto& x = samples[k];
    const double depth = x.at("params").at("hole.depth").get<double>();
    EXPECT_EQ(x.at("index").get<std::size_t>(), k);
    EXPECT_EQ(depth, 2.0 + static_cast<double>(k));
    EXPECT_EQ(x.at("valid").get<bool>(), depth < 20) << depth;
    if (depth >= 20) {
      ASSERT_FALSE(x.at("violations").empty());
      EXPECT_EQ(x.at("violations")[0].at("feature"), "hole");
    }
    EXPECT_GE(x.at("seconds").get<double>(), 0);
    valid += x.at("valid").get<bool>() ? 1 : 0;
  }
  EXPECT_EQ(valid, 18);
  EXPECT_DOUBLE_EQ(answer->at("valid_fraction").get<double>(), 18.0 / 24.0);
  // A share of the samples (an mpi4py script's): the same answers for them.
  const auto part = session::runSweep(m, s, {}, validity::spreadHere, {3, 17, 18, 23});
  ASSERT_TRUE(part);
  ASSERT_EQ(part->at("samples").size(), 4u);
  EXPECT_EQ(part->at("samples")[2].at("index"), 18);
  EXPECT_EQ(part->at("samples")[2].at("valid"), samples[18].at("valid"));
  EXPECT_EQ(part->at("samples")[2].at("violations"), samples[18].at("violations"));
  EXPECT_TRUE(throwsInputError(
      [&] {
        (void)session::runSweep(m, s, {}, validity::spreadHere, {3, 3});
      },
      "indices[1]", "increasing"));
  EXPECT_TRUE(throwsInputError([&] { (void)session::runSweep(m, s, {}, validity::spreadHere, {24}); }, "indices[0]",
                               "24 samples"));
}

/// Sample k's answer from a session of its own: the document with the
/// sample's values, checked from nothing.
nlohmann::ordered_json alone(const ModelDocument& m, const session::SweepSpec& s, std::size_t k) {
  ModelDocument doc = m;
  const auto v = session::sampleValues(s, k);
  for (std::size_t i = 0; i < s.axes.size(); ++i)
    for (auto& f : doc.features)
      if (f.id == s.axes[i].feature)
        for (auto& [name, value] : f.params)
          if (name == s.axes[i].parameter)
            value = v[i];
  session::SessionOptions o;
  o.hints = false;
  o.exactTier = false;
  session::Session fresh(doc, o);
  std::set<std::pair<std::string, std::string>> seen; // the answer lists (kind, feature) once each, sorted
  for (const auto& x : fresh.checkReport().violations)
    seen.emplace(validity::kindName(x.kind), x.feature);
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (const auto& [kind, feature] : seen)
    out.push_back({{"kind", kind}, {"feature", feature}});
  return out;
}

// One incremental session walks the samples; each answer is the one a
// fresh session gives on that sample's document (so however the samples
// are spread over ranks, the answer is the same).
TEST(Sweep, EachSampleAnswersAsAFreshSessionOnItsDocument) {
  for (const auto& [model, text] : std::vector<std::pair<std::string, std::string>>{
           {"bracket.json", R"({"parameters": {"hole_left.radius": {"values": [3, 5, 9]},
                                               "hole_right.radius": {"values": [5, 9]},
                                               "rib.thickness": {"values": [4, 12]}}})"},
           {"freeform_boss.json", R"({"parameters": {"boss.height": {"range": [4, 30], "samples": 5},
                                                     "hole.depth": {"values": [6, 14, 40]}}})"}}) {
    const ModelDocument m = readModel(kExamples + "/" + model);
    const auto s = spec(text, m);
    const auto answer = session::runSweep(m, s, {});
    ASSERT_TRUE(answer);
    int valid = 0;
    for (std::size_t k = 0; k < s.samples; ++k) {
      const auto& x = answer->at("samples")[k];
      nlohmann::ordered_json got = nlohmann::ordered_json::array();
      for (const auto& v : x.at("violations"))
        got.push_back({{"kind", v.at("kind")}, {"feature", v.at("feature").is_null() ? "" : v.at("feature")}});
      EXPECT_EQ(got, alone(m, s, k)) << model << " sample " << k;
      EXPECT_EQ(x.at("valid").get<bool>(), got.empty());
      valid += got.empty() ? 1 : 0;
    }
    EXPECT_GT(valid, 0) << model; // both answers occur: the comparison can fail either way
    EXPECT_LT(valid, static_cast<int>(s.samples)) << model;
  }
}

// From an invalid model (the hole through the block) the untouched
// violations count in every sample: the samples that leave the depth
// alone stay invalid, those that set a blind depth are valid.
TEST(Sweep, FromAnInvalidModelEverySampleIsCheckedWhole) {
  ModelDocument m = readModel(kExamples + "/blind_hole.json");
  for (auto& [name, value] : m.features[1].params)
    if (name == "depth")
      value = 25;
  // Axes in the order of their names (JSON objects have none): depth, then radius.
  const auto s = spec(R"({"parameters": {"hole.radius": {"values": [2, 3]}, "hole.depth": {"values": [10, 25]}}})", m);
  ASSERT_EQ(s.axes[0].key(), "hole.depth");
  const auto answer = session::runSweep(m, s, {});
  ASSERT_TRUE(answer);
  const std::vector<bool> expected = {true, true, false, false};
  for (std::size_t k = 0; k < 4; ++k) {
    const auto& x = answer->at("samples")[k];
    EXPECT_EQ(x.at("valid").get<bool>(), expected[k]) << k;
    nlohmann::ordered_json got = nlohmann::ordered_json::array();
    for (const auto& v : x.at("violations"))
      got.push_back({{"kind", v.at("kind")}, {"feature", v.at("feature")}});
    EXPECT_EQ(got, alone(m, s, k)) << k;
  }
}

// A violation leaves a process as text and comes back the same.
TEST(Sweep, AViolationSurvivesItsTextRoundTrip) {
  validity::Violation v = validity::makeViolation(validity::ViolationKind::VolumeClearance,
                                                  validity::Stage::Interaction, validity::Verdict::exact("seen"));
  v.feature = "rib";
  v.className = "Rib";
  v.faces = {"top", "side"};
  v.cells = {3, 7};
  v.bbox = nurbs::Box3{{0.1, 0.2, 0.3}, {1.0 / 3.0, 2, 3}};
  v.location = nurbs::Vec3(0.1 + 0.2, -1e-300, 5);
  v.constraints = {"c1"};
  v.message = "too close";
  validity::Hint h;
  h.action = "set_parameter";
  h.feature = "rib";
  h.parameter = "thickness";
  h.interval = std::make_pair(2.0000000000000004, 7.5);
  v.hints.push_back(h);
  const auto text = validity::toJson(v).dump();
  const auto back = validity::violationFromJson(nlohmann::ordered_json::parse(text));
  EXPECT_EQ(validity::toJson(back).dump(), text);
  EXPECT_EQ(back.location->x(), 0.1 + 0.2);
  EXPECT_EQ(back.hints[0].interval->first, 2.0000000000000004);
  EXPECT_THROW(validity::violationFromJson(nlohmann::ordered_json::parse(R"({"kind": "wobble"})")),
               std::invalid_argument);
}

// Class validation through a spread in chunks of three, out of order, gives
// the answer of one process.
TEST(Sweep, ClassValidationIsTheSameHoweverItsSamplesAreSpread) {
  const ModelDocument lib = readModel(kExamples + "/classes/standard.json");
  const auto one = validity::validateClass(lib, "ThroughHole", 16, 3);
  const validity::Spread chunks = [](std::size_t n, const validity::ChunkWork& work) {
    std::vector<std::string> out(n);
    for (std::size_t b = (n - 1) / 3 * 3;; b -= 3) { // the last chunk first
      const auto part = work(b, std::min(n, b + 3));
      std::copy(part.begin(), part.end(), out.begin() + static_cast<std::ptrdiff_t>(b));
      if (b == 0)
        break;
    }
    return std::optional<std::vector<std::string>>(std::move(out));
  };
  const auto spread = validity::validateClass(lib, "ThroughHole", 16, 3, chunks);
  ASSERT_TRUE(spread);
  EXPECT_EQ(validity::toJson(*spread).dump(), validity::toJson(one).dump());
  const validity::Spread elsewhere = [](std::size_t, const validity::ChunkWork&) {
    return std::optional<std::vector<std::string>>();
  };
  EXPECT_FALSE(validity::validateClass(lib, "ThroughHole", 4, 3, elsewhere));
}

} // namespace
} // namespace semform
