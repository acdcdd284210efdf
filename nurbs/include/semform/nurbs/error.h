#pragma once

#include <cstdio>
#include <stdexcept>
#include <string>

namespace semform {

/// A number as a person reads it in a message, to `significant` digits
/// (%g: 0.5, 1e-06, 2.25). The one number formatter of messages: 10 digits
/// where a value is echoed back, fewer in measurements (6, 4).
inline std::string formatNumber(double v, int significant = 10) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*g", significant, v);
  return buf;
}

/// The message with every quoted value ('…' or "…") longer than `limit`
/// characters cut to its start, "…" and its length: a message names what is
/// wrong without echoing a megabyte of a user's (or a fuzzer's) string back.
/// A quote between two letters is an apostrophe, not a quote.
inline std::string shortenQuoted(const std::string& message, std::size_t limit = 80) {
  const auto letter = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9'); };
  std::string out;
  std::size_t i = 0;
  while (i < message.size()) {
    const char q = message[i];
    const bool opens = (q == '\'' || q == '"') && !(i > 0 && letter(message[i - 1]));
    std::size_t close = std::string::npos;
    if (opens)
      for (std::size_t k = i + 1; k < message.size(); ++k)
        if (message[k] == q && !(k + 1 < message.size() && letter(message[k + 1]))) {
          close = k;
          break;
        }
    if (close == std::string::npos) {
      out += message[i++];
      continue;
    }
    const std::size_t n = close - i - 1;
    if (n > limit)
      out += q + message.substr(i + 1, limit - 20) + "…" + q + " (" + std::to_string(n) + " characters)";
    else
      out += message.substr(i, n + 2);
    i = close + 1;
  }
  return out;
}

/// `s` with every byte that is not part of well-formed UTF-8 written as the
/// four characters \xHH. Messages echo a user's bytes (a file's broken
/// string, what the JSON parser last read, a path), and the JSON writers and
/// Python take only valid UTF-8: a message with one stray byte became an
/// HTTP 500 in `serve` and an empty `InputError()` in Python. Written out
/// here: the standard library has no UTF-8 validator, and nlohmann's only
/// replaces bytes while dumping a JSON value.
inline std::string validUtf8(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  const auto at = [&](std::size_t i) { return static_cast<unsigned char>(s[i]); };
  for (std::size_t i = 0; i < s.size();) {
    const unsigned char c = at(i);
    int n = -1;                    // continuation bytes of the sequence
    unsigned lo = 0x80, hi = 0xBF; // range of the first one (no overlongs, surrogates, > U+10FFFF)
    if (c < 0x80)
      n = 0;
    else if (c >= 0xC2 && c <= 0xDF)
      n = 1;
    else if (c >= 0xE0 && c <= 0xEF) {
      n = 2;
      lo = c == 0xE0 ? 0xA0 : 0x80;
      hi = c == 0xED ? 0x9F : 0xBF;
    } else if (c >= 0xF0 && c <= 0xF4) {
      n = 3;
      lo = c == 0xF0 ? 0x90 : 0x80;
      hi = c == 0xF4 ? 0x8F : 0xBF;
    }
    bool ok = n >= 0 && i + static_cast<std::size_t>(n) < s.size();
    for (int k = 1; ok && k <= n; ++k) {
      const unsigned char d = at(i + static_cast<std::size_t>(k));
      ok = k == 1 ? (d >= lo && d <= hi) : (d >= 0x80 && d <= 0xBF);
    }
    if (ok) {
      out.append(s, i, static_cast<std::size_t>(n) + 1);
      i += static_cast<std::size_t>(n) + 1;
    } else {
      static const char* const kHex = "0123456789ABCDEF";
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
      ++i;
    }
  }
  return out;
}

/// Bad input data (a user's file, a degenerate curve, a solver that does not
/// converge): an expected outcome, reported with the offending item.
///
/// `item()` names what is wrong in the caller's terms, e.g. `knots[3]`,
/// `weights[2]`, `control_points`, `profile`; callers that know more context
/// (a curve id, a JSON pointer) prefix it with `withContext()`.
class InputError : public std::runtime_error {
public:
  /// Both are kept as valid UTF-8 (validUtf8): what is not is escaped.
  InputError(const std::string& item, const std::string& message)
      : InputError(Valid{validUtf8(item), validUtf8(message)}) {}

  /// The offending item, e.g. `knots[3]`.
  const std::string& item() const noexcept { return item_; }
  /// The message without the item prefix.
  const std::string& message() const noexcept { return message_; }

  /// The same error with `context` prepended to the item (`context/item`).
  InputError withContext(const std::string& context) const {
    return InputError(item_.empty() ? context : context + "/" + item_, message_);
  }

private:
  struct Valid {
    std::string item, message; ///< already valid UTF-8
  };
  explicit InputError(Valid v)
      : std::runtime_error(v.item.empty() ? v.message : v.item + ": " + v.message), item_(std::move(v.item)),
        message_(std::move(v.message)) {}

  std::string item_;
  std::string message_;
};

} // namespace semform

/// Internal precondition check: on in Debug and sanitizer builds
/// (SEMFORM_CHECKS), compiled out in Release. Bad *data* never goes through
/// this: it gets an InputError.
#if defined(SEMFORM_CHECKS)
#include <cstdio>
#include <cstdlib>
#define SEMFORM_ASSERT(cond)                                                                                           \
  do {                                                                                                                 \
    if (!(cond)) {                                                                                                     \
      std::fprintf(stderr, "%s:%d: precondition failed: %s\n", __FILE__, __LINE__, #cond);                             \
      std::abort();                                                                                                    \
    }                                                                                                                  \
  } while (0)
#else
#define SEMFORM_ASSERT(cond) ((void)0)
#endif
