// Input built to break the readers (issue 31): expressions nested past any
// stack, include graphs that multiply, paths with NUL bytes, operation lists
// whose later operations are bad. Each was a crash, a hang or a silent
// wrong answer before; each is now a clear error naming the place.

#include "semform/kernel/expression.h"
#include "semform/kernel/feature_model.h"
#include "semform/kernel/json_reader.h"
#include "test_util.h"

#include <filesystem>
#include <fstream>
#include <unistd.h>

using namespace semform;
using semform::test::throwsInputError;

namespace {
namespace fs = std::filesystem;
const std::string kExamples = std::string(SEMFORM_SOURCE_DIR) + "/examples";

std::string nested(int depth, const std::string& open, const std::string& inner, const std::string& close) {
  std::string s;
  for (int i = 0; i < depth; ++i)
    s += open;
  s += inner;
  for (int i = 0; i < depth; ++i)
    s += close;
  return s;
}

/// A fresh folder for one test's files, removed with it.
struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& name)
      : path(fs::temp_directory_path() / (name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
};
} // namespace

TEST(HostileInput, ExpressionsNestedPastTheLimitAreRefusedNotACrash) {
  // At the limit: parsed and evaluated (brackets, signs and powers all count).
  EXPECT_DOUBLE_EQ(Expression::parse(nested(kMaxExpressionDepth - 1, "(", "2", ")"), nullptr).evaluate(nullptr), 2);
  EXPECT_DOUBLE_EQ(Expression::parse(nested(kMaxExpressionDepth - 1, "-", "3", ""), nullptr).evaluate(nullptr), -3);
  // Past it, however deep (15 000 brackets overflowed the stack before).
  for (const int depth : {kMaxExpressionDepth + 1, 15000, 200000}) {
    EXPECT_TRUE(throwsInputError([&] { Expression::parse(nested(depth, "(", "1", ")"), nullptr, "relation"); },
                                 "relation", "nesting is deeper than 64 levels"));
    EXPECT_TRUE(throwsInputError([&] { Expression::parse(nested(depth, "-", "1", ""), nullptr, "value"); }, "value",
                                 "deeper than 64"));
    EXPECT_TRUE(throwsInputError([&] { Expression::parse(nested(depth, "2^", "2", ""), nullptr, "value"); }, "value",
                                 "deeper than 64"));
    EXPECT_TRUE(throwsInputError([&] { Relation::parse(nested(depth, "(", "1", ")") + " == 1", nullptr, "r"); }, "r",
                                 "deeper than 64"));
  }
}

TEST(HostileInput, AModelConstraintNestedTooDeepNamesItsPointer) {
  const std::string relation = nested(20000, "(", "boss.height", ")") + " == 10";
  nlohmann::json doc = nlohmann::json::parse(std::ifstream(kExamples + "/freeform_boss.json"));
  doc["model_constraints"] = {{{"id", "deep"}, {"relation", relation}}};
  EXPECT_TRUE(throwsInputError([&] { parseModel(doc.dump(), kExamples + "/deep.json"); },
                               "deep.json#/model_constraints/0", "deeper than 64"));
}

TEST(HostileInput, IncludesAreReadOncePerFileWhateverTheGraph) {
  // Each library includes the next one twice (no cycle): 2^22 paths to the
  // last, which took minutes when every path was read again.
  TempDir dir("semform_include_diamonds");
  const int levels = 22;
  for (int k = 0; k < levels; ++k) {
    const std::string next = "lib" + std::to_string(k + 1) + ".json";
    std::ofstream(dir.path / ("lib" + std::to_string(k) + ".json"))
        << R"({"semform": 1, "include": [")" << next << R"(", ")" << next << R"("], "classes": {}})";
  }
  fs::copy_file(kExamples + "/classes/standard.json", dir.path / ("lib" + std::to_string(levels) + ".json"));
  nlohmann::json doc = nlohmann::json::parse(std::ifstream(kExamples + "/freeform_boss.json"));
  doc["include"] = {"lib0.json"};
  std::ofstream(dir.path / "m.json") << doc.dump();
  const ModelDocument m = readModel((dir.path / "m.json").string());
  // No timed assertion (benchmarks time things); the classes arrived whole.
  EXPECT_NE(m.findClass("Block"), nullptr);
  EXPECT_EQ(m.features.size(), 3u);
  // The same class from two different files is still a conflict.
  fs::copy_file(dir.path / ("lib" + std::to_string(levels) + ".json"), dir.path / "copy.json");
  doc["include"] = {"lib0.json", "copy.json"};
  std::ofstream(dir.path / "m2.json") << doc.dump();
  EXPECT_TRUE(
      throwsInputError([&] { readModel((dir.path / "m2.json").string()); }, "m2.json#/include/1", "defined twice"));
}

