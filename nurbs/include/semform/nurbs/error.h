#pragma once

#include <cstdio>
#include <stdexcept>
#include <string>

namespace semform {

/// A number as a person reads it in a message (%.10g: 0.5, 1e-06, 2.25).
inline std::string formatNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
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
