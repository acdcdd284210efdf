#pragma once

#include "semform/kernel/model_document.h"
#include "semform/nurbs/brep.h"

#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace semform {

/// A feature that could not be solved or shaped. `stage` is the pipeline
/// step (`solver`, `shape`, `attachment`), `constraints` the point
/// constraint ids involved, if any.
class FeatureError : public InputError {
public:
  FeatureError(std::string feature, std::string stage, const std::string& message,
               std::vector<std::string> constraints = {})
      : InputError("feature '" + feature + "'", message), feature_(std::move(feature)), stage_(std::move(stage)),
        constraints_(std::move(constraints)) {}
  const std::string& feature() const { return feature_; }
  const std::string& stage() const { return stage_; }
  const std::vector<std::string>& constraints() const { return constraints_; }

private:
  std::string feature_, stage_;
  std::vector<std::string> constraints_;
};

/// A solved feature: all parameter values, world definition points and
/// the exact world B-rep whose faces carry the class's face names.
struct SolvedFeature {
  std::string id, className;
  std::vector<std::pair<std::string, double>> parameters; ///< every class parameter, in class order
  std::vector<std::pair<std::string, Vec3>> points;       ///< world coordinates
  nurbs::Brep brep;                                       ///< world space
  Eigen::Affine3d frame = Eigen::Affine3d::Identity();    ///< class frame -> world
  PointSolveReport solve;
  std::vector<std::string> warnings; ///< redundant constraints and the like
};

/// Parameter values of an instance: class defaults overridden by `params`.
std::vector<double> parameterValues(const FeatureClass& c, const std::vector<std::pair<std::string, double>>& params);

/// Where a feature goes: its frame, and the parent faces its shape may have to
/// reach (MODEL_FORMAT.md: the attach face conforms to the parent face;
/// `up_to` extrusions end on a parent face). Surfaces are in world space.
struct ShapeContext {
  Eigen::Affine3d frame = Eigen::Affine3d::Identity();
  const nurbs::NurbsSurface* attachSurface = nullptr; ///< the parent face attached to
  bool attachReversed = false; ///< out of the material is -(Su x Sv) (the face reversed, or a subtractive parent)
  const nurbs::NurbsSurface* upToSurface = nullptr;          ///< the parent face named by up_to
  double fitTolerance = 0.01;                                ///< conforming faces follow the parent within this
  const nurbs::BrepFace* blendFaces[2] = {nullptr, nullptr}; ///< blend: the two faces joined
};

/// Solves a class at the given parameter values: point constraints
/// (prototype-driven), curves, construction, placed by `ctx` (the class frame
/// when null). An extrusion attached by its start face conforms to a curved
/// parent face: its start outline and cap are projected along the extrusion
/// direction onto it (no gap, and an outline overhanging the face is an
/// error). Throws FeatureError.
SolvedFeature solveClassShape(const FeatureClass& c, const std::vector<double>& values, const std::string& featureId,
                              const ShapeContext* ctx = nullptr);

/// The attachment (or placement) frame of feature `index` (MODEL_FORMAT.md):
/// origin on the parent face, z along its outward normal, x along the
/// parent frame's x projected onto the tangent plane, turned by `rotation`.
Eigen::Affine3d featureFrame(const ModelDocument& doc, std::size_t index, const std::vector<SolvedFeature>& earlier);

/// The features a model constraint mentions (`<feature>.<name>` in its
/// relation, points or value), in the order they appear.
std::vector<std::string> featuresOf(const ModelConstraint& c);

/// A feature model: the document and every feature solved, in creation
/// (= dependency) order. Immutable: operations return a new model and leave
/// this one as it was.
class FeatureModel {
public:
  /// Solves every feature in order; a distance model constraint moves the
  /// later of its two features (its attachment point, along the parent
  /// face) until it holds. Throws FeatureError / DocumentError on failure.
  explicit FeatureModel(ModelDocument doc);

  const ModelDocument& document() const { return doc_; }
  const std::vector<SolvedFeature>& features() const { return solved_; }
  const SolvedFeature* find(const std::string& id) const;

  /// Direct dependencies (Feature Dependency Graph): for each feature, the
  /// features it depends on (its attachment parent; model constraints
  /// relating it to earlier features).
  std::vector<std::vector<int>> dependencyGraph() const;
  /// Every feature depending on `id`, transitively, in model order.
  std::vector<std::string> dependents(const std::string& id) const;
  /// Model constraints referring to the feature.
  std::vector<std::string> constraintsOn(const std::string& id) const;
  /// Precedence rank (DESIGN.md §3): a feature's dependencies precede it;
  /// independent features keep creation order. Lower runs first.
  int precedence(const std::string& id) const;

  /// A relation model constraint evaluated over the solved features'
  /// parameters: both sides and whether it holds (`==` within 1e-9 of the
  /// larger side). Throws FeatureError (stage `model_constraint`) when the
  /// relation cannot be evaluated. The same as on the document
  /// (semform::evaluateRelation): solving takes the document's values.
  struct RelationValue {
    bool holds = true;
    double lhs = 0, rhs = 0;
  };
  RelationValue evaluateRelation(const ModelConstraint& c) const;

  /// Applies one operation, returning the new model (re-solving the changed
  /// feature and its dependents). Throws DocumentError / FeatureError naming
  /// the operation's item; `*this` is untouched either way.
  FeatureModel apply(const Operation& op) const;

private:
  FeatureModel() = default;
  /// Re-solves features from `first` on; those marked in `keep` keep their
  /// current solution.
  void solveFrom(std::size_t first, const std::vector<char>* keep = nullptr);
  void resolveFromConstraint(const ModelConstraint& c);
  /// Evaluates an expression over `<feature>.<parameter>` of solved features.
  double modelValue(const std::string& text, const std::string& constraintId) const;
  /// Resolves `<feature>.<parameter>` names to slots filled from the solved features.
  VariableResolver parameterResolver(std::vector<double>& slots) const;

  ModelDocument doc_;
  std::vector<SolvedFeature> solved_;
};

/// A relation model constraint evaluated on a document's parameter values
/// (each class's defaults where a feature gives none), before anything is
/// solved: FeatureModel::evaluateRelation's rule, and its FeatureError.
FeatureModel::RelationValue evaluateRelation(const ModelDocument& doc, const ModelConstraint& c);

/// Per feature, in order: whether its shape is built on other features'
/// faces (a blend, a wrap), so that it meets them along whole seams or
/// faces (the memory pre-flight counts such pairs refined along all of it).
std::vector<char> builtOnFaces(const FeatureModel& model);

} // namespace semform
