#include "semform/kernel/json_reader.h"
#include "test_util.h"

using namespace semform;
using semform::test::throwsInputError;

TEST(JsonReader, StrictParsing) {
  EXPECT_NO_THROW(parseJsonText(R"({"a": [1, 2, {"b": true}]})", "f.json"));
  EXPECT_TRUE(
      throwsInputError([] { parseJsonText(R"({"a": 1, "a": 2})", "f.json"); }, "f.json#/a", "duplicate key 'a'"));
  EXPECT_TRUE(throwsInputError([] { parseJsonText(R"({"x": [1, {"b": 1, "b": 2}]})", "f.json"); }, "f.json#/x/1/b",
                               "duplicate"));
  EXPECT_TRUE(throwsInputError([] { parseJsonText("{\"a\":\n [1,\n 2,,]}", "f.json"); }, "f.json", "line 3"));
  EXPECT_TRUE(throwsInputError([] { parseJsonText(R"({"a": 1e999})", "f.json"); }, "f.json#/a", "number overflow"));
  std::string deep;
  for (int i = 0; i < 70; ++i)
    deep += "[";
  for (int i = 0; i < 70; ++i)
    deep += "]";
  EXPECT_TRUE(throwsInputError([&] { parseJsonText(deep, "f.json"); }, "f.json", "deeper than 64"));
  JsonLimits small;
  small.maxBytes = 10;
  EXPECT_TRUE(throwsInputError([&] { parseJsonText(R"({"a": [1, 2, 3, 4]})", "f.json", small); }, "f.json", "limit"));
  EXPECT_TRUE(throwsInputError([] { readJsonFile("/nonexistent/x.json"); }, "/nonexistent/x.json", "cannot open"));
}

TEST(JsonReader, TypedViewsNameThePointer) {
  const auto j = parseJsonText(R"({"p": [1, 2], "n": "x", "o": {"k": 1, "typo": 2}, "a/b": 1})", "m.json");
  const JsonView v(j, "m.json");
  EXPECT_TRUE(throwsInputError([&] { v["p"].vec3(); }, "m.json#/p", "[x, y, z]"));
  EXPECT_TRUE(throwsInputError([&] { v["n"].number(); }, "m.json#/n", "expected a number"));
  EXPECT_TRUE(throwsInputError([&] { v["o"].expectObject({"k"}); }, "m.json#/o/typo", "unknown field 'typo'"));
  EXPECT_TRUE(throwsInputError([&] { v["missing"]; }, "m.json#/", "missing required field 'missing'"));
  EXPECT_TRUE(throwsInputError([&] { v["a/b"].string(); }, "m.json#/a~1b", "expected a string"));
  EXPECT_EQ(itemToPointer("weights[2]"), "/weights/2");
  EXPECT_EQ(itemToPointer("control_points[1][0]"), "/control_points/1/0");
  EXPECT_EQ(itemToPointer("[3]"), "/3");
}
