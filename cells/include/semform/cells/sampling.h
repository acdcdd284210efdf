#pragma once

// A solved model's features sampled as the cellular model takes them.

#include "semform/cells/cellular_model.h"
#include "semform/implicit/level_set.h"
#include "semform/kernel/feature_model.h"

#include <vector>

namespace semform::cells {

/// Every solved feature sampled (in parallel) as the cellular model takes
/// it: id, nature from its class, level set. InputError names the feature
/// that cannot be sampled. The voxel tier alone: no validity checks, no
/// exact solids (Checker::sampled keeps the same inputs cached per B-rep
/// across an editing session).
std::vector<FeatureInput> sampleFeatures(const FeatureModel& model, const implicit::SamplingOptions& options);

} // namespace semform::cells
