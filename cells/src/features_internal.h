#pragma once

// Internal: checks on the feature inputs shared by the cells sources (no OpenVDB).

#include "semform/cells/cellular_model.h"

namespace semform::cells {

/// Throws InputError naming the first feature not sampled at voxel size h.
void checkVoxelSizes(const std::vector<FeatureInput>& features, double h);

} // namespace semform::cells
