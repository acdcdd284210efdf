#pragma once

#include <string>
#include <vector>

namespace semform {

/// "; did you mean 'hole'?" when one of `candidates` is close to `name` (a
/// misspelling: a few letters added, dropped, changed or swapped, another
/// letter case, or an abbreviation), else "". Appended to "unknown ..." messages.
std::string didYouMean(const std::string& name, const std::vector<std::string>& candidates);

} // namespace semform
