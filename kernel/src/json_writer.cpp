#include "semform/kernel/json_writer.h"

#include "semform/kernel/json_reader.h"

#include <charconv>
#include <cmath>
#include <nlohmann/json.hpp>

namespace semform {

namespace {

/// Whether dump() would print s between quotes as it is (no escapes, and
/// nothing its UTF-8 check could refuse).
bool plain(std::string_view s) {
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u >= 0x80 || c == '"' || c == '\\')
      return false;
  }
  return true;
}

void quoted(std::string& out, std::string_view s) {
  if (plain(s)) {
    out += '"';
    out.append(s);
    out += '"';
    return;
  }
  // Escapes and UTF-8 (checked, refused as dump() refuses it) by nlohmann itself.
  out += nlohmann::ordered_json(std::string(s)).dump();
}

} // namespace

JsonWriter::JsonWriter(int indent) : indent_(indent) {
  out_.reserve(4096);
}

void JsonWriter::newline(std::size_t depth) {
  out_ += '\n';
  out_.append(depth * static_cast<std::size_t>(indent_), ' ');
}

void JsonWriter::element() {
  if (afterKey_) {
    afterKey_ = false;
    return;
  }
  if (levels_.empty())
    return;
  Level& l = levels_.back();
  if (l.count++ > 0)
    out_ += ',';
  if (indent_ >= 0)
    newline(levels_.size());
}

JsonWriter& JsonWriter::beginObject() {
  element();
  out_ += '{';
  levels_.push_back({true, 0, 0, 0});
  return *this;
}

JsonWriter& JsonWriter::beginArray() {
  element();
  out_ += '[';
  levels_.push_back({false, 0, 0, 0});
  return *this;
}

void JsonWriter::close(char bracket) {
  const bool any = levels_.back().count > 0;
  levels_.pop_back();
  if (any && indent_ >= 0)
    newline(levels_.size());
  out_ += bracket;
}

JsonWriter& JsonWriter::endObject() {
  close('}');
  return *this;
}

JsonWriter& JsonWriter::endArray() {
  close(']');
  return *this;
}

JsonWriter& JsonWriter::key(std::string_view k) {
  element();
  Level& l = levels_.back();
  l.keyAt = out_.size();
  quoted(out_, k);
  l.keyLength = out_.size() - l.keyAt;
  out_ += indent_ >= 0 ? ": " : ":";
  afterKey_ = true;
  return *this;
}

std::string JsonWriter::pointer() const {
  if (levels_.empty())
    return "/";
  std::string p;
  for (const Level& l : levels_)
    p +=
        "/" + (l.object ? jsonPointerEscape(nlohmann::json::parse(out_.substr(l.keyAt, l.keyLength)).get<std::string>())
                        : std::to_string(l.count - 1));
  return p;
}

JsonWriter& JsonWriter::value(double v) {
  element();
  if (!std::isfinite(v)) {
    if (nonFinite_.empty())
      nonFinite_ = pointer();
    out_ += "null";
    return *this;
  }
  char buf[64];
  out_.append(buf, nlohmann::detail::to_chars(buf, buf + sizeof buf, v));
  return *this;
}

JsonWriter& JsonWriter::value(std::int64_t v) {
  element();
  char buf[24];
  out_.append(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
  return *this;
}

JsonWriter& JsonWriter::value(std::size_t v) {
  element();
  char buf[24];
  out_.append(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
  return *this;
}

JsonWriter& JsonWriter::value(bool v) {
  element();
  out_ += v ? "true" : "false";
  return *this;
}

JsonWriter& JsonWriter::value(std::string_view s) {
  element();
  quoted(out_, s);
  return *this;
}

JsonWriter& JsonWriter::null() {
  element();
  out_ += "null";
  return *this;
}

InputError nonFiniteResult(const std::string& pointer) {
  return InputError("result#" + pointer, "the value is not a finite number: the input's numbers (weights, "
                                         "coordinates, knot spacing) are too extreme to evaluate in double precision");
}

namespace {
std::string firstNonFiniteAt(const nlohmann::ordered_json& j, const std::string& at) {
  if (j.is_number_float())
    return std::isfinite(j.get<double>()) ? "" : (at.empty() ? "/" : at);
  if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i)
      if (auto p = firstNonFiniteAt(j[i], at + "/" + std::to_string(i)); !p.empty())
        return p;
  } else if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it)
      if (auto p = firstNonFiniteAt(it.value(), at + "/" + jsonPointerEscape(it.key())); !p.empty())
        return p;
  }
  return "";
}
} // namespace

std::string firstNonFinite(const nlohmann::ordered_json& j) {
  return firstNonFiniteAt(j, "");
}

std::string dumpFinite(const nlohmann::ordered_json& j, int indent) {
  if (const std::string at = firstNonFinite(j); !at.empty())
    throw nonFiniteResult(at);
  return j.dump(indent);
}

} // namespace semform
