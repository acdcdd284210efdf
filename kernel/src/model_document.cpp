#include "semform/kernel/model_document.h"

#include "semform/nurbs/atomic_write.h"
#include "semform/nurbs/suggest.h"

#include <algorithm>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <unordered_map>

namespace semform {

using nlohmann::json;
namespace fs = std::filesystem;

const FeatureClass* ModelDocument::findClass(const std::string& name) const {
  auto it = classes.find(name);
  return it == classes.end() ? nullptr : it->second.get();
}

int ModelDocument::featureIndex(const std::string& id) const {
  for (std::size_t i = 0; i < features.size(); ++i)
    if (features[i].id == id)
      return static_cast<int>(i);
  return -1;
}

std::vector<std::string> ModelDocument::featureIds() const {
  std::vector<std::string> out;
  for (const auto& f : features)
    out.push_back(f.id);
  return out;
}

std::vector<std::string> ModelDocument::classNames() const {
  std::vector<std::string> out;
  for (const auto& [name, c] : classes)
    out.push_back(name);
  return out;
}

namespace {

/// validateFeature without the duplicate-id check: `comesLater` says
/// whether an id belongs to a feature later in the file.
void validateFeatureAt(const ModelDocument& doc, const FeatureInstance& f, std::size_t index, const std::string& ptr,
                       const std::function<bool(const std::string&)>& comesLater);

bool isIdentifier(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_'))
    return false;
  return std::all_of(s.begin(), s.end(),
                     [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
}

/// Parses an expression at a JSON value (a number or a string), naming the pointer on error.
Expression expressionAt(const JsonView& v, const VariableResolver& resolve) {
  if (v.isNumber())
    return Expression::constant(v.number());
  const std::string text = v.string();
  try {
    return Expression::parse(text, resolve, "expression");
  } catch (const InputError& e) {
    v.fail(e.message());
  }
}

VariableResolver classResolver(const FeatureClass& c) {
  return [&c](const std::string& n) -> std::optional<int> {
    const int i = c.parameterIndex(n);
    return i < 0 ? std::nullopt : std::optional<int>(i);
  };
}

int pointRef(const FeatureClass& c, const JsonView& v) {
  const std::string n = v.string();
  const int i = c.pointIndex(n);
  if (i < 0)
    v.fail("unknown point '" + n + "' (class " + c.name + " defines: " +
           [&] {
             std::string s;
             for (const auto& p : c.pointNames)
               s += (s.empty() ? "" : ", ") + p;
             return s;
           }() +
           ")" + didYouMean(n, c.pointNames));
  return i;
}

int curveRef(const FeatureClass& c, const JsonView& v) {
  const std::string n = v.string();
  const int i = c.curveIndex(n);
  if (i < 0)
    v.fail("unknown curve '" + n + "'");
  return i;
}

void readPointConstraint(FeatureClass& c, const JsonView& v, std::set<std::string>& ids) {
  using K = PointConstraint::Kind;
  PointConstraintDef d;
  d.id = v["id"].string();
  if (!ids.insert(d.id).second)
    v["id"].fail("duplicate constraint id '" + d.id + "'");
  const auto resolve = classResolver(c);
  const char* kinds[] = {"fix", "distance", "angle", "distance_to_line", "equal_distance", "plane"};
  std::string kind;
  for (const char* k : kinds)
    if (v.has(k)) {
      if (!kind.empty())
        v.fail("constraint '" + d.id + "' has both '" + kind + "' and '" + k + "'");
      kind = k;
    }
  if (kind.empty())
    v.fail("constraint '" + d.id + "' needs one of fix, distance, angle, distance_to_line, equal_distance, plane");
  const auto refs = [&](const char* key, std::size_t n) {
    const auto e = v[key].elements(n);
    if (e.size() != n)
      v[key].fail("expected " + std::to_string(n) + " point names");
    for (const auto& p : e)
      d.points.push_back(pointRef(c, p));
  };
  if (kind == "fix") {
    v.expectObject({"id", "fix", "at"});
    d.kind = K::Fix;
    d.points.push_back(pointRef(c, v["fix"]));
    if (auto at = v.optional("at"))
      d.at = at->vec3();
    d.value = Expression::constant(0);
  } else if (kind == "distance" || kind == "angle" || kind == "distance_to_line") {
    v.expectObject({"id", kind.c_str(), "value"});
    d.kind = kind == "distance" ? K::Distance : kind == "angle" ? K::Angle : K::DistanceToLine;
    refs(kind.c_str(), kind == "distance" ? 2 : 3);
    d.value = expressionAt(v["value"], resolve);
  } else if (kind == "equal_distance") {
    v.expectObject({"id", "equal_distance"});
    d.kind = K::EqualDistance;
    const auto pairs = v["equal_distance"].elements(2);
    if (pairs.size() != 2)
      v["equal_distance"].fail("expected two point pairs [[p, q], [r, s]]");
    for (const auto& pr : pairs) {
      const auto e = pr.elements(2);
      if (e.size() != 2)
        pr.fail("expected a point pair [p, q]");
      for (const auto& p : e)
        d.points.push_back(pointRef(c, p));
    }
    d.value = Expression::constant(0);
  } else {
    v.expectObject({"id", "plane", "normal", "through"});
    d.kind = K::Plane;
    for (const auto& p : v["plane"].elements(1))
      d.points.push_back(pointRef(c, p));
    if (auto n = v.optional("normal")) {
      const Vec3 nn = n->vec3();
      if (nn.norm() == 0)
        n->fail("the normal must be a non-zero vector");
      d.normal = nn.normalized();
    }
    if (auto t = v.optional("through")) {
      if (t->isString())
        d.through = c.prototype[static_cast<std::size_t>(pointRef(c, *t))];
      else
        d.through = t->vec3();
    }
    if (!d.normal && d.points.size() < 4)
      v["plane"].fail("a plane without a normal needs at least 4 points to constrain");
    d.value = Expression::constant(0);
  }
  for (std::size_t i = 0; i < d.points.size(); ++i)
    for (std::size_t j = i + 1; j < d.points.size() && d.kind != K::EqualDistance; ++j)
      if (d.points[i] == d.points[j])
        v.fail("constraint '" + d.id + "' names point '" + c.pointNames[static_cast<std::size_t>(d.points[i])] +
               "' twice");
  c.pointConstraints.push_back(std::move(d));
}

void readShape(FeatureClass& c, const JsonView& v) {
  v.expectObject({"extrude", "sweep", "revolve", "skin", "wrap", "blend"});
  if (v.size() != 1)
    v.fail("expected exactly one construction method (extrude, sweep, revolve, skin, wrap, blend)");
  ShapeDef& s = c.shape;
  const auto resolve = classResolver(c);
  if (auto e = v.optional("extrude")) {
    e->expectObject({"profile", "direction", "distance", "up_to", "taper"});
    s.kind = ShapeDef::Kind::Extrude;
    s.profile = curveRef(c, (*e)["profile"]);
    if (auto d = e->optional("direction")) {
      s.direction = d->vec3();
      if (s.direction.norm() == 0)
        d->fail("the direction must be a non-zero vector");
    }
    if (e->has("distance") == e->has("up_to"))
      e->fail("give exactly one of 'distance' and 'up_to'");
    if (auto d = e->optional("distance"))
      s.distance = expressionAt(*d, resolve);
    if (auto u = e->optional("up_to"))
      s.upTo = u->string();
    if (auto t = e->optional("taper"))
      s.taper = expressionAt(*t, resolve);
  } else if (auto w = v.optional("sweep")) {
    w->expectObject({"profile", "path", "twist"});
    s.kind = ShapeDef::Kind::Sweep;
    s.profile = curveRef(c, (*w)["profile"]);
    s.path = curveRef(c, (*w)["path"]);
    if (c.curves[static_cast<std::size_t>(s.path)].options.closed)
      (*w)["path"].fail("the sweep path must be an open curve");
    if (auto t = w->optional("twist"))
      s.twist = expressionAt(*t, resolve);
  } else if (auto r = v.optional("revolve")) {
    r->expectObject({"profile", "axis", "angle"});
    s.kind = ShapeDef::Kind::Revolve;
    s.profile = curveRef(c, (*r)["profile"]);
    const JsonView ax = (*r)["axis"];
    ax.expectObject({"point", "direction"});
    if (ax["point"].isString())
      s.axisPointIndex = pointRef(c, ax["point"]);
    else
      s.axisPoint = ax["point"].vec3();
    s.axisDirection = ax["direction"].vec3();
    if (s.axisDirection.norm() == 0)
      ax["direction"].fail("the axis direction must be a non-zero vector");
    if (auto a = r->optional("angle"))
      s.angle = expressionAt(*a, resolve);
  } else if (auto k = v.optional("skin")) {
    k->expectObject({"sections", "degree"});
    s.kind = ShapeDef::Kind::Skin;
    for (const auto& sec : (*k)["sections"].elements(2))
      s.sections.push_back(curveRef(c, sec));
    if (auto d = k->optional("degree"))
      s.degree = d->integer(1, 5);
  } else if (auto wr = v.optional("wrap")) {
    wr->expectObject({"outline", "thickness"});
    s.kind = ShapeDef::Kind::Wrap;
    s.profile = curveRef(c, (*wr)["outline"]);
    s.distance = expressionAt((*wr)["thickness"], resolve);
  } else {
    const JsonView b = v["blend"];
    b.expectObject({"faces", "radius", "continuity"});
    s.kind = ShapeDef::Kind::Blend;
    const auto fs = b["faces"].elements(2);
    if (fs.size() != 2)
      b["faces"].fail("expected two faces [\"<feature>.<face>\", \"<feature>.<face>\"]");
    for (const auto& fv : fs) {
      const std::string ref = fv.string();
      const auto dot = ref.find('.');
      if (dot == std::string::npos || dot == 0 || dot + 1 == ref.size())
        fv.fail("expected '<feature>.<face>', found '" + ref + "'");
      s.blendFaces.emplace_back(ref.substr(0, dot), ref.substr(dot + 1));
    }
    s.distance = expressionAt(b["radius"], resolve);
    if (auto ct = b.optional("continuity")) {
      const std::string cc = ct->string();
      if (cc != "G1" && cc != "G2")
        ct->fail("expected 'G1' or 'G2'");
      s.blendG2 = cc == "G2";
    }
  }
  // Profiles and sections must be closed curves (a revolve's profile may be
  // an open meridian with its ends on the axis, which the construction checks).
  const auto mustBeClosed = [&](int ci, const char* what) {
    if (!c.curves[static_cast<std::size_t>(ci)].options.closed)
      v.fail(std::string("the ") + what + " curve '" + c.curves[static_cast<std::size_t>(ci)].name +
             "' must be closed");
  };
  if (s.profile >= 0 && s.kind != ShapeDef::Kind::Revolve)
    mustBeClosed(s.profile, s.kind == ShapeDef::Kind::Wrap ? "outline" : "profile");
  for (int sec : s.sections)
    mustBeClosed(sec, "section");
}

ValiditySpec readValidity(const FeatureClass& c, const JsonView& v) {
  ValiditySpec spec;
  v.expectObject({"boundary", "forbid", "curvature", "continuity"});
  const auto face = [&](const JsonView& at, const std::string& f) {
    if (!c.hasFace(f))
      at.fail("unknown face '" + f + "' of class " + c.name + didYouMean(f, c.faceNames()));
  };
  if (auto b = v.optional("boundary")) {
    if (!b->isObject())
      b->fail("expected an object of face: constraint");
    for (const auto& [key, fv] : b->members()) {
      face(fv, key);
      const std::string k = fv.string();
      const auto kind = boundaryKindFromName(k);
      if (!kind)
        fv.fail("unknown boundary constraint '" + k +
                "' (on_boundary, partly_on_boundary, not_on_boundary, partly_not_on_boundary)");
      spec.boundary[key] = *kind;
    }
  }
  if (auto f = v.optional("forbid"))
    for (const auto& e : f->elements()) {
      const std::string k = e.string();
      const auto i = interactionFromName(k);
      if (!i)
        e.fail("unknown interaction type '" + k + "'");
      spec.forbid(*i);
    }
  if (auto cu = v.optional("curvature")) {
    if (!cu->isObject())
      cu->fail("expected an object of face: {max, min}");
    for (const auto& [key, fv] : cu->members()) {
      face(fv, key);
      fv.expectObject({"max", "min"});
      if (!fv.has("max") && !fv.has("min"))
        fv.fail("give 'max' and/or 'min'");
      if (auto m = fv.optional("max"))
        m->positive(true);
      // Curvature limits bound the larger principal curvature's magnitude:
      // a negative minimum would be no constraint at all, so it is refused.
      if (auto m = fv.optional("min"); m && m->number() < 0)
        m->fail("curvature 'min' bounds a magnitude (1/length) and must be at least 0, got " +
                formatNumber(m->number()));
      if (fv.has("max") && fv.has("min") && fv["min"].number() > fv["max"].number())
        fv.fail("curvature 'min' is above 'max': no face can meet both");
      CurvatureLimit& lim = spec.curvature[key];
      if (fv.has("max"))
        lim.max = fv["max"].number();
      if (fv.has("min"))
        lim.min = fv["min"].number();
    }
  }
  if (auto co = v.optional("continuity")) {
    if (!co->isObject())
      co->fail("expected an object of face or \"a|b\": G0/G1/G2");
    for (const auto& [key, fv] : co->members()) {
      const auto bar = key.find('|');
      if (bar == std::string::npos)
        face(fv, key);
      else {
        face(fv, key.substr(0, bar));
        face(fv, key.substr(bar + 1));
      }
      const std::string o = fv.string();
      if (o != "G0" && o != "G1" && o != "G2")
        fv.fail("expected G0, G1 or G2");
      spec.continuity[key] = o[1] - '0';
    }
  }
  return spec;
}

std::shared_ptr<FeatureClass> readClass(const std::string& name, const JsonView& v) {
  auto c = std::make_shared<FeatureClass>();
  c->name = name;
  c->source = v.json();
  if (!isIdentifier(name))
    v.fail("class name '" + name + "' must be an identifier (letters, digits, _)");
  v.expectObject({"nature", "parameters", "algebraic", "points", "point_constraints", "curves", "shape", "faces",
                  "attach_face", "validity"});
  const std::string nature = v["nature"].string();
  if (nature == "additive")
    c->nature = Nature::Additive;
  else if (nature == "subtractive")
    c->nature = Nature::Subtractive;
  else
    v["nature"].fail("expected 'additive' or 'subtractive', found '" + nature + "'");
  if (auto ps = v.optional("parameters")) {
    if (!ps->isObject())
      ps->fail("expected an object of parameter: {default, range}");
    for (const auto& [key, pv] : ps->members()) {
      if (!isIdentifier(key))
        pv.fail("parameter name '" + key + "' must be an identifier");
      pv.expectObject({"default", "range"});
      ParameterDef p;
      p.name = key;
      p.defaultValue = pv["default"].number();
      if (auto r = pv.optional("range")) {
        const auto e = r->elements(2);
        if (e.size() != 2)
          r->fail("expected [min, max]");
        p.range = std::make_pair(e[0].number(), e[1].number());
        if (p.range->first > p.range->second)
          r->fail("range min is larger than max");
        if (p.defaultValue < p.range->first || p.defaultValue > p.range->second)
          pv["default"].fail("the default " + formatNumber(p.defaultValue) + " lies outside the range [" +
                             formatNumber(p.range->first) + ", " + formatNumber(p.range->second) + "]");
      }
      c->parameters.push_back(p);
    }
  }
  const auto resolve = classResolver(*c);
  if (auto al = v.optional("algebraic"))
    for (const auto& e : al->elements()) {
      try {
        c->algebraic.push_back(Relation::parse(e.string(), resolve, "relation"));
      } catch (const DocumentError&) {
        throw;
      } catch (const InputError& err) {
        e.fail(err.message());
      }
    }
  if (auto pts = v.optional("points")) {
    if (!pts->isObject())
      pts->fail("expected an object of point name: [x, y, z]");
    for (const auto& [key, pv] : pts->members()) {
      if (!isIdentifier(key))
        pv.fail("point name '" + key + "' must be an identifier");
      c->pointNames.push_back(key);
      c->prototype.push_back(pv.vec3());
    }
  }
  std::set<std::string> ids;
  if (auto pc = v.optional("point_constraints"))
    for (const auto& e : pc->elements()) {
      e.expectObject({"id", "fix", "at", "distance", "angle", "distance_to_line", "equal_distance", "plane", "value",
                      "normal", "through"});
      readPointConstraint(*c, e, ids);
    }
  if (auto cv = v.optional("curves")) {
    if (!cv->isObject())
      cv->fail("expected an object of curve name: {through, degree, closed}");
    for (const auto& [key, d] : cv->members()) {
      CurveDef cd;
      cd.name = key;
      if (d.has("circle")) {
        d.expectObject({"circle"});
        const JsonView ci = d["circle"];
        ci.expectObject({"center", "through", "normal"});
        cd.circle = true;
        cd.options.closed = true;
        cd.center = pointRef(*c, ci["center"]);
        cd.onCircle = pointRef(*c, ci["through"]);
        if (auto n = ci.optional("normal")) {
          cd.normal = n->vec3();
          if (cd.normal.norm() == 0)
            n->fail("the normal must be a non-zero vector");
          cd.normal.normalize();
        }
        c->curves.push_back(std::move(cd));
        continue;
      }
      d.expectObject({"through", "degree", "closed", "parameterisation"});
      for (const auto& p : d["through"].elements(2))
        cd.through.push_back(pointRef(*c, p));
      if (auto dg = d.optional("degree"))
        cd.options.degree = dg->integer(1, 5);
      if (auto cl = d.optional("closed"))
        cd.options.closed = cl->boolean();
      if (auto pa = d.optional("parameterisation")) {
        const auto named = nurbs::parameterisationNamed(pa->string());
        if (!named)
          pa->fail(std::string("expected ") + nurbs::kParameterisationNames);
        cd.options.parameterisation = *named;
      }
      const std::size_t need = static_cast<std::size_t>(cd.options.degree) + 1;
      if (cd.through.size() < need)
        d["through"].fail("a degree-" + std::to_string(cd.options.degree) + (cd.options.closed ? " closed" : "") +
                          " curve needs at least " + std::to_string(need) + " points");
      c->curves.push_back(std::move(cd));
    }
  }
  readShape(*c, v["shape"]);
  // Faces: every generic face named exactly once.
  const JsonView fv = v["faces"];
  if (!fv.isObject())
    fv.fail("expected an object of class face: generic face");
  const bool full = !(c->shape.kind == ShapeDef::Kind::Revolve && c->shape.angle &&
                      !(c->shape.angle->isConstant() && c->shape.angle->evaluate(nullptr) >= 360));
  const auto generic = genericFaces(c->shape.kind, full);
  std::set<std::string> used;
  for (const auto& [key, g] : fv.members()) {
    const std::string gen = g.string();
    if (std::find(generic.begin(), generic.end(), gen) == generic.end()) {
      std::string list;
      for (const auto& x : generic)
        list += (list.empty() ? "" : ", ") + x;
      g.fail("'" + gen + "' is not a face of a " + shapeKindName(c->shape.kind) + " (its faces: " + list + ")");
    }
    if (!used.insert(gen).second)
      g.fail("generic face '" + gen + "' is named twice");
    c->faces.emplace_back(key, gen);
  }
  for (const auto& g : generic)
    if (!used.count(g))
      fv.fail("the " + std::string(shapeKindName(c->shape.kind)) + "'s face '" + g + "' has no class face name");
  if (auto af = v.optional("attach_face")) {
    c->attachFace = af->string();
    if (!c->hasFace(c->attachFace))
      af->fail("unknown face '" + c->attachFace + "'" + didYouMean(c->attachFace, c->faceNames()));
  }
  if (auto val = v.optional("validity")) {
    c->validity = readValidity(*c, *val);
  }
  return c;
}

FeatureInstance readFeature(const JsonView& v) {
  v.expectObject({"id", "class", "params", "placement", "attach"});
  FeatureInstance f;
  f.id = v["id"].string();
  if (!isIdentifier(f.id))
    v["id"].fail("feature id '" + f.id + "' must be an identifier (letters, digits, _)");
  f.className = v["class"].string();
  if (auto p = v.optional("params")) {
    if (!p->isObject())
      p->fail("expected an object of parameter: number");
    for (const auto& [key, pv] : p->members()) {
      f.params.emplace_back(key, pv.number());
    }
  }
  if (v.has("placement") && v.has("attach"))
    v.fail("feature '" + f.id + "' has both a placement and an attachment");
  if (auto pl = v.optional("placement")) {
    pl->expectObject({"origin", "rotation"});
    Placement P;
    if (auto o = pl->optional("origin"))
      P.origin = o->vec3();
    if (auto r = pl->optional("rotation"))
      P.rotationDeg = r->vec3();
    f.placement = P;
  }
  if (auto at = v.optional("attach")) {
    at->expectObject({"to", "at", "at_uv", "rotation"});
    Attachment A;
    const std::string to = (*at)["to"].string();
    const auto dot = to.find('.');
    if (dot == std::string::npos || dot == 0 || dot + 1 == to.size())
      (*at)["to"].fail("expected '<feature id>.<face name>', found '" + to + "'");
    A.toFeature = to.substr(0, dot);
    A.toFace = to.substr(dot + 1);
    if (at->has("at") && at->has("at_uv"))
      at->fail("give only one of 'at' and 'at_uv'");
    if (auto p = at->optional("at"))
      A.at = p->vec3();
    if (auto uv = at->optional("at_uv")) {
      const auto e = uv->elements(2);
      if (e.size() != 2)
        uv->fail("expected [u, v] in [0, 1]");
      const double u = e[0].number(), w = e[1].number();
      if (u < 0 || u > 1 || w < 0 || w > 1)
        uv->fail("at_uv must lie in [0, 1] x [0, 1]");
      A.atUV = nurbs::Vec2(u, w);
    }
    if (!A.at && !A.atUV)
      at->fail("an attachment needs 'at' or 'at_uv'");
    if (auto r = at->optional("rotation"))
      A.rotationDeg = r->number();
    f.attach = A;
  }
  return f;
}

ModelConstraint readModelConstraint(const JsonView& v) {
  v.expectObject({"id", "relation", "distance", "value"});
  ModelConstraint c;
  c.id = v["id"].string();
  if (v.has("relation") == v.has("distance"))
    v.fail("a model constraint needs exactly one of 'relation' and 'distance'");
  if (auto r = v.optional("relation")) {
    if (v.has("value"))
      v["value"].fail("'value' belongs to distance constraints");
    c.kind = ModelConstraint::Kind::Relation;
    c.relationText = r->string();
  } else {
    c.kind = ModelConstraint::Kind::Distance;
    const auto e = v["distance"].elements(2);
    if (e.size() != 2)
      v["distance"].fail("expected two points [\"<feature>.<point>\", \"<feature>.<point>\"]");
    c.pointA = e[0].string();
    c.pointB = e[1].string();
    const JsonView val = v["value"];
    c.valueText = val.isNumber() ? formatNumber(val.number()) : val.string();
  }
  return c;
}

struct Reader {
  JsonLimits limits;
  std::vector<std::string> stack; // include chain (canonical paths)
  /// The classes of every library read so far, by canonical path: a file
  /// reached along several paths of the include graph is read once (a
  /// graph where each library includes the next twice would otherwise be
  /// read 2^depth times).
  std::map<std::string, std::map<std::string, std::shared_ptr<const FeatureClass>>> libraries;
  std::uintmax_t includedBytes = 0; ///< all included files together, bounded by limits.maxBytes

  const std::map<std::string, std::shared_ptr<const FeatureClass>>& library(const JsonView& e, const fs::path& p,
                                                                            const std::string& canon) {
    if (const auto it = libraries.find(canon); it != libraries.end())
      return it->second;
    if (static_cast<int>(stack.size()) >= limits.maxDepth)
      e.fail("includes are nested deeper than " + std::to_string(limits.maxDepth) + " levels");
    std::error_code ec;
    includedBytes += fs::file_size(p, ec);
    if (!ec && includedBytes > limits.maxBytes)
      e.fail("the included files come to more than " + std::to_string(limits.maxBytes) +
             " bytes in all (the limit of one document)");
    stack.push_back(canon);
    const json inc = readJsonFile(p.string(), limits);
    ModelDocument lib;
    readDocument(inc, p.string(), lib, true);
    stack.pop_back();
    return libraries[canon] = std::move(lib.classes);
  }

  void readDocument(const json& j, const std::string& path, ModelDocument& doc, bool isInclude) {
    const JsonView root(j, path);
    if (isInclude)
      root.expectObject({"semform", "classes", "include"});
    else
      root.expectObject({"semform", "units", "include", "sampling", "classes", "features", "model_constraints"});
    const int version = root["semform"].integer(1, 1000000);
    if (version != 1)
      root["semform"].fail("unsupported format version " + std::to_string(version) + " (this semform reads version 1)");
    if (auto inc = root.optional("include"))
      for (const auto& e : inc->elements()) {
        const std::string rel = e.string();
        if (rel.find('\0') != std::string::npos)
          e.fail("an include path cannot hold a NUL byte");
        const fs::path p = fs::path(path).parent_path() / rel;
        std::error_code ec;
        const std::string canon = fs::weakly_canonical(p, ec).string();
        if (std::find(stack.begin(), stack.end(), canon) != stack.end())
          e.fail("include cycle: '" + rel + "' includes itself (directly or indirectly)");
        std::error_code ex;
        const bool found = fs::exists(p, ex);
        if (ex) // a symlink loop, a folder without permission: say so, not an internal error
          e.fail("cannot read the included file '" + p.string() + "': " + ex.message());
        if (!found)
          e.fail("cannot find the included file '" + p.string() + "'");
        for (const auto& [name, cls] : library(e, p, canon)) {
          // The same library reached twice brings the same classes: no conflict.
          if (const auto it = doc.classes.find(name); it != doc.classes.end() && it->second != cls)
            e.fail("class '" + name + "' is defined twice (here and in an earlier include)");
          doc.classes[name] = cls;
        }
        if (!isInclude)
          doc.includes.push_back(rel);
      }
    if (auto cls = root.optional("classes")) {
      if (!cls->isObject())
        cls->fail("expected an object of class name: class");
      for (const auto& [key, cv] : cls->members()) {
        if (doc.classes.count(key))
          cv.fail("class '" + key + "' is already defined by an include");
        doc.classes[key] = readClass(key, cv);
        doc.ownClasses.push_back(key);
      }
    }
    if (isInclude)
      return;
    if (auto u = root.optional("units")) {
      doc.units = u->string();
      static const char* known[] = {"mm", "cm", "m", "in", "ft", "um"};
      if (std::find(std::begin(known), std::end(known), doc.units) == std::end(known))
        u->fail("unknown units '" + doc.units + "' (mm, cm, m, um, in, ft)");
    }
    if (auto s = root.optional("sampling")) {
      s->expectObject({"voxel_size", "tolerance", "narrow_band"});
      doc.samplingGiven = true;
      if (auto h = s->optional("voxel_size"))
        doc.sampling.voxelSize = h->positive();
      if (auto t = s->optional("tolerance"))
        doc.sampling.tolerance = t->positive();
      if (auto n = s->optional("narrow_band"))
        doc.sampling.narrowBand = n->integer(1, 64);
    }
    if (auto fl = root.optional("features")) {
      const auto fs2 = fl->elements();
      // Every id in the file with its first position (a forward reference
      // is named as such), looked up by hash: a 1000-feature document
      // compared each id with all earlier ones and copied the later ones
      // for each feature.
      std::unordered_map<std::string, std::size_t> firstAt;
      for (std::size_t i = 0; i < fs2.size(); ++i)
        if (fs2[i].isObject() && fs2[i].has("id") && fs2[i]["id"].isString())
          firstAt.emplace(fs2[i]["id"].string(), i);
      for (std::size_t i = 0; i < fs2.size(); ++i) {
        FeatureInstance f = readFeature(fs2[i]);
        const auto first = firstAt.find(f.id);
        if (first != firstAt.end() && first->second < i)
          throw DocumentError(doc.path, fs2[i].pointer() + "/id", "duplicate feature id '" + f.id + "'");
        validateFeatureAt(doc, f, i, fs2[i].pointer(), [&](const std::string& id) {
          const auto at = firstAt.find(id);
          return at != firstAt.end() && at->second > i;
        });
        doc.features.push_back(std::move(f));
      }
    }
    if (auto mc = root.optional("model_constraints")) {
      std::set<std::string> ids;
      for (const auto& e : mc->elements()) {
        ModelConstraint c = readModelConstraint(e);
        if (!ids.insert(c.id).second)
          e["id"].fail("duplicate model constraint id '" + c.id + "'");
        validateModelConstraint(doc, c, e.pointer());
        doc.modelConstraints.push_back(std::move(c));
      }
    }
  }
};

} // namespace

void validateFeature(const ModelDocument& doc, const FeatureInstance& f, std::size_t index, const std::string& ptr,
                     const std::vector<std::string>& laterIds) {
  for (std::size_t j = 0; j < doc.features.size() && j < index; ++j)
    if (doc.features[j].id == f.id)
      throw DocumentError(doc.path, ptr + "/id", "duplicate feature id '" + f.id + "'");
  validateFeatureAt(doc, f, index, ptr, [&](const std::string& id) {
    return std::find(laterIds.begin(), laterIds.end(), id) != laterIds.end();
  });
}

namespace {

void validateFeatureAt(const ModelDocument& doc, const FeatureInstance& f, std::size_t index, const std::string& ptr,
                       const std::function<bool(const std::string&)>& comesLater) {
  const auto fail = [&](const std::string& sub, const std::string& msg) {
    throw DocumentError(doc.path, ptr + sub, msg);
  };
  const FeatureClass* c = doc.findClass(f.className);
  if (!c)
    fail("/class", "unknown class '" + f.className + "'" + didYouMean(f.className, doc.classNames()));
  for (const auto& [name, value] : f.params) {
    const int pi = c->parameterIndex(name);
    if (pi < 0)
      fail("/params/" + jsonPointerEscape(name),
           "class " + c->name + " has no parameter '" + name + "'" + didYouMean(name, c->parameterNames()));
  }
  if (c->shape.kind == ShapeDef::Kind::Blend) {
    // A blend is placed by the faces it joins, which must be earlier features'.
    if (f.placement || f.attach)
      fail("", "a blend feature is positioned by the faces it blends: give it no placement or attachment");
    for (const auto& [feat, face] : c->shape.blendFaces) {
      const int pi = doc.featureIndex(feat);
      if (pi < 0 || static_cast<std::size_t>(pi) >= index)
        fail("/class",
             "class " + c->name + " blends '" + feat + "." + face + "', but '" + feat + "' is not an earlier feature");
      const FeatureClass* pc = doc.findClass(doc.features[static_cast<std::size_t>(pi)].className);
      if (!pc->hasFace(face))
        fail("/class", "feature '" + feat + "' (class " + pc->name + ") has no face '" + face + "'" +
                           didYouMean(face, pc->faceNames()));
    }
    return;
  }
  if (index == 0 && !f.placement)
    fail("", "the first (base) feature '" + f.id + "' needs a placement");
  if (!f.placement && !f.attach)
    fail("", "feature '" + f.id + "' needs a placement or an attachment");
  if (f.attach) {
    const int pi = doc.featureIndex(f.attach->toFeature);
    if (pi < 0 || static_cast<std::size_t>(pi) >= index) {
      bool later = comesLater(f.attach->toFeature);
      for (const auto& g : doc.features)
        later = later || g.id == f.attach->toFeature;
      fail("/attach/to", later || pi >= 0
                             ? "feature '" + f.id + "' attaches to '" + f.attach->toFeature +
                                   "', which comes later: attachments may only refer to earlier features"
                             : "unknown feature '" + f.attach->toFeature + "'" + didYouMean(f.attach->toFeature, [&] {
                                 std::vector<std::string> earlier;
                                 for (std::size_t j = 0; j < index; ++j)
                                   earlier.push_back(doc.features[j].id);
                                 return earlier;
                               }()));
    }
    const FeatureClass* pc = doc.findClass(doc.features[static_cast<std::size_t>(pi)].className);
    if (!pc->hasFace(f.attach->toFace))
      fail("/attach/to", "feature '" + f.attach->toFeature + "' (class " + pc->name + ") has no face '" +
                             f.attach->toFace + "'" + didYouMean(f.attach->toFace, pc->faceNames()));
    if (c->attachFace.empty())
      fail("/attach", "class " + c->name + " declares no attach_face, so its instances cannot be attached");
  }
}

} // namespace

void validateModelConstraint(const ModelDocument& doc, const ModelConstraint& c, const std::string& ptr) {
  const VariableResolver resolve = [&](const std::string& name) -> std::optional<int> {
    const auto dot = name.find('.');
    if (dot == std::string::npos)
      return std::nullopt;
    const int fi = doc.featureIndex(name.substr(0, dot));
    if (fi < 0)
      return std::nullopt;
    const FeatureClass* fc = doc.findClass(doc.features[static_cast<std::size_t>(fi)].className);
    if (fc->parameterIndex(name.substr(dot + 1)) < 0)
      return std::nullopt;
    return 0;
  };
  try {
    if (c.kind == ModelConstraint::Kind::Relation) {
      Relation::parse(c.relationText, resolve, "relation");
    } else {
      Expression::parse(c.valueText, resolve, "value");
      for (const std::string* p : {&c.pointA, &c.pointB}) {
        const auto dot = p->find('.');
        const int fi = dot == std::string::npos ? -1 : doc.featureIndex(p->substr(0, dot));
        if (fi < 0)
          throw InputError("distance", "unknown feature in '" + *p + "' (expected '<feature>.<point>')" +
                                           didYouMean(p->substr(0, dot), doc.featureIds()));
        const FeatureClass* fc = doc.findClass(doc.features[static_cast<std::size_t>(fi)].className);
        if (fc->pointIndex(p->substr(dot + 1)) < 0)
          throw InputError("distance", "class " + fc->name + " has no point '" + p->substr(dot + 1) + "'" +
                                           didYouMean(p->substr(dot + 1), fc->pointNames));
      }
    }
  } catch (const InputError& e) {
    throw DocumentError(doc.path, ptr, "model constraint '" + c.id + "': " + e.message());
  }
}

void applyToDocument(ModelDocument& doc, const Operation& op) {
  // Errors name the file the operation came from and its pointer there.
  const std::string& file = operationFile(op, doc);
  const auto fail = [&](const std::string& sub, const std::string& msg) {
    throw DocumentError(file, op.pointer + sub, msg);
  };
  const auto inOperation = [&](auto&& validate) {
    try {
      validate();
    } catch (const DocumentError& e) {
      throw DocumentError(file, e.pointer(), e.message());
    }
  };
  const auto featureAt = [&]() -> std::size_t {
    const int i = doc.featureIndex(op.feature);
    if (i < 0)
      fail("/feature", "unknown feature '" + op.feature + "'" + didYouMean(op.feature, doc.featureIds()));
    return static_cast<std::size_t>(i);
  };
  switch (op.kind) {
  case Operation::Kind::Modify: {
    const std::size_t i = featureAt();
    const FeatureClass* c = doc.findClass(doc.features[i].className);
    for (const auto& param : op.params)
      if (c->parameterIndex(param.first) < 0)
        fail("/params/" + jsonPointerEscape(param.first), "class " + c->name + " has no parameter '" + param.first +
                                                              "'" + didYouMean(param.first, c->parameterNames()));
    auto& ps = doc.features[i].params;
    for (const auto& param : op.params) { // not a structured binding: clang 14 cannot capture one
      auto it = std::find_if(ps.begin(), ps.end(), [&](const auto& p) { return p.first == param.first; });
      if (it == ps.end())
        ps.push_back(param);
      else
        it->second = param.second;
    }
    break;
  }
  case Operation::Kind::Add:
    inOperation([&] { validateFeature(doc, *op.added, doc.features.size(), op.pointer + "/feature"); });
    doc.features.push_back(*op.added);
    break;
  case Operation::Kind::Remove:
    doc.features.erase(doc.features.begin() + static_cast<std::ptrdiff_t>(featureAt()));
    break;
  case Operation::Kind::AddConstraint: {
    const ModelConstraint& c = *op.constraint;
    for (const auto& e : doc.modelConstraints)
      if (e.id == c.id)
        fail("/constraint/id", "duplicate model constraint id '" + c.id + "'");
    inOperation([&] { validateModelConstraint(doc, c, op.pointer + "/constraint"); });
    doc.modelConstraints.push_back(c);
    break;
  }
  case Operation::Kind::Group: {
    // On a copy: the document changes only when the whole group applies.
    ModelDocument copy = doc;
    for (const Operation& sub : op.ops)
      applyToDocument(copy, sub);
    doc = std::move(copy);
    break;
  }
  case Operation::Kind::RemoveConstraint: {
    auto it = std::find_if(doc.modelConstraints.begin(), doc.modelConstraints.end(),
                           [&](const auto& c) { return c.id == op.constraintId; });
    if (it == doc.modelConstraints.end())
      fail("/constraint", "unknown model constraint '" + op.constraintId + "'" + didYouMean(op.constraintId, [&] {
                            std::vector<std::string> ids;
                            for (const auto& c : doc.modelConstraints)
                              ids.push_back(c.id);
                            return ids;
                          }()));
    doc.modelConstraints.erase(it);
    break;
  }
  }
}

void validateOperations(const ModelDocument& doc, const std::vector<Operation>& ops) {
  ModelDocument copy = doc;
  for (const Operation& op : ops)
    applyToDocument(copy, op);
}

ModelDocument parseModel(const std::string& text, const std::string& path, const JsonLimits& limits) {
  ModelDocument doc;
  doc.path = path;
  Reader r{limits, {}, {}, 0};
  std::error_code ec;
  r.stack.push_back(fs::weakly_canonical(fs::path(path), ec).string());
  r.readDocument(parseJsonText(text, path, limits), path, doc, false);
  return doc;
}

ModelDocument readModel(const std::string& path, const JsonLimits& limits) {
  ModelDocument doc;
  doc.path = path;
  Reader r{limits, {}, {}, 0};
  std::error_code ec;
  r.stack.push_back(fs::weakly_canonical(fs::path(path), ec).string());
  r.readDocument(readJsonFile(path, limits), path, doc, false);
  return doc;
}

nlohmann::ordered_json modelToJson(const ModelDocument& doc) {
  nlohmann::ordered_json j;
  j["semform"] = 1;
  j["units"] = doc.units;
  if (!doc.includes.empty())
    j["include"] = doc.includes;
  if (doc.samplingGiven) {
    nlohmann::ordered_json s;
    s["voxel_size"] = doc.sampling.voxelSize;
    if (doc.sampling.tolerance)
      s["tolerance"] = *doc.sampling.tolerance;
    s["narrow_band"] = doc.sampling.narrowBand;
    j["sampling"] = s;
  }
  if (!doc.ownClasses.empty()) {
    nlohmann::ordered_json cls = nlohmann::ordered_json::object();
    for (const auto& n : doc.ownClasses)
      cls[n] = nlohmann::ordered_json::parse(doc.findClass(n)->source.dump());
    j["classes"] = cls;
  }
  nlohmann::ordered_json fs2 = nlohmann::ordered_json::array();
  const auto vec = [](const Vec3& v) { return nlohmann::ordered_json::array({v.x(), v.y(), v.z()}); };
  for (const auto& f : doc.features) {
    nlohmann::ordered_json o;
    o["id"] = f.id;
    o["class"] = f.className;
    if (!f.params.empty()) {
      nlohmann::ordered_json p = nlohmann::ordered_json::object();
      for (const auto& [k, v] : f.params)
        p[k] = v;
      o["params"] = p;
    }
    if (f.placement)
      o["placement"] = {{"origin", vec(f.placement->origin)}, {"rotation", vec(f.placement->rotationDeg)}};
    if (f.attach) {
      nlohmann::ordered_json a;
      a["to"] = f.attach->toFeature + "." + f.attach->toFace;
      if (f.attach->at)
        a["at"] = vec(*f.attach->at);
      if (f.attach->atUV)
        a["at_uv"] = {f.attach->atUV->x(), f.attach->atUV->y()};
      if (f.attach->rotationDeg != 0)
        a["rotation"] = f.attach->rotationDeg;
      o["attach"] = a;
    }
    fs2.push_back(o);
  }
  j["features"] = fs2;
  if (!doc.modelConstraints.empty()) {
    nlohmann::ordered_json mc = nlohmann::ordered_json::array();
    for (const auto& c : doc.modelConstraints) {
      nlohmann::ordered_json o;
      o["id"] = c.id;
      if (c.kind == ModelConstraint::Kind::Relation)
        o["relation"] = c.relationText;
      else {
        o["distance"] = {c.pointA, c.pointB};
        o["value"] = c.valueText;
      }
      mc.push_back(o);
    }
    j["model_constraints"] = mc;
  }
  return j;
}

void writeModel(const ModelDocument& doc, const std::string& path) {
  nlohmann::ordered_json j = modelToJson(doc);
  // Includes are relative to the file that names them: written to another
  // folder, they are re-expressed from there (so that the copy still loads).
  std::error_code ec;
  const fs::path from = fs::weakly_canonical(fs::absolute(fs::path(doc.path).parent_path(), ec), ec);
  const fs::path to = fs::weakly_canonical(fs::absolute(fs::path(path).parent_path(), ec), ec);
  if (j.contains("include") && from != to)
    for (auto& inc : j["include"]) {
      const fs::path p(inc.get<std::string>());
      if (p.is_absolute())
        continue;
      const fs::path target = fs::weakly_canonical(from / p, ec);
      // Relative when the two folders share more than the root, else absolute.
      const auto common = std::mismatch(target.begin(), target.end(), to.begin(), to.end()).first;
      const fs::path rel = target.lexically_relative(to);
      const bool shareMore = std::distance(target.begin(), common) > 1;
      inc = rel.empty() || !shareMore ? target.string() : rel.string();
    }
  const std::string text = j.dump(2) + "\n";
  writeFileAtomically(path, [&](std::ostream& o) { o << text; });
}

std::vector<Operation> readOperations(const std::string& path, const JsonLimits& limits) {
  return parseOperations(readJsonFile(path, limits), path);
}

namespace {
Operation parseOperation(const JsonView& e, const std::string& file) {
  e.expectObject({"op", "feature", "params", "constraint", "ops"});
  Operation op;
  op.pointer = e.pointer();
  op.file = file;
  const std::string kind = e["op"].string();
  if (kind == "modify") {
    op.kind = Operation::Kind::Modify;
    op.feature = e["feature"].string();
    const JsonView p = e["params"];
    if (!p.isObject())
      p.fail("expected an object of parameter: number");
    for (const auto& [key, pv] : p.members())
      op.params.emplace_back(key, pv.number());
  } else if (kind == "add") {
    op.kind = Operation::Kind::Add;
    op.added = readFeature(e["feature"]);
  } else if (kind == "remove") {
    op.kind = Operation::Kind::Remove;
    op.feature = e["feature"].string();
  } else if (kind == "add_constraint") {
    op.kind = Operation::Kind::AddConstraint;
    op.constraint = readModelConstraint(e["constraint"]);
  } else if (kind == "remove_constraint") {
    op.kind = Operation::Kind::RemoveConstraint;
    op.constraintId = e["constraint"].string();
  } else if (kind == "group") {
    op.kind = Operation::Kind::Group;
    const JsonView list = e["ops"];
    if (!list.isArray())
      list.fail("expected an array of operations (a group's)");
    for (const auto& sub : list.elements()) {
      if (sub.isObject() && sub.has("op") && sub["op"].isString() && sub["op"].string() == "group")
        sub["op"].fail("a group cannot hold a group (list its operations in it)");
      op.ops.push_back(parseOperation(sub, file));
    }
    if (op.ops.empty())
      list.fail("a group needs at least one operation");
  } else {
    e["op"].fail("unknown operation '" + kind + "' (add, modify, remove, add_constraint, remove_constraint, group)");
  }
  return op;
}
} // namespace

Operation groupOf(const std::vector<Operation>& ops) {
  Operation g;
  g.kind = Operation::Kind::Group;
  for (const Operation& o : ops)
    for (Operation& step : operationSteps(o))
      g.ops.push_back(std::move(step));
  if (!ops.empty())
    g.file = ops.front().file;
  return g;
}

std::vector<Operation> parseOperations(const nlohmann::json& j, const std::string& file) {
  const JsonView root(j, file);
  if (!root.isArray())
    root.fail("expected an array of operations");
  std::vector<Operation> ops;
  for (const auto& e : root.elements())
    ops.push_back(parseOperation(e, file));
  return ops;
}

} // namespace semform