TEST(HostileInput, IncludeDepthAndTotalSizeAreBounded) {
  TempDir dir("semform_include_chain");
  const int levels = 80;
  for (int k = 0; k < levels; ++k)
    std::ofstream(dir.path / ("c" + std::to_string(k) + ".json"))
        << R"({"semform": 1, "include": ["c)" << k + 1 << R"(.json"], "classes": {}})";
  std::ofstream(dir.path / ("c" + std::to_string(levels) + ".json")) << R"({"semform": 1, "classes": {}})";
  std::ofstream(dir.path / "m.json") << R"({"semform": 1, "include": ["c0.json"], "features": []})";
  EXPECT_TRUE(throwsInputError([&] { readModel((dir.path / "m.json").string()); }, "/include/0",
                               "nested deeper than 64 levels"));
  // Many small files that together pass the one-document limit.
  JsonLimits small;
  small.maxBytes = 4096;
  std::string list;
  for (int k = 0; k < 40; ++k) {
    std::ofstream(dir.path / ("s" + std::to_string(k) + ".json"))
        << R"({"semform": 1, "classes": {}})" << std::string(200, ' ');
    list += (k ? ", " : "") + std::string("\"s") + std::to_string(k) + ".json\"";
  }
  std::ofstream(dir.path / "many.json") << R"({"semform": 1, "include": [)" << list << R"(], "features": []})";
  EXPECT_TRUE(
      throwsInputError([&] { readModel((dir.path / "many.json").string(), small); }, "many.json#/include/", "in all"));
}

TEST(HostileInput, PathsWithANulByteAreRefusedNotCut) {
  const std::string path = kExamples + "/freeform_boss.json" + std::string(1, '\0') + ".does-not-exist";
  EXPECT_TRUE(throwsInputError([&] { readModel(path); }, "freeform_boss.json\\0.does-not-exist", "NUL byte"));
  TempDir dir("semform_nul_write");
  const ModelDocument m = readModel(kExamples + "/freeform_boss.json");
  const std::string out = (dir.path / "out.json").string() + std::string(1, '\0') + ".bak";
  EXPECT_TRUE(throwsInputError([&] { writeModel(m, out); }, "out.json\\0.bak", "NUL byte"));
  EXPECT_FALSE(fs::exists(dir.path / "out.json")); // nothing written under the cut name
  EXPECT_TRUE(throwsInputError([&] { writeModel(m, ""); }, "path", "empty"));
}

TEST(HostileInput, AnOperationListIsValidatedWholeBeforeAnythingIsApplied) {
  const ModelDocument doc = readModel(kExamples + "/freeform_boss.json");
  const auto ops = [](const std::string& second) {
    return parseOperations(
        nlohmann::json::parse(R"([{"op": "modify", "feature": "boss", "params": {"height": 9}}, )" + second + "]"),
        "ops.json");
  };
  struct Bad {
    const char* op;
    const char* item;
    const char* text;
  };
  const Bad bad[] = {
      {R"({"op": "modify", "feature": "boss", "params": {"hieght": 9}})", "ops.json#/1/params/hieght",
       "no parameter 'hieght'"},
      {R"({"op": "modify", "feature": "bos", "params": {"height": 9}})", "ops.json#/1/feature", "unknown feature"},
      {R"({"op": "remove", "feature": "nope"})", "ops.json#/1/feature", "unknown feature"},
      {R"({"op": "add", "feature": {"id": "r", "class": "Ribb", "attach": {"to": "base.top", "at": [1, 1, 20]}}})",
       "ops.json#/1/feature/class", "unknown class"},
      {R"({"op": "add", "feature": {"id": "r", "class": "Rib", "attach": {"to": "base.tpo", "at": [1, 1, 20]}}})",
       "ops.json#/1/feature/attach/to", "no face"},
      {R"({"op": "add", "feature": {"id": "boss", "class": "Rib", "attach": {"to": "base.top", "at": [1, 1, 20]}}})",
       "ops.json#/1/feature/id", "duplicate feature id"},
      {R"({"op": "add_constraint", "constraint": {"id": "c", "relation": "boss.hieght == 3"}})",
       "ops.json#/1/constraint", "unknown name"},
      {R"({"op": "add_constraint", "constraint": {"id": "c", "distance": ["boss.nope", "base.o"], "value": 1}})",
       "ops.json#/1/constraint", "no point"},
      {R"({"op": "remove_constraint", "constraint": "none"})", "ops.json#/1/constraint", "unknown model constraint"},
      {R"({"op": "add", "feature": {"id": "r", "class": "Rib", "params": {"lenght": 3}, "attach": {"to": "base.top", "at": [1, 1, 20]}}})",
       "ops.json#/1/feature/params/lenght", "no parameter"},
  };
  for (const Bad& b : bad) {
    SCOPED_TRACE(b.op);
    EXPECT_TRUE(throwsInputError([&] { validateOperations(doc, ops(b.op)); }, b.item, b.text));
  }
  // Later operations see the earlier ones: a feature the list adds can be modified, one it removes cannot.
  EXPECT_NO_THROW(validateOperations(
      doc,
      ops(R"({"op": "add", "feature": {"id": "rib", "class": "Rib", "attach": {"to": "base.top", "at": [10, 5, 20]}}},
                  {"op": "modify", "feature": "rib", "params": {"height": 4}})")));
  EXPECT_TRUE(throwsInputError(
      [&] {
        validateOperations(doc, ops(R"({"op": "remove", "feature": "hole"}, {"op": "modify", "feature": "hole",
                                        "params": {"depth": 4}})"));
      },
      "ops.json#/2/feature", "unknown feature 'hole'"));
}
