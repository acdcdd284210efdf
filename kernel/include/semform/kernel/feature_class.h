#pragma once

#include "semform/kernel/expression.h"
#include "semform/kernel/point_solver.h"
#include "semform/nurbs/interpolation.h"

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace semform {

enum class Nature { Additive, Subtractive };

/// A class parameter: default value and optional range [min, max]
/// (the dimension constraint).
struct ParameterDef {
  std::string name;
  double defaultValue = 0;
  std::optional<std::pair<double, double>> range;
};

/// A point constraint as declared (MODEL_FORMAT.md), its value an expression
/// over the class parameters.
struct PointConstraintDef {
  std::string id;
  PointConstraint::Kind kind = PointConstraint::Kind::Fix;
  std::vector<int> points;     ///< indices into FeatureClass::points
  Expression value;            ///< distance, angle (degrees) or distance to line
  std::optional<Vec3> at;      ///< Fix: explicit position (else the prototype)
  std::optional<Vec3> normal;  ///< Plane
  std::optional<Vec3> through; ///< Plane: a point of the plane
};

/// A NURBS curve interpolating definition points in order, or (a semform
/// extension of the format) an exact circle: centre point, a point on it,
/// and the normal of its plane in the class frame.
struct CurveDef {
  std::string name;
  std::vector<int> through; ///< point indices (interpolation)
  nurbs::InterpolationOptions options;
  bool circle = false;
  int center = -1, onCircle = -1;
  Vec3 normal = Vec3::UnitZ();
};

/// The construction method and its arguments (MODEL_FORMAT.md `shape`).
struct ShapeDef {
  enum class Kind { Extrude, Sweep, Revolve, Skin, Wrap, Blend };
  Kind kind = Kind::Extrude;
  int profile = -1;                   ///< curve index (extrude, sweep, revolve)
  int path = -1;                      ///< curve index (sweep)
  std::vector<int> sections;          ///< curve indices (skin)
  Vec3 direction = Vec3::UnitZ();     ///< extrude
  std::optional<Expression> distance; ///< extrude (absent with up_to)
  std::string upTo;                   ///< extrude: a face of the parent feature
  std::optional<Expression> taper, twist, angle;
  Vec3 axisPoint = Vec3::Zero(), axisDirection = Vec3::UnitZ(); ///< revolve (class frame)
  int axisPointIndex = -1;                                      ///< revolve: axis through a definition point
  int degree = 3;                                               ///< skin
  std::vector<std::pair<std::string, std::string>> blendFaces;  ///< blend: (feature, face), twice
  bool blendG2 = false;                                         ///< blend: G2 asked
};

/// The generic faces a construction produces (MODEL_FORMAT.md).
std::vector<std::string> genericFaces(ShapeDef::Kind kind, bool fullRevolution = true);
const char* shapeKindName(ShapeDef::Kind kind);

/// A feature class: shape, parameters and meaning, validated on reading.
struct FeatureClass {
  std::string name;
  Nature nature = Nature::Additive;
  std::vector<ParameterDef> parameters;
  std::vector<Relation> algebraic;
  std::vector<std::string> pointNames;
  std::vector<Vec3> prototype;
  std::vector<PointConstraintDef> pointConstraints;
  std::vector<CurveDef> curves;
  ShapeDef shape;
  std::vector<std::pair<std::string, std::string>> faces; ///< class face name -> generic face
  std::string attachFace;
  nlohmann::json validity; ///< validated structure, interpreted by semform::validity
  nlohmann::json source;   ///< the class as written (round trip)

  int parameterIndex(const std::string& n) const;
  int pointIndex(const std::string& n) const;
  int curveIndex(const std::string& n) const;
  /// The class face carrying this generic face, or empty.
  std::string classFaceOf(const std::string& generic) const;
  bool hasFace(const std::string& classFace) const;
  std::vector<std::string> parameterNames() const;
  std::vector<std::string> faceNames() const; ///< the class's face names
};

} // namespace semform
