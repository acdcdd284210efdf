// JsonWriter against nlohmann's dump(): byte-identical text on random
// documents (fixed seed), compact and indented.

#include "semform/kernel/json_writer.h"

#include <cmath>
#include <gtest/gtest.h>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>

namespace semform {
namespace {

using json = nlohmann::ordered_json;

/// A random value written to both (the same content, the same order).
void randomValue(std::mt19937_64& rng, json& j, JsonWriter& w, int depth) {
  static const std::vector<std::string> strings = {"",
                                                   "base",
                                                   "rod17.side",
                                                   "a \"quoted\" id",
                                                   "back\\slash",
                                                   "tab\there",
                                                   "line\nbreak",
                                                   "\x01\x1f",
                                                   "caf\xc3\xa9",
                                                   "\xe2\x88\x85 empty set",
                                                   "/~ pointer chars"};
  static const std::vector<double> doubles = {0.0,
                                              -0.0,
                                              1.0,
                                              -2.5,
                                              0.1,
                                              1e-5,
                                              1.5e-7,
                                              123456789012345678.0,
                                              1e20,
                                              1e308,
                                              std::numeric_limits<double>::denorm_min(),
                                              std::numeric_limits<double>::max(),
                                              0.125 * 0.125 * 0.125,
                                              2.0 / 3.0};
  std::uniform_int_distribution<int> kind(0, depth > 3 ? 5 : 7);
  switch (kind(rng)) {
  case 0: j = nullptr, w.null(); break;
  case 1: {
    const bool b = rng() % 2 == 1;
    j = b, w.value(b);
    break;
  }
  case 2: {
    const auto v = static_cast<std::int64_t>(rng() % 2000001) - 1000000;
    j = v, w.value(v);
    break;
  }
  case 3: {
    const double v = rng() % 3 == 0 ? doubles[rng() % doubles.size()]
                                    : std::ldexp(std::uniform_real_distribution<double>(-1, 1)(rng),
                                                 static_cast<int>(rng() % 80) - 40);
    j = v, w.value(v);
    break;
  }
  case 4:
  case 5: {
    const std::string& s = strings[rng() % strings.size()];
    j = s, w.value(s);
    break;
  }
  case 6: {
    j = json::array();
    w.beginArray();
    const int n = static_cast<int>(rng() % 5);
    for (int k = 0; k < n; ++k)
      randomValue(rng, j.emplace_back(), w, depth + 1);
    w.endArray();
    break;
  }
  default: {
    j = json::object();
    w.beginObject();
    const int n = static_cast<int>(rng() % 5);
    for (int k = 0; k < n; ++k) {
      const std::string key = strings[rng() % strings.size()] + std::to_string(k); // distinct keys
      w.key(key);
      randomValue(rng, j[key], w, depth + 1);
    }
    w.endObject();
  }
  }
}

TEST(JsonWriter, WritesWhatDumpPrintsForRandomDocuments) {
  std::mt19937_64 rng(20261220);
  for (int doc = 0; doc < 400; ++doc)
    for (const int indent : {-1, 2, 4}) {
      std::mt19937_64 r = rng; // the same document for each indent
      json j;
      JsonWriter w(indent);
      randomValue(r, j, w, 0);
      ASSERT_EQ(w.text(), j.dump(indent)) << "document " << doc << ", indent " << indent;
      EXPECT_TRUE(w.nonFinite().empty());
      if (indent == 4)
        rng = r;
    }
}

TEST(JsonWriter, NamesTheFirstNonFiniteNumberAndWritesNull) {
  JsonWriter w(2);
  w.beginObject().key("cells").beginArray();
  w.beginObject().key("volume").value(1.0).endObject();
  w.beginObject().key("a/b").value(std::numeric_limits<double>::quiet_NaN()).endObject();
  w.beginObject().key("volume").value(std::numeric_limits<double>::infinity()).endObject();
  w.endArray().endObject();
  EXPECT_EQ(w.nonFinite(), "/cells/1/a~1b");
  const json back = json::parse(w.text());
  EXPECT_TRUE(back["cells"][1]["a/b"].is_null());
  EXPECT_TRUE(back["cells"][2]["volume"].is_null());
  const InputError e = nonFiniteResult(w.nonFinite());
  EXPECT_EQ(e.item(), "result#/cells/1/a~1b");
}

TEST(JsonWriter, RefusesInvalidUtf8AsDumpDoes) {
  JsonWriter w;
  w.beginArray();
  EXPECT_THROW(w.value(std::string("bad \xff byte")), nlohmann::json::type_error);
  EXPECT_THROW(json(std::string("bad \xff byte")).dump(), nlohmann::json::type_error);
}

} // namespace
} // namespace semform
