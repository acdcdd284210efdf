#pragma once

#include "semform/nurbs/error.h"
#include "semform/nurbs/types.h"

#include <cstddef>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace semform {

/// An error in a JSON document: the item is `<file>#<JSON pointer>`.
class DocumentError : public InputError {
public:
  DocumentError(const std::string& file, const std::string& pointer, const std::string& message)
      : InputError(file + "#" + (pointer.empty() ? "/" : pointer), message), file_(file), pointer_(pointer) {}
  const std::string& file() const { return file_; }
  const std::string& pointer() const { return pointer_; }

private:
  std::string file_, pointer_;
};

/// Limits applied while parsing (safety against hostile or broken files).
struct JsonLimits {
  std::size_t maxBytes = 64u << 20; ///< documents larger than this are refused before parsing
  int maxDepth = 64;                ///< nesting deeper than this is refused
  /// Why maxBytes is what it is, appended to the refusal (e.g. the memory budget it comes from).
  std::string reason;
};

/// Parses a JSON document strictly: syntax errors with line and column,
/// duplicate object keys, nesting deeper than the limit, numbers that are not
/// finite doubles, and oversized input are DocumentErrors naming `file` and
/// the JSON pointer.
nlohmann::json parseJsonText(const std::string& text, const std::string& file, const JsonLimits& limits = {});
/// Reads and parses a file (DocumentError when it cannot be read).
nlohmann::json readJsonFile(const std::string& path, const JsonLimits& limits = {});

/// A typed, strict view of one JSON value with its pointer, for reading
/// documents: every accessor throws DocumentError naming the file and the
/// pointer of the offending value.
class JsonView {
public:
  JsonView(const nlohmann::json& value, std::string file, std::string pointer = "")
      : v_(&value), file_(std::move(file)), pointer_(std::move(pointer)) {}

  const nlohmann::json& json() const { return *v_; }
  const std::string& file() const { return file_; }
  const std::string& pointer() const { return pointer_; }
  [[noreturn]] void fail(const std::string& message) const { throw DocumentError(file_, pointer_, message); }

  bool isObject() const { return v_->is_object(); }
  bool isArray() const { return v_->is_array(); }
  bool isString() const { return v_->is_string(); }
  bool isNumber() const { return v_->is_number(); }

  /// Requires an object whose keys are all in `allowed` (unknown fields are
  /// errors, so typos are caught).
  void expectObject(std::initializer_list<const char*> allowed) const;
  void expectObject(const std::vector<std::string>& allowed) const;
  bool has(const char* key) const { return v_->is_object() && v_->contains(key); }
  /// Member (required): error when missing.
  JsonView operator[](const char* key) const;
  /// Member when present.
  std::optional<JsonView> optional(const char* key) const;
  /// Object members as (key, view) pairs, in document order (requires an object).
  std::vector<std::pair<std::string, JsonView>> members() const;
  /// Array element views (requires an array; `minSize` checked).
  std::vector<JsonView> elements(std::size_t minSize = 0) const;
  std::size_t size() const;

  double number() const;
  /// A number that must be > 0 (or >= 0 when `allowZero`).
  double positive(bool allowZero = false) const;
  int integer(int lo, int hi) const;
  std::string string() const;
  bool boolean() const;
  nurbs::Vec3 vec3() const;
  std::vector<double> numbers() const;
  std::vector<nurbs::Vec3> points() const;

private:
  const nlohmann::json* v_;
  std::string file_, pointer_;
};

/// Escapes a key for a JSON pointer (RFC 6901: ~ -> ~0, / -> ~1).
std::string jsonPointerEscape(const std::string& key);

/// Converts an InputError item like `weights[2]` or `control_points[1][0]`
/// into a JSON pointer suffix (`/weights/2`, `/control_points/1/0`); other
/// items are returned as `/item`.
std::string itemToPointer(const std::string& item);

} // namespace semform
