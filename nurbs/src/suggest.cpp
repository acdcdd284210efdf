#include "semform/nurbs/suggest.h"

#include <algorithm>
#include <cctype>

namespace semform {

namespace {

std::string lower(std::string s) {
  for (char& c : s)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

/// Optimal string alignment distance (Levenshtein with adjacent swaps).
std::size_t editDistance(const std::string& a, const std::string& b) {
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i)
    d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j)
    d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i)
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[n][m];
}

} // namespace

std::string didYouMean(const std::string& name, const std::vector<std::string>& candidates) {
  if (name.empty() || name.size() > 200)
    return "";
  const std::string key = lower(name);
  // Allowed edits grow with the length: none below four letters (any
  // two-letter name is one edit from another), one for short names, a third beyond.
  const std::size_t allowed = key.size() < 4 ? 0 : std::max<std::size_t>(1, key.size() / 3);
  std::size_t best = allowed + 1;
  std::vector<std::string> found;
  for (const auto& c : candidates) {
    if (c == name || c.size() > 200)
      continue;
    const std::size_t d = lower(c) == key ? 0 : editDistance(key, lower(c));
    if (d < best) {
      best = d;
      found = {c};
    } else if (d == best && d <= allowed && std::find(found.begin(), found.end(), c) == found.end()) {
      found.push_back(c);
    }
  }
  if (found.empty() && key.size() >= 3) // an abbreviation: --vox for --voxel-size
    for (const auto& c : candidates)
      if (c.size() > key.size() && lower(c).compare(0, key.size(), key) == 0)
        found.push_back(c);
  if (found.empty() || found.size() > 3)
    return "";
  std::string s = "; did you mean '" + found[0] + "'";
  for (std::size_t i = 1; i < found.size(); ++i)
    s += (i + 1 == found.size() ? " or '" : ", '") + found[i] + "'";
  return s + "?";
}

} // namespace semform
