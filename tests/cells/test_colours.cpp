// Owner-list colours (render.h): lists whose material cells share a face
// are told apart by hue on every example, none near the violation red, and
// a list keeps its colour when a far feature changes.

#include "semform/cells/cellular_model.h"
#include "semform/cells/render.h"
#include "semform/cells/sampling.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <iterator>
#include <map>

using namespace semform;
using namespace semform::cells;

namespace {

/// The hue of an RGB colour, in degrees.
double hueOf(const std::array<unsigned char, 3>& c) {
  const double r = c[0] / 255.0, g = c[1] / 255.0, b = c[2] / 255.0;
  const double hi = std::max({r, g, b}), lo = std::min({r, g, b}), d = hi - lo;
  if (d <= 0)
    return 0;
  double h = hi == r ? std::fmod((g - b) / d, 6.0) : hi == g ? (b - r) / d + 2 : (r - g) / d + 4;
  h *= 60;
  return h < 0 ? h + 360 : h;
}

double hueGap(double a, double b) {
  const double d = std::abs(a - b);
  return std::min(d, 360 - d);
}

struct Built {
  std::vector<FeatureInput> in;
  CellularModel cm;
  std::vector<std::string> ids;
};

Built build(const std::string& path) {
  std::ifstream file(path);
  const FeatureModel model(parseModel(std::string(std::istreambuf_iterator<char>(file), {}), path));
  implicit::SamplingOptions so;
  so.voxelSize = model.document().sampling.voxelSize;
  Built b{sampleFeatures(model, so), {}, {}};
  b.cm = CellularModel::build(b.in);
  for (const auto& f : b.in)
    b.ids.push_back(f.id);
  return b;
}

/// The smallest hue gap between two owner lists whose material cells share a face.
double closestNeighbours(const CellularModel& cm, const std::vector<std::array<unsigned char, 3>>& colours,
                         std::string* which) {
  std::map<std::vector<int>, std::size_t> index;
  for (std::size_t k = 0; k < cm.ownerLists().size(); ++k)
    index.emplace(cm.ownerLists()[k], k);
  double worst = 360;
  for (const Cell& c : cm.cells())
    for (const int n : c.neighbours) {
      const Cell& d = cm.cells()[static_cast<std::size_t>(n)];
      if (!c.material || !d.material || c.owners == d.owners)
        continue;
      const double gap = hueGap(hueOf(colours[index.at(c.owners)]), hueOf(colours[index.at(d.owners)]));
      if (gap < worst) {
        worst = gap;
        *which = "cells " + std::to_string(c.id) + " and " + std::to_string(d.id);
      }
    }
  return worst;
}

} // namespace

TEST(OwnerListColours, NeighbouringListsDifferInHueOnEveryExample) {
  int examples = 0, withNeighbours = 0;
  bool ownHuesClash = false;
  for (const auto& entry : std::filesystem::directory_iterator(std::string(SEMFORM_SOURCE_DIR) + "/examples")) {
    if (entry.path().extension() != ".json" || entry.path().filename() == "freeform_boss_edits.json")
      continue; // the edits file is an operation list, not a model
    SCOPED_TRACE(entry.path().filename().string());
    const Built b = build(entry.path().string());
    ++examples;
    const auto colours = ownerListColours(b.cm, b.ids);
    ASSERT_EQ(colours.size(), b.cm.ownerLists().size());
    for (std::size_t k = 0; k < colours.size(); ++k) {
      if (b.cm.ownerLists()[k].empty())
        continue;
      const double hue = hueOf(colours[k]);
      EXPECT_GE(hueGap(hue, 0), 35.0) << "list " << k << " is near the violation red";
    }
    std::string which;
    const double worst = closestNeighbours(b.cm, colours, &which);
    if (worst < 360)
      ++withNeighbours;
    // 40° apart when placed; measured on the 8-bit colours (their clamped channel moves the hue a little).
    EXPECT_GE(worst, 35.0) << which;
    // The lists' own colours (no neighbour looked at) clash somewhere: what the rule is for.
    std::vector<std::array<unsigned char, 3>> own;
    for (const auto& list : b.cm.ownerLists()) {
      std::vector<std::string> ids;
      for (const int f : list)
        ids.push_back(b.ids[static_cast<std::size_t>(f)]);
      own.push_back(ownerListColour(ids));
    }
    ownHuesClash = ownHuesClash || closestNeighbours(b.cm, own, &which) < 35.0;
  }
  EXPECT_GE(examples, 6);
  EXPECT_GE(withNeighbours, 5);
  EXPECT_TRUE(ownHuesClash) << "no example needs the neighbour rule: the test shows nothing";
}
