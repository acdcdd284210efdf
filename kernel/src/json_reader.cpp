#include "semform/kernel/json_reader.h"

#include "semform/nurbs/atomic_write.h"
#include "semform/nurbs/suggest.h"

#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace semform {

using nlohmann::json;

std::string jsonPointerEscape(const std::string& key) {
  std::string out;
  for (char c : key) {
    if (c == '~')
      out += "~0";
    else if (c == '/')
      out += "~1";
    else
      out += c;
  }
  return out;
}

std::string itemToPointer(const std::string& item) {
  std::string out = (!item.empty() && item[0] == '[') ? "" : "/";
  for (char c : item) {
    if (c == '[')
      out += '/';
    else if (c != ']')
      out += c;
  }
  return out;
}

namespace {

/// SAX handler building the DOM while enforcing the strict rules that
/// nlohmann's own DOM parser does not (duplicate keys, depth, finiteness).
/// Written here because the library offers no duplicate-key check.
class StrictSax {
public:
  StrictSax(const std::string& file, const std::string& text, int maxDepth)
      : file_(file), text_(text), maxDepth_(maxDepth) {}

  json result;

  bool null() { return put(json(nullptr)); }
  bool boolean(bool b) { return put(json(b)); }
  bool number_integer(json::number_integer_t v) { return put(json(v)); }
  bool number_unsigned(json::number_unsigned_t v) { return put(json(v)); }
  bool number_float(json::number_float_t v, const std::string&) {
    if (!std::isfinite(v))
      fail(pointer(), "number is not finite (out of the double range)");
    return put(json(v));
  }
  bool string(std::string& s) { return put(json(s)); }
  bool binary(json::binary_t&) { fail(pointer(), "binary values are not allowed"); }
  bool start_object(std::size_t) {
    push(json::object());
    return true;
  }
  bool key(std::string& k) {
    json& obj = *stack_.back().value;
    if (obj.contains(k))
      fail(pointer() + "/" + jsonPointerEscape(k), "duplicate key '" + k + "'");
    stack_.back().key = k;
    return true;
  }
  bool end_object() {
    stack_.pop_back();
    return true;
  }
  bool start_array(std::size_t) {
    push(json::array());
    return true;
  }
  bool end_array() {
    stack_.pop_back();
    return true;
  }
  bool parse_error(std::size_t pos, const std::string&, const nlohmann::detail::exception& ex) {
    // Line and column of the byte position.
    std::size_t line = 1, col = 1;
    for (std::size_t i = 0; i + 1 < pos && i < text_.size(); ++i) {
      if (text_[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    std::string what = ex.what();
    const auto p = what.find("syntax error");
    if (p != std::string::npos)
      what = what.substr(p);
    fail(pointer(), "invalid JSON at line " + std::to_string(line) + ", column " + std::to_string(col) + ": " + what);
  }

private:
  struct Frame {
    json* value;
    std::string key;
  };

  [[noreturn]] void fail(const std::string& ptr, const std::string& msg) const { throw DocumentError(file_, ptr, msg); }

  std::string pointer() const {
    std::string p;
    for (const auto& f : stack_) {
      const bool last = &f == &stack_.back();
      if (f.value->is_object()) {
        if (!f.key.empty() || !last)
          p += "/" + jsonPointerEscape(f.key);
      } else if (f.value->is_array()) {
        // The element being parsed: for an enclosing array it is already
        // pushed (its last element); for the innermost it is the next one.
        p += "/" + std::to_string(f.value->size() - (last ? 0 : 1));
      }
    }
    return p;
  }

  bool put(json v) {
    if (stack_.empty()) {
      result = std::move(v);
      return true;
    }
    json& parent = *stack_.back().value;
    if (parent.is_object())
      parent[stack_.back().key] = std::move(v);
    else
      parent.push_back(std::move(v));
    return true;
  }

  void push(json v) {
    if (static_cast<int>(stack_.size()) >= maxDepth_)
      fail(pointer(), "nesting is deeper than " + std::to_string(maxDepth_) + " levels");
    json* slot;
    if (stack_.empty()) {
      result = std::move(v);
      slot = &result;
    } else {
      json& parent = *stack_.back().value;
      if (parent.is_object()) {
        parent[stack_.back().key] = std::move(v);
        slot = &parent[stack_.back().key];
      } else {
        parent.push_back(std::move(v));
        slot = &parent.back();
      }
    }
    stack_.push_back({slot, ""});
  }

  const std::string& file_;
  const std::string& text_;
  int maxDepth_;
  std::vector<Frame> stack_;
};

std::string typeName(const json& j) {
  switch (j.type()) {
  case json::value_t::null: return "null";
  case json::value_t::object: return "an object";
  case json::value_t::array: return "an array";
  case json::value_t::string: return "a string";
  case json::value_t::boolean: return "a boolean";
  case json::value_t::number_integer:
  case json::value_t::number_unsigned:
  case json::value_t::number_float: return "a number";
  default: return "an unsupported value";
  }
}

} // namespace

json parseJsonText(const std::string& text, const std::string& file, const JsonLimits& limits) {
  if (text.size() > limits.maxBytes)
    throw DocumentError(file, "",
                        "the document is " + std::to_string(text.size()) + " bytes, more than the limit of " +
                            std::to_string(limits.maxBytes) + limits.reason);
  StrictSax sax(file, text, limits.maxDepth);
  json::sax_parse(text, &sax, json::input_format_t::json, true);
  return std::move(sax.result);
}

json readJsonFile(const std::string& path, const JsonLimits& limits) {
  // Regular files only, read through a bounded reader: a device or a FIFO
  // (/dev/zero, a pipe nobody writes to) would otherwise be read until
  // memory runs out or block forever, and a stated size can be wrong
  // (/proc files say 0).
  namespace fs = std::filesystem;
  requireValidPath(path);
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec)
    throw DocumentError(path, "", "cannot open the file: " + ec.message());
  if (fs::is_directory(st))
    throw DocumentError(path, "", "cannot open the file: it is a directory, not a file");
  if (!fs::is_regular_file(st))
    throw DocumentError(path, "",
                        std::string("cannot open the file: it is ") +
                            (fs::is_fifo(st)                                      ? "a FIFO (pipe)"
                             : fs::is_character_file(st) || fs::is_block_file(st) ? "a device"
                             : fs::is_socket(st)                                  ? "a socket"
                                                                                  : "not a regular file") +
                            "; semform reads regular files only");
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw DocumentError(path, "",
                        std::string("cannot open the file: ") + (errno ? std::strerror(errno) : "unknown reason"));
  const auto tooLarge = [&](const std::string& size) {
    return DocumentError(path, "",
                         "the file is " + size + " bytes, more than the limit of " + std::to_string(limits.maxBytes) +
                             limits.reason);
  };
  const std::uintmax_t stated = fs::file_size(path, ec);
  if (!ec && stated > limits.maxBytes)
    throw tooLarge(std::to_string(stated));
  std::string text;
  std::array<char, 1 << 16> buf;
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    text.append(buf.data(), static_cast<std::size_t>(in.gcount()));
    if (text.size() > limits.maxBytes)
      throw tooLarge("more than " + std::to_string(limits.maxBytes));
  }
  if (in.bad())
    throw DocumentError(path, "", "reading the file failed");
  return parseJsonText(text, path, limits);
}

void JsonView::expectObject(std::initializer_list<const char*> allowed) const {
  expectObject(std::vector<std::string>(allowed.begin(), allowed.end()));
}

void JsonView::expectObject(const std::vector<std::string>& allowed) const {
  if (!v_->is_object())
    fail("expected an object, found " + typeName(*v_));
  for (auto it = v_->begin(); it != v_->end(); ++it) {
    bool ok = false;
    for (const auto& a : allowed)
      ok = ok || it.key() == a;
    if (!ok) {
      std::string list;
      for (const auto& a : allowed)
        list += (list.empty() ? "" : ", ") + a;
      throw DocumentError(file_, pointer_ + "/" + jsonPointerEscape(it.key()),
                          "unknown field '" + it.key() + "'" + didYouMean(it.key(), allowed) +
                              " (allowed here: " + list + ")");
    }
  }
}

JsonView JsonView::operator[](const char* key) const {
  if (!v_->is_object())
    fail("expected an object, found " + typeName(*v_));
  auto it = v_->find(key);
  if (it == v_->end())
    fail(std::string("missing required field '") + key + "'");
  return JsonView(*it, file_, pointer_ + "/" + jsonPointerEscape(key));
}

std::optional<JsonView> JsonView::optional(const char* key) const {
  if (!v_->is_object())
    fail("expected an object, found " + typeName(*v_));
  auto it = v_->find(key);
  if (it == v_->end())
    return std::nullopt;
  return JsonView(*it, file_, pointer_ + "/" + jsonPointerEscape(key));
}

std::vector<std::pair<std::string, JsonView>> JsonView::members() const {
  if (!v_->is_object())
    fail("expected an object, found " + typeName(*v_));
  std::vector<std::pair<std::string, JsonView>> out;
  for (auto it = v_->begin(); it != v_->end(); ++it)
    out.emplace_back(it.key(), JsonView(*it, file_, pointer_ + "/" + jsonPointerEscape(it.key())));
  return out;
}

std::vector<JsonView> JsonView::elements(std::size_t minSize) const {
  if (!v_->is_array())
    fail("expected an array, found " + typeName(*v_));
  if (v_->size() < minSize)
    fail("expected at least " + std::to_string(minSize) + " elements, found " + std::to_string(v_->size()));
  std::vector<JsonView> out;
  for (std::size_t i = 0; i < v_->size(); ++i)
    out.emplace_back((*v_)[i], file_, pointer_ + "/" + std::to_string(i));
  return out;
}

std::size_t JsonView::size() const {
  return v_->is_array() || v_->is_object() ? v_->size() : 0;
}

double JsonView::number() const {
  if (!v_->is_number())
    fail("expected a number, found " + typeName(*v_));
  const double d = v_->get<double>();
  if (!std::isfinite(d))
    fail("number is not finite");
  return d;
}

double JsonView::positive(bool allowZero) const {
  const double d = number();
  if (allowZero ? d < 0 : d <= 0)
    fail(std::string("expected a number ") + (allowZero ? ">= 0" : "> 0") + ", found " + v_->dump());
  return d;
}

int JsonView::integer(int lo, int hi) const {
  const double d = number();
  if (d != std::floor(d) || d < lo || d > hi)
    fail("expected an integer from " + std::to_string(lo) + " to " + std::to_string(hi) + ", found " + v_->dump());
  return static_cast<int>(d);
}

std::string JsonView::string() const {
  if (!v_->is_string())
    fail("expected a string, found " + typeName(*v_));
  return v_->get<std::string>();
}

bool JsonView::boolean() const {
  if (!v_->is_boolean())
    fail("expected true or false, found " + typeName(*v_));
  return v_->get<bool>();
}

nurbs::Vec3 JsonView::vec3() const {
  if (!v_->is_array() || v_->size() != 3)
    fail("expected a point [x, y, z], found " +
         (v_->is_array() ? "an array of " + std::to_string(v_->size()) : typeName(*v_)));
  const auto e = elements();
  return nurbs::Vec3(e[0].number(), e[1].number(), e[2].number());
}

std::vector<double> JsonView::numbers() const {
  std::vector<double> out;
  for (const auto& e : elements())
    out.push_back(e.number());
  return out;
}

std::vector<nurbs::Vec3> JsonView::points() const {
  std::vector<nurbs::Vec3> out;
  for (const auto& e : elements())
    out.push_back(e.vec3());
  return out;
}

} // namespace semform
