#pragma once

// The cheapest stages of DESIGN.md §1 for one operation, on the document and
// the solver alone (no sampling, no geometric check): dependency analysis,
// parameter ranges and algebraic relations, solving. What they refuse needs
// nothing else, so the command line refuses it without loading the voxel
// engine (apps/semform/main.cpp) and the pipeline refuses it before any
// sampling (pipeline.cpp). Everything here depends on kernel/ and nurbs/ only.

#include "semform/kernel/feature_model.h"
#include "semform/validity/report.h"

#include <memory>
#include <string>
#include <vector>

namespace semform::validity {

/// An operation taken through the stages that need no geometry.
struct DocumentTrial {
  /// The solved model after the operation; null when it was refused before
  /// solving (dependency analysis) or did not solve.
  std::shared_ptr<const FeatureModel> model;
  /// What these stages found (empty: the geometric checks decide).
  Report report;
  /// Refused by a range or a relation read from the edited document: no
  /// geometry need be looked at, and no interval of valid values searched
  /// (the violation carries its range).
  bool documentOnly = false;
  /// Refused before solving: a removal that would orphan dependents.
  bool dependency = false;
};

/// The ranges and relations of the parameters `op` sets (a modification or
/// an added feature), read from the document it makes, before anything is
/// solved: the violations (messages not yet prefixed), or nothing.
std::vector<Violation> refusedOnDocument(const ModelDocument& before, const Operation& op);

/// Dependency analysis, then refusedOnDocument, then solving. A refusal on
/// the document is not solved unless `solveRefused` (an accepted edit keeps
/// the solved state; a solver failure is then reported with it). The
/// returned report's messages are not yet prefixed (prefixWithOperation).
/// Bad input (unknown names, an InputError deep in solving) is thrown.
/// `solvePassed` false stops before solving an operation these stages pass
/// (the command line hands it to the pipeline, which solves it anyway).
DocumentTrial tryOnDocument(const FeatureModel& before, const Operation& op, bool solveRefused = false,
                            bool solvePassed = true);

/// "after hole.depth 6 -> 14", "after adding rib (Rib)", "removing boss":
/// what an operation did to the document `before`, in front of each
/// message of its refusal.
std::string describeOperation(const ModelDocument& before, const Operation& op);
void prefixWithOperation(Report& report, const ModelDocument& before, const Operation& op);

/// Parameter ranges and algebraic relations read from the document alone
/// (of feature `only` when given), for models that did not solve or are
/// not solved yet.
std::vector<Violation> documentParameterViolations(const ModelDocument& doc, const std::string& only = "");

/// A relation model constraint that fails (its sides `lhs`, `rhs`), as the
/// checker and the document stage both report it: named by the first
/// feature it names.
Violation modelConstraintViolation(const ModelDocument& doc, const ModelConstraint& mc, double lhs, double rhs);

/// A solver failure (FeatureError) as a violation: decided exactly.
Violation fromFeatureError(const ModelDocument& doc, const FeatureError& e);

/// A number in a message (%.6g).
std::string shortNumber(double v);

/// Dimension (range) and algebraic violations of a feature's parameter
/// values, in class parameter order; used on solved models and on
/// documents that did not solve.
std::vector<Violation> parameterViolations(const FeatureClass& c, const std::string& featureId,
                                           const std::vector<double>& values);

} // namespace semform::validity
