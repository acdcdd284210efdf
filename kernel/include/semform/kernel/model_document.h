#pragma once

#include "semform/kernel/feature_class.h"
#include "semform/kernel/json_reader.h"

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace semform {

/// The model's `sampling` block.
struct Sampling {
  double voxelSize = 0.5;
  std::optional<double> tolerance; ///< default voxelSize / 10
  int narrowBand = 3;
  double effectiveTolerance() const { return tolerance ? *tolerance : voxelSize / 10; }
  /// The voxel size a run samples at: `requested` (a command's --voxel-size,
  /// a session's or a check's option) when positive, else the document's.
  double effectiveVoxelSize(double requested) const { return requested > 0 ? requested : voxelSize; }
};

struct Placement {
  Vec3 origin = Vec3::Zero();
  Vec3 rotationDeg = Vec3::Zero(); ///< about x, then y, then z (R = Rz·Ry·Rx)
};

struct Attachment {
  std::string toFeature, toFace;
  std::optional<Vec3> at;          ///< world point, moved onto the face
  std::optional<nurbs::Vec2> atUV; ///< face parameters in [0, 1]^2
  double rotationDeg = 0;          ///< about the attachment frame's z axis
};

/// A feature instance as written in the model.
struct FeatureInstance {
  std::string id, className;
  std::vector<std::pair<std::string, double>> params; ///< explicit values, in file order
  std::optional<Placement> placement;
  std::optional<Attachment> attach;
};

/// A model constraint: a relation over `<feature>.<parameter>`, or a
/// distance between named points of two features.
struct ModelConstraint {
  std::string id;
  enum class Kind { Relation, Distance } kind = Kind::Relation;
  std::string relationText;
  std::string pointA, pointB; ///< `<feature>.<point>`
  std::string valueText;      ///< distance value (number or expression over feature parameters)
};

/// A modelling operation (MODEL_FORMAT.md, for `semform edit`).
struct Operation {
  enum class Kind { Add, Modify, Remove, AddConstraint, RemoveConstraint, Group } kind = Kind::Modify;
  std::string feature;                                ///< modify / remove
  std::vector<std::pair<std::string, double>> params; ///< modify
  std::optional<FeatureInstance> added;               ///< add
  std::optional<ModelConstraint> constraint;          ///< add_constraint
  std::string constraintId;                           ///< remove_constraint
  /// group: one transaction, applied together and checked once at its end
  /// (how parameters tied by a relation change together).
  std::vector<Operation> ops;
  std::string pointer; ///< where it was read, for messages
  std::string file;    ///< the operations file it was read from ("": the model's)
};

/// A whole model document (MODEL_FORMAT.md v1).
struct ModelDocument {
  std::string path; ///< the file it was read from (for messages and includes)
  std::string units = "mm";
  std::vector<std::string> includes;
  Sampling sampling;
  bool samplingGiven = false;
  /// Every class visible to the model (own and included), by name.
  std::map<std::string, std::shared_ptr<const FeatureClass>> classes;
  std::vector<std::string> ownClasses; ///< classes written in this document, in order
  std::vector<FeatureInstance> features;
  std::vector<ModelConstraint> modelConstraints;

  const FeatureClass* findClass(const std::string& name) const;
  int featureIndex(const std::string& id) const;
  std::vector<std::string> featureIds() const;
  std::vector<std::string> classNames() const;
};

/// Reads a model (or a class library: a document with only `semform` and
/// `classes`). Strict: every error is a DocumentError naming the file and
/// JSON pointer; includes are resolved relative to the including file and
/// include cycles are refused.
ModelDocument readModel(const std::string& path, const JsonLimits& limits = {});
/// Parses model text (for tests and tools); includes resolve against `path`'s folder.
ModelDocument parseModel(const std::string& text, const std::string& path, const JsonLimits& limits = {});
/// Validates a feature instance against the document (class, parameters,
/// attachment target earlier in the list); `index` is its position.
/// `laterIds` (optional) are the ids that follow in the file, so that a
/// forward reference is named as such.
void validateFeature(const ModelDocument& doc, const FeatureInstance& f, std::size_t index, const std::string& pointer,
                     const std::vector<std::string>& laterIds = {});
/// Validates a model constraint against the document's features.
void validateModelConstraint(const ModelDocument& doc, const ModelConstraint& c, const std::string& pointer);

/// The document as JSON (own classes inline, includes kept as includes).
nlohmann::ordered_json modelToJson(const ModelDocument& doc);
/// Writes the document atomically.
void writeModel(const ModelDocument& doc, const std::string& path);

/// The file an operation was read from: its own, else the model's.
inline const std::string& operationFile(const Operation& op, const ModelDocument& doc) {
  return op.file.empty() ? doc.path : op.file;
}

/// Applies one operation to the document alone (no solving): the checks
/// that need no geometry — the feature, parameter, class, face, point and
/// constraint names, duplicate ids, relations that parse — each a
/// DocumentError naming the operation's file and JSON pointer. A removal
/// is not checked for dependents here (that is a validity question,
/// answered on the solved model). `doc` is changed only when it returns.
void applyToDocument(ModelDocument& doc, const Operation& op);
/// Every operation of the list applied in turn to a copy of the document
/// (applyToDocument): a list that names anything that does not exist when
/// its turn comes is refused whole, before any of it is applied.
void validateOperations(const ModelDocument& doc, const std::vector<Operation>& ops);

/// The list as one group (`semform edit --atomic`): its groups' operations
/// in line, checked once at the end.
Operation groupOf(const std::vector<Operation>& ops);

/// The operations a group holds, else the operation itself (groups do not nest).
inline std::vector<Operation> operationSteps(const Operation& op) {
  return op.kind == Operation::Kind::Group ? op.ops : std::vector<Operation>{op};
}

/// Reads an operations list for `semform edit`.
std::vector<Operation> readOperations(const std::string& path, const JsonLimits& limits = {});
/// The same from a parsed JSON value; `file` names it in messages.
std::vector<Operation> parseOperations(const nlohmann::json& j, const std::string& file);

} // namespace semform
