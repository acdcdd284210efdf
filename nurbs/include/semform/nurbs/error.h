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

/// Bad input data (a user's file, a degenerate curve, a solver that does not
/// converge): an expected outcome, reported with the offending item.
///
/// `item()` names what is wrong in the caller's terms, e.g. `knots[3]`,
/// `weights[2]`, `control_points`, `profile`; callers that know more context
/// (a curve id, a JSON pointer) prefix it with `withContext()`.
class InputError : public std::runtime_error {
public:
  InputError(std::string item, const std::string& message)
      : std::runtime_error(item.empty() ? message : item + ": " + message), item_(std::move(item)), message_(message) {}

  /// The offending item, e.g. `knots[3]`.
  const std::string& item() const noexcept { return item_; }
  /// The message without the item prefix.
  const std::string& message() const noexcept { return message_; }

  /// The same error with `context` prepended to the item (`context/item`).
  InputError withContext(const std::string& context) const {
    return InputError(item_.empty() ? context : context + "/" + item_, message_);
  }

private:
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
