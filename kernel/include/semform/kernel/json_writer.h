#pragma once

#include "semform/nurbs/error.h"

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace semform {

/// Receives a JSON document value by value, in document order: what the
/// writers of result documents (Session::writeCells) write to, so that one
/// piece of code makes the document whatever it becomes — text
/// (JsonWriter) or, in the Python module, the dicts and lists themselves.
class DocumentSink {
public:
  virtual ~DocumentSink() = default;
  virtual DocumentSink& beginObject() = 0;
  virtual DocumentSink& endObject() = 0;
  virtual DocumentSink& beginArray() = 0;
  virtual DocumentSink& endArray() = 0;
  /// The next member's key (inside an object; the value follows).
  virtual DocumentSink& key(std::string_view k) = 0;
  virtual DocumentSink& value(double v) = 0;
  virtual DocumentSink& value(std::int64_t v) = 0;
  virtual DocumentSink& value(std::size_t v) = 0;
  virtual DocumentSink& value(bool v) = 0;
  virtual DocumentSink& value(std::string_view s) = 0;
  virtual DocumentSink& null() = 0;
  DocumentSink& value(int v) { return value(static_cast<std::int64_t>(v)); }
  DocumentSink& value(const char* s) { return value(std::string_view(s)); }
  DocumentSink& value(const std::string& s) { return value(std::string_view(s)); }
};

/// Writes a JSON document straight to text, exactly as nlohmann's
/// ordered_json would print the same values with dump(indent) — indent < 0
/// compact, else that many spaces per level — without building the
/// document first.
///
/// Why by hand: nlohmann::json has no streaming writer (its SAX interface
/// reads), and a document built node by node and then dumped costs ten
/// times the writing: a 100-rod model's `cells` document took 40 M
/// instructions per edit that way, a third of the whole edit's cells().
/// Numbers use nlohmann's own shortest-round-trip formatting; strings that
/// need more than escaping quotes and backslashes go through nlohmann's
/// serializer, so the text is byte-identical to dump() (a test holds the
/// two equal on random documents).
///
/// A number that is not finite is written as null, as dump() does, and the
/// JSON pointer of the first one is kept (nonFinite()), for callers that
/// refuse such results.
class JsonWriter final : public DocumentSink {
public:
  explicit JsonWriter(int indent = -1);

  using DocumentSink::value;
  JsonWriter& beginObject() override;
  JsonWriter& endObject() override;
  JsonWriter& beginArray() override;
  JsonWriter& endArray() override;
  JsonWriter& key(std::string_view k) override;
  JsonWriter& value(double v) override;
  JsonWriter& value(std::int64_t v) override;
  JsonWriter& value(std::size_t v) override;
  JsonWriter& value(bool v) override;
  JsonWriter& value(std::string_view s) override;
  JsonWriter& null() override;

  /// The text so far (complete once every container is closed).
  const std::string& text() const { return out_; }
  std::string take() { return std::move(out_); }
  /// The JSON pointer of the first non-finite number written ("" if none;
  /// "/" for a bare top-level number).
  const std::string& nonFinite() const { return nonFinite_; }

private:
  struct Level {
    bool object = false;
    std::size_t count = 0; ///< members or elements so far
    /// Where the current member's key stands in the text, quoted (read
    /// back only for nonFinite: a copy per key cost more than the writing).
    std::size_t keyAt = 0, keyLength = 0;
  };
  /// Separator and indentation before a value (none right after a key).
  void element();
  void newline(std::size_t depth);
  void close(char bracket);
  std::string pointer() const;

  std::string out_;
  int indent_;
  std::vector<Level> levels_;
  bool afterKey_ = false;
  std::string nonFinite_;
};

/// The error for a result document holding a number that is not finite at
/// `pointer` (item `result#pointer`): the CLI and the Python module refuse
/// such results rather than print null.
InputError nonFiniteResult(const std::string& pointer);

/// The JSON pointer of the first number in `j` that is not finite ("" when
/// every number is): nlohmann would print it as null.
std::string firstNonFinite(const nlohmann::ordered_json& j);
/// j.dump(indent), refusing (nonFiniteResult) a document holding a number
/// that is not finite: every writer of a result (the CLI, the server, the
/// Python module) goes through this or JsonWriter.
std::string dumpFinite(const nlohmann::ordered_json& j, int indent = -1);

} // namespace semform
