#pragma once

#include "semform/kernel/expression.h"
#include "semform/kernel/point_solver.h"
#include "semform/nurbs/interpolation.h"

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace semform {

enum class Nature { Additive, Subtractive };

/// A face's boundary constraint (MODEL_FORMAT `validity.boundary`).
enum class BoundaryKind { OnBoundary, PartlyOnBoundary, NotOnBoundary, PartlyNotOnBoundary };
/// The nine interaction types (DESIGN.md), as a class's `validity.forbid` lists them.
enum class Interaction {
  Splitting,
  Disconnection,
  BoundaryClearance,
  VolumeClearance,
  Closure,
  Absorption,
  Geometric,
  Transmutation,
  Topologic
};
/// The names the model format uses ("on_boundary", "boundary_clearance", …).
const char* boundaryKindName(BoundaryKind k);
const char* interactionName(Interaction i);
std::optional<BoundaryKind> boundaryKindFromName(const std::string& name);
std::optional<Interaction> interactionFromName(const std::string& name);

/// Limits on a face's larger principal curvature magnitude (1/length).
struct CurvatureLimit {
  std::optional<double> max, min;
};

/// A class's validity specification (MODEL_FORMAT `validity`), read and
/// checked once by the document reader; the checks use it as is. Maps are
/// sorted by face name, the order checks and messages go in.
struct ValiditySpec {
  std::map<std::string, BoundaryKind> boundary;    ///< class face -> constraint
  std::uint32_t forbidden = 0;                     ///< bit per Interaction
  std::map<std::string, CurvatureLimit> curvature; ///< class face -> limits
  std::map<std::string, int> continuity;           ///< face, or "a|b" (the edge between two faces) -> 0, 1, 2 (G0–G2)

  bool forbids(Interaction i) const { return (forbidden >> static_cast<unsigned>(i)) & 1u; }
  void forbid(Interaction i) { forbidden |= 1u << static_cast<unsigned>(i); }
  /// The face's constraint, or null.
  const BoundaryKind* boundaryOf(const std::string& face) const {
    const auto it = boundary.find(face);
    return it == boundary.end() ? nullptr : &it->second;
  }
};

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
  ValiditySpec validity; ///< what semform::validity checks
  nlohmann::json source; ///< the class as written (round trip)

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
