// cells::sampleFeatures: a solved model's features sampled as the cellular
// model takes them, without the validity layer.

#include "semform/cells/sampling.h"

#include <cmath>
#include <gtest/gtest.h>

using namespace semform;

TEST(Sampling, EveryFeatureWithItsNatureAndLevelSet) {
  // A 40 x 30 x 10 block with a blind hole (r 3, depth 4) in its top.
  const std::string doc = R"({"semform": 1, "units": "mm", "include": [")" SEMFORM_SOURCE_DIR
                          R"(/examples/classes/standard.json"], "sampling": {"voxel_size": 0.5},
    "features": [
      {"id": "base", "class": "Block", "params": {"length": 40, "width": 30, "height": 10},
       "placement": {"origin": [0, 0, 0], "rotation": [0, 0, 0]}},
      {"id": "hole", "class": "BlindHole", "params": {"radius": 3, "depth": 4},
       "attach": {"to": "base.top", "at": [20, 15, 10]}}]})";
  const FeatureModel model(parseModel(doc, std::string(SEMFORM_SOURCE_DIR) + "/tests/model.json"));
  const auto in = cells::sampleFeatures(model, {0.5});
  ASSERT_EQ(in.size(), 2u);
  EXPECT_EQ(in[0].id, "base");
  EXPECT_TRUE(in[0].additive);
  EXPECT_EQ(in[1].id, "hole");
  EXPECT_FALSE(in[1].additive);
  // Volumes against the closed forms (voxel-count accuracy at h = 0.5).
  EXPECT_NEAR(in[0].levelSet.volume(), 40.0 * 30 * 10, 0.01 * 12000);
  EXPECT_NEAR(in[1].levelSet.volume(), M_PI * 9 * 4, 0.05 * M_PI * 36);
  // The hole's level set: its axis inside (negative), 2 mm beyond its wall outside.
  EXPECT_LT(in[1].levelSet.distance(Vec3(20, 15, 8)), 0);
  EXPECT_GT(in[1].levelSet.distance(Vec3(25, 15, 8)), 0);
  // The cellular model takes them as they are: the hole's void is one cell of the block's.
  const cells::CellularModel cm = cells::CellularModel::build(in);
  EXPECT_GE(cm.cells().size(), 2u);
}
