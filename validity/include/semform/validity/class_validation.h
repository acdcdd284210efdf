#pragma once

#include "semform/kernel/model_document.h"
#include "semform/validity/report.h"
#include "semform/validity/spread.h"

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace semform::validity {

/// One sampled parameter combination that the class itself cannot honour.
struct ClassFailure {
  std::vector<std::pair<std::string, double>> parameters;
  std::vector<Violation> violations; ///< solver, self_intersection, curvature, continuity
};

/// Where in parameter space one kind of failure concentrates: a threshold
/// on one parameter separating failing from passing samples.
struct FailureRegion {
  std::string kind, parameter;
  bool above = true; ///< failures where parameter > threshold (else <)
  double threshold = 0;
  int failingInside = 0, failingTotal = 0; ///< failing samples on that side / all failing samples of the kind
  int passingInside = 0;                   ///< passing samples on that side
};

/// The failure rate over one parameter: the sampled range cut into equal
/// bins, how many feasible samples fell in each and how many of them failed
/// (any kind), for a plot of the failure rate over the parameter.
struct ParameterHistogram {
  std::string parameter;
  double lo = 0, hi = 0;     ///< the sampled range (the bins' outer edges)
  std::vector<int> samples;  ///< per bin
  std::vector<int> failures; ///< per bin
};

struct ClassValidation {
  std::string className;
  int samples = 0, valid = 0;
  std::map<std::string, int> failures;        ///< kind -> failing samples
  std::vector<FailureRegion> regions;         ///< per kind, the best separating parameter (when it separates well)
  std::vector<ClassFailure> examples;         ///< the first failing samples, in sample order
  std::vector<ParameterHistogram> histograms; ///< per parameter, in class order
};

/// Samples the parameter space of `className` (uniform within the ranges,
/// a ±50 % band around the default where no range is given, rejecting
/// samples that break the algebraic constraints; sample k uses its own
/// generator seeded with (seed, k), so results do not depend on the thread
/// count), solves and shapes each sample in the class frame and checks it
/// on its own — solver, self-intersection, curvature, continuity — in
/// parallel. Throws InputError for an unknown class or samples < 1.
ClassValidation validateClass(const ModelDocument& library, const std::string& className, int samples,
                              std::uint64_t seed = 1);
/// The same with the samples spread as `spread` says (over MPI ranks:
/// apps/semform/spread.h); the answer on the process that writes it, the
/// same whatever the spread, nullopt on the others.
std::optional<ClassValidation> validateClass(const ModelDocument& library, const std::string& className, int samples,
                                             std::uint64_t seed, const Spread& spread);

nlohmann::ordered_json toJson(const ClassValidation& v);
/// A summary a class designer can act on (thesis §5.3): failure rates and
/// the parameter regions where they occur.
std::string describe(const ClassValidation& v);

} // namespace semform::validity
