#pragma once

// Internal: what a Checker keeps between calls, and the checks it runs.

#include "exact_solid.h"
#include "semform/cells/cellular_model.h"
#include "semform/validity/checker.h"
#include "semform/validity/document_check.h"

#include <cstdint>
#include <cstring>
#include <map>
#include <memory>
#include <optional>
#include <unordered_map>

namespace semform::validity {

namespace detail {
/// A point of a face with its outward normal and, when measured, the area
/// of the parameter cell it stands for (|Su x Sv| du dv, the midpoint rule)
/// and that cell's box (its corners): boundary fractions are fractions of
/// area and boxes cover the region, not only the sample points.
struct Sample {
  Vec3 p, n;
  double area = 0;
  nurbs::Box3 region;
};
/// Samples shared between a run's checks (and, for a face's grid, between runs).
using SampleList = std::shared_ptr<const std::vector<Sample>>;
} // namespace detail

/// A feature's sampled and exact forms, kept while its B-rep is unchanged.
struct CachedFeature {
  std::uint64_t fingerprint = 0;
  double voxelSize = 0;
  std::optional<implicit::LevelSet> levelSet;
  double peakBytes = 0;            ///< the memory pre-flight's estimate for this B-rep at voxelSize
  implicit::ContactFigure contact; ///< the same for the exact tier's pairs it is in (implicit::contactFigure)
  std::shared_ptr<const ExactSolid> exact;
  double exactTolerance = 0;
  std::uint64_t exactFingerprint = 0; ///< the B-rep `exact` was made from
  /// Each face's n x n grid samples (measured), of the B-rep `gridFingerprint`
  /// at n = gridN (an edit re-evaluated every face near it in every run).
  std::vector<detail::SampleList> grid;
  std::uint64_t gridFingerprint = 0;
  int gridN = 0;
};

/// A probe point's coordinates, compared bit for bit (a key, not a tolerance).
struct PointKey {
  double x, y, z;
  bool operator==(const PointKey& o) const { return std::memcmp(this, &o, sizeof o) == 0; }
};
struct PointKeyHash {
  std::size_t operator()(const PointKey& k) const;
};
/// Material at a probe point as the exact solids decided it, with the
/// signature of what decided it: the fingerprints, natures and order of
/// the solids whose boxes hold the point. The same point with the same
/// signature has the same material, whatever else changed in the model.
struct JudgedPoint {
  std::uint64_t signature = 0;
  bool material = false;
};
/// One feature's judged probe points: those of the last run it was
/// checked in and of the one before (what a run does not meet again is
/// dropped, so memory stays that of one feature's probes).
struct JudgedPoints {
  std::uint64_t run = 0;
  std::unordered_map<PointKey, JudgedPoint, PointKeyHash> current, previous;
};

struct Checker::Impl {
  CheckOptions options;
  /// Boundary-status probes judged exactly, per feature id (an edit
  /// re-judges only the probes the changed features' boxes reach).
  std::map<std::string, JudgedPoints> judged;
  std::uint64_t runs = 0; ///< check runs so far (JudgedPoints::run)
  std::map<std::string, CachedFeature> cache;
  /// The last model's sampled features and cellular model (for incremental updates).
  std::vector<cells::FeatureInput> inputs;
  std::optional<cells::CellularModel> cells;
  std::vector<std::string> cellIds;
  std::vector<std::uint64_t> cellFingerprints;
  std::vector<bool> cellNatures;
  std::uint64_t generation = 0; ///< changes whenever inputs and cells do (Checker::samplingGeneration)

  /// Samples what changed since the last model and updates the cellular
  /// model to `model` (nothing when it is the last model's).
  void prepareCells(const FeatureModel& model);
};

} // namespace semform::validity
