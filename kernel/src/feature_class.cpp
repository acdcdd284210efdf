#include "semform/kernel/feature_class.h"

namespace semform {

std::vector<std::string> genericFaces(ShapeDef::Kind kind, bool fullRevolution) {
  switch (kind) {
  case ShapeDef::Kind::Extrude:
  case ShapeDef::Kind::Sweep: return {"start", "end", "lateral"};
  case ShapeDef::Kind::Revolve:
    return fullRevolution ? std::vector<std::string>{"lateral"} : std::vector<std::string>{"start", "end", "lateral"};
  case ShapeDef::Kind::Skin: return {"first", "last", "lateral"};
  case ShapeDef::Kind::Wrap: return {"bottom", "top", "side"};
  case ShapeDef::Kind::Blend: return {"blend", "contact0", "contact1"};
  }
  return {};
}

const char* shapeKindName(ShapeDef::Kind kind) {
  switch (kind) {
  case ShapeDef::Kind::Extrude: return "extrude";
  case ShapeDef::Kind::Sweep: return "sweep";
  case ShapeDef::Kind::Revolve: return "revolve";
  case ShapeDef::Kind::Skin: return "skin";
  case ShapeDef::Kind::Wrap: return "wrap";
  case ShapeDef::Kind::Blend: return "blend";
  }
  return "?";
}

namespace {
constexpr const char* kBoundaryKindNames[] = {"on_boundary", "partly_on_boundary", "not_on_boundary",
                                              "partly_not_on_boundary"};
constexpr const char* kInteractionNames[] = {"splitting",        "disconnection", "boundary_clearance",
                                             "volume_clearance", "closure",       "absorption",
                                             "geometric",        "transmutation", "topologic"};
} // namespace

const char* boundaryKindName(BoundaryKind k) {
  return kBoundaryKindNames[static_cast<int>(k)];
}
const char* interactionName(Interaction i) {
  return kInteractionNames[static_cast<int>(i)];
}
std::optional<BoundaryKind> boundaryKindFromName(const std::string& name) {
  for (int k = 0; k < 4; ++k)
    if (name == kBoundaryKindNames[k])
      return static_cast<BoundaryKind>(k);
  return std::nullopt;
}
std::optional<Interaction> interactionFromName(const std::string& name) {
  for (int k = 0; k < 9; ++k)
    if (name == kInteractionNames[k])
      return static_cast<Interaction>(k);
  return std::nullopt;
}

namespace {
template <class V, class F> int indexOf(const V& v, F&& match) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (match(v[i]))
      return static_cast<int>(i);
  return -1;
}
} // namespace

int FeatureClass::parameterIndex(const std::string& n) const {
  return indexOf(parameters, [&](const ParameterDef& p) { return p.name == n; });
}
int FeatureClass::pointIndex(const std::string& n) const {
  return indexOf(pointNames, [&](const std::string& p) { return p == n; });
}
int FeatureClass::curveIndex(const std::string& n) const {
  return indexOf(curves, [&](const CurveDef& c) { return c.name == n; });
}
std::string FeatureClass::classFaceOf(const std::string& generic) const {
  for (const auto& [cls, gen] : faces)
    if (gen == generic)
      return cls;
  return "";
}
bool FeatureClass::hasFace(const std::string& classFace) const {
  for (const auto& f : faces)
    if (f.first == classFace)
      return true;
  return false;
}

std::vector<std::string> FeatureClass::parameterNames() const {
  std::vector<std::string> out;
  for (const auto& p : parameters)
    out.push_back(p.name);
  return out;
}

std::vector<std::string> FeatureClass::faceNames() const {
  std::vector<std::string> out;
  for (const auto& f : faces)
    out.push_back(f.first);
  return out;
}

} // namespace semform
