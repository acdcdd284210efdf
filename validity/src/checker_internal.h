#pragma once

// Internal: what a Checker keeps between calls, and the checks it runs.

#include "exact_solid.h"
#include "semform/cells/cellular_model.h"
#include "semform/validity/checker.h"

#include <map>
#include <memory>
#include <optional>

namespace semform::validity {

/// A feature's sampled and exact forms, kept while its B-rep is unchanged.
struct CachedFeature {
  std::uint64_t fingerprint = 0;
  double voxelSize = 0;
  std::optional<implicit::LevelSet> levelSet;
  double peakBytes = 0; ///< the memory pre-flight's estimate for this B-rep at voxelSize
  std::shared_ptr<const ExactSolid> exact;
  double exactTolerance = 0;
  std::uint64_t exactFingerprint = 0; ///< the B-rep `exact` was made from
};

struct Checker::Impl {
  CheckOptions options;
  std::map<std::string, CachedFeature> cache;
  /// The last model's sampled features and cellular model (for incremental updates).
  std::vector<cells::FeatureInput> inputs;
  std::optional<cells::CellularModel> cells;
  std::vector<std::string> cellIds;
  std::vector<std::uint64_t> cellFingerprints;
  std::vector<bool> cellNatures;

  /// Samples what changed since the last model and updates the cellular
  /// model to `model` (nothing when it is the last model's).
  void prepareCells(const FeatureModel& model);
};

/// A number in a message (%.6g).
std::string shortNumber(double v);

/// Dimension (range) and algebraic violations of a feature's parameter
/// values, in class parameter order; used on solved models and on
/// documents that did not solve.
std::vector<Violation> parameterViolations(const FeatureClass& c, const std::string& featureId,
                                           const std::vector<double>& values);

} // namespace semform::validity
