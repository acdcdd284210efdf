// Owner-list colours (render.h): each list's own colour from its features'
// ids, and the model's lists with neighbouring lists kept apart in hue.

#include "semform/cells/render.h"
#include "semform/nurbs/hash.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>

namespace semform::cells {

namespace {

/// Hues run over [kHueLow, kHueHigh) degrees: never within 40° of red (0°), the violation colour.
constexpr double kHueLow = 40, kHueHigh = 320;
/// Neighbouring lists' hues are kept at least this far apart where they can be.
constexpr double kNeighbourHueGap = 40;

/// A list's colour before its neighbours are looked at: hue, chroma and
/// lightness offset from the hash of its features' ids.
struct Shade {
  std::uint64_t key = 0; ///< the hash
  double hue = 0;        ///< degrees, in [kHueLow, kHueHigh)
  double chroma = 0, offset = 0;
};

Shade shadeOf(const std::vector<std::string>& ownerIds) {
  nurbs::Hasher hash;
  for (const auto& id : ownerIds)
    hash.text(id);
  Shade s;
  s.key = hash.value();
  s.hue = kHueLow + static_cast<double>(s.key % 2800) / 10.0;
  // Lightness and saturation in three steps each, so that two lists of
  // similar hue still differ.
  s.chroma = 0.55 + 0.1 * static_cast<double>((s.key >> 20) % 3);
  s.offset = 0.12 + 0.1 * static_cast<double>((s.key >> 24) % 3);
  return s;
}

std::array<unsigned char, 3> rgbOf(const Shade& s) {
  const double hue = s.hue / 60.0, c = s.chroma;
  const double x = c * (1 - std::abs(std::fmod(hue, 2.0) - 1));
  double r = 0, g = 0, b = 0;
  switch (static_cast<int>(hue)) {
  case 0: r = c, g = x; break;
  case 1: r = x, g = c; break;
  case 2: g = c, b = x; break;
  case 3: g = x, b = c; break;
  case 4: r = x, b = c; break;
  default: r = c, b = x; break;
  }
  const auto channel = [&](double u) { return static_cast<unsigned char>(std::min(255.0, 255 * (u + s.offset))); };
  return {channel(r), channel(g), channel(b)};
}

double hueGap(double a, double b) {
  const double d = std::abs(a - b);
  return std::min(d, 360 - d);
}

} // namespace

std::array<unsigned char, 3> ownerListColour(const std::vector<std::string>& ownerIds) {
  if (ownerIds.empty())
    return {200, 200, 200};
  return rgbOf(shadeOf(ownerIds));
}

std::vector<std::array<unsigned char, 3>> ownerListColours(const CellularModel& cm,
                                                           const std::vector<std::string>& featureIds) {
  const auto& lists = cm.ownerLists();
  std::vector<std::vector<std::string>> ids(lists.size());
  std::vector<Shade> shades(lists.size());
  std::map<std::vector<int>, std::size_t> indexOf;
  for (std::size_t k = 0; k < lists.size(); ++k) {
    for (const int f : lists[k])
      ids[k].push_back(f >= 0 && static_cast<std::size_t>(f) < featureIds.size()
                           ? featureIds[static_cast<std::size_t>(f)]
                           : std::to_string(f));
    shades[k] = shadeOf(ids[k]);
    indexOf.emplace(lists[k], k);
  }
  // Lists whose material cells share a face.
  std::vector<std::set<std::size_t>> near(lists.size());
  const auto listOf = [&](const Cell& c) {
    const auto it = indexOf.find(c.owners);
    return it == indexOf.end() ? lists.size() : it->second;
  };
  for (const Cell& c : cm.cells()) {
    const std::size_t a = listOf(c);
    if (!c.material || a == lists.size())
      continue;
    for (const int n : c.neighbours) {
      const Cell& d = cm.cells()[static_cast<std::size_t>(n)];
      const std::size_t b = listOf(d);
      if (d.material && b != lists.size() && b != a)
        near[a].insert(b), near[b].insert(a);
    }
  }
  // Lists with fewer features first, then by their hash (not by their
  // number, which an edit changes): a list added by an edit (a hole in the
  // base: base + hole) moves away from its neighbours, which keep theirs.
  std::vector<std::size_t> order(lists.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
    if (lists[x].size() != lists[y].size())
      return lists[x].size() < lists[y].size();
    if (shades[x].key != shades[y].key)
      return shades[x].key < shades[y].key;
    return ids[x] < ids[y];
  });
  std::vector<char> placed(lists.size(), 0);
  for (const std::size_t k : order) {
    // The hue nearest its own (in steps of 5°) at least kNeighbourHueGap
    // from every neighbour placed before it; where none is, the one
    // farthest from them.
    const double own = shades[k].hue;
    double best = own, bestGap = -1;
    for (int step = 0; step <= 56 && bestGap < kNeighbourHueGap; ++step)
      for (const int sign : {1, -1}) {
        if (step == 0 && sign < 0)
          continue;
        const double hue = own + sign * 5.0 * step;
        if (hue < kHueLow || hue >= kHueHigh)
          continue;
        double gap = 360;
        for (const std::size_t n : near[k])
          if (placed[n])
            gap = std::min(gap, hueGap(hue, shades[n].hue));
        if (gap > bestGap + 1e-9) {
          best = hue;
          bestGap = gap;
        }
        if (bestGap >= kNeighbourHueGap)
          break;
      }
    shades[k].hue = best;
    placed[k] = 1;
  }
  std::vector<std::array<unsigned char, 3>> out(lists.size());
  for (std::size_t k = 0; k < lists.size(); ++k)
    out[k] = lists[k].empty() ? ownerListColour({}) : rgbOf(shades[k]);
  return out;
}

} // namespace semform::cells
