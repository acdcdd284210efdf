#pragma once

// Shared test helpers: relative comparisons and error-message checks.

#include "semform/nurbs/error.h"

#include <cmath>
#include <gtest/gtest.h>
#include <numbers>
#include <string>

namespace semform::test {

/// |actual - expected| <= rel * |expected| (or rel when expected is 0).
inline ::testing::AssertionResult nearRel(double actual, double expected, double rel) {
  const double err = std::abs(actual - expected);
  const double lim = rel * std::max(std::abs(expected), expected == 0 ? 1.0 : 0.0);
  if (err <= lim)
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "actual " << actual << " expected " << expected << " relative error "
                                       << err / std::max(std::abs(expected), 1e-300) << " > " << rel;
}

/// Runs f, expects an InputError whose item contains `item` and whose message contains `text`.
template <class F>
::testing::AssertionResult throwsInputError(F&& f, const std::string& item, const std::string& text = "") {
  try {
    f();
  } catch (const semform::InputError& e) {
    if (e.item().find(item) == std::string::npos)
      return ::testing::AssertionFailure()
             << "item '" << e.item() << "' does not name '" << item << "' (" << e.what() << ")";
    if (!text.empty() && std::string(e.what()).find(text) == std::string::npos)
      return ::testing::AssertionFailure() << "message '" << e.what() << "' lacks '" << text << "'";
    return ::testing::AssertionSuccess();
  } catch (const std::exception& e) {
    return ::testing::AssertionFailure() << "threw a different exception: " << e.what();
  }
  return ::testing::AssertionFailure() << "did not throw";
}

inline constexpr double kPi = std::numbers::pi;

} // namespace semform::test
