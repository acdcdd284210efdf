#include "geometry_json.h"

#include "semform/nurbs/construction.h"
#include "semform/nurbs/interpolation.h"
#include "semform/nurbs/primitives.h"

#include <cmath>
#include <numbers>

namespace semform::cli {

using namespace semform::nurbs;

namespace {

std::vector<std::string> withExtra(std::vector<std::string> base, const std::vector<std::string>& extra) {
  base.insert(base.end(), extra.begin(), extra.end());
  return base;
}

/// The unique construction key of an object among `keys`.
std::string oneOf(const JsonView& v, const std::vector<std::string>& keys) {
  std::string found;
  for (const auto& k : keys)
    if (v.has(k.c_str())) {
      if (!found.empty())
        v.fail("give only one of '" + found + "' and '" + k + "'");
      found = k;
    }
  if (found.empty()) {
    std::string list;
    for (const auto& k : keys)
      list += (list.empty() ? "" : ", ") + k;
    v.fail("expected one of: " + list);
  }
  return found;
}
} // namespace

NurbsCurve readNurbsCurve(const JsonView& v, const std::vector<std::string>& extraKeys) {
  v.expectObject(withExtra({"degree", "knots", "control_points", "weights"}, extraKeys));
  const int degree = v["degree"].integer(1, kMaxDegree);
  const auto knots = v["knots"].numbers();
  const auto pts = v["control_points"].points();
  std::vector<double> w;
  if (auto wv = v.optional("weights")) {
    // Present means rational: one weight per control point (an empty list
    // is not "no weights").
    w = wv->numbers();
    if (w.size() != pts.size())
      wv->fail("expected one weight per control point (" + std::to_string(pts.size()) + "), found " +
               std::to_string(w.size()));
  }
  return atPointer(v, [&] { return NurbsCurve(degree, knots, pts, w); });
}

NurbsSurface readNurbsSurface(const JsonView& v, const std::vector<std::string>& extraKeys) {
  v.expectObject(withExtra({"degree_u", "degree_v", "knots_u", "knots_v", "control_points", "weights"}, extraKeys));
  const int du = v["degree_u"].integer(1, kMaxDegree);
  const int dv = v["degree_v"].integer(1, kMaxDegree);
  const auto ku = v["knots_u"].numbers();
  const auto kv = v["knots_v"].numbers();
  std::vector<std::vector<Vec3>> P;
  for (const auto& row : v["control_points"].elements())
    P.push_back(row.points());
  std::vector<std::vector<double>> W;
  if (auto wv = v.optional("weights")) {
    const auto rows = wv->elements();
    if (rows.size() != P.size())
      wv->fail("expected one row of weights per row of control points (" + std::to_string(P.size()) + "), found " +
               std::to_string(rows.size()));
    for (std::size_t i = 0; i < rows.size(); ++i) {
      W.push_back(rows[i].numbers());
      if (W.back().size() != P[i].size())
        rows[i].fail("expected one weight per control point of the row (" + std::to_string(P[i].size()) + "), found " +
                     std::to_string(W.back().size()));
    }
  }
  return atPointer(v, [&] { return NurbsSurface(du, dv, ku, kv, P, W); });
}

NurbsCurve readCurve(const JsonView& v) {
  if (!v.isObject())
    v.fail("expected a curve object");
  if (v.has("knots"))
    return readNurbsCurve(v);
  const std::string kind = oneOf(v, {"through", "circle", "arc", "knots"});
  if (kind == "through") {
    v.expectObject({"through", "degree", "closed", "parameterisation", "start_tangent", "end_tangent"});
    InterpolationOptions o;
    if (auto d = v.optional("degree"))
      o.degree = d->integer(1, 5);
    if (auto c = v.optional("closed"))
      o.closed = c->boolean();
    if (auto p = v.optional("parameterisation")) {
      const std::string s = p->string();
      const auto named = parameterisationNamed(s);
      if (!named)
        p->fail(std::string("expected ") + kParameterisationNames + ", found '" + s + "'");
      o.parameterisation = *named;
    }
    if (auto t = v.optional("start_tangent"))
      o.startTangent = t->vec3();
    if (auto t = v.optional("end_tangent"))
      o.endTangent = t->vec3();
    const auto pts = v["through"].points();
    try {
      return interpolate(pts, o);
    } catch (const InputError& e) {
      // Interpolation names points[i] (-> /through/i) or an option (-> /option).
      const std::string& it = e.item();
      if (it.rfind("points", 0) == 0)
        throw DocumentError(v.file(), v.pointer() + "/through" + (it.size() > 6 ? itemToPointer(it.substr(6)) : ""),
                            e.message());
      throw DocumentError(v.file(), v.pointer() + "/" + it, e.message());
    }
  }
  if (kind == "circle") {
    v.expectObject({"circle"});
    const JsonView c = v["circle"];
    c.expectObject({"center", "normal", "radius", "x_axis"});
    const Vec3 center = c["center"].vec3();
    const Vec3 normal = c["normal"].vec3();
    const double r = c["radius"].positive();
    const Vec3 x = c.has("x_axis") ? c["x_axis"].vec3() : Vec3::Zero();
    return atPointer(c, [&] { return makeCircle(center, normal, r, x); });
  }
  v.expectObject({"arc"});
  const JsonView a = v["arc"];
  a.expectObject({"center", "x_axis", "y_axis", "radius", "start", "end"});
  const Vec3 X = a["x_axis"].vec3(), Y = a["y_axis"].vec3();
  if (X.norm() == 0 || Y.norm() == 0 || std::abs(X.normalized().dot(Y.normalized())) > 1e-9)
    a.fail("x_axis and y_axis must be non-zero and perpendicular");
  const Vec3 c = a["center"].vec3();
  const double r = a["radius"].positive();
  const double s = a["start"].number() * std::numbers::pi / 180, e = a["end"].number() * std::numbers::pi / 180;
  return atPointer(a, [&] { return makeArc(c, X.normalized(), Y.normalized(), r, s, e); });
}

Brep readSolid(const JsonView& v, double tol) {
  if (!v.isObject())
    v.fail("expected a solid object");
  const std::string kind = oneOf(v, {"primitive", "extrude", "revolve", "sweep", "skin", "faces"});
  if (kind == "primitive") {
    v.expectObject(
        {"primitive", "size", "radius", "height", "base_radius", "top_radius", "major_radius", "minor_radius"});
    const std::string p = v["primitive"].string();
    if (p == "box")
      return atPointer(v, [&] { return makeBox(v["size"].vec3(), tol); });
    if (p == "cylinder")
      return atPointer(v, [&] { return makeCylinder(v["radius"].positive(), v["height"].positive(), tol); });
    if (p == "cone")
      return atPointer(v, [&] {
        return makeCone(v["base_radius"].positive(), v["top_radius"].positive(true), v["height"].positive(), tol);
      });
    if (p == "sphere")
      return atPointer(v, [&] { return makeSphere(v["radius"].positive(), tol); });
    if (p == "torus")
      return atPointer(v, [&] { return makeTorus(v["major_radius"].positive(), v["minor_radius"].positive(), tol); });
    v["primitive"].fail("unknown primitive '" + p + "' (box, cylinder, cone, sphere, torus)");
  }
  if (kind == "faces") {
    v.expectObject({"faces"});
    std::vector<BrepFace> faces;
    for (const auto& f : v["faces"].elements(1)) {
      f.expectObject({"role", "surface"});
      faces.push_back({readNurbsSurface(f["surface"]), f.has("role") ? f["role"].string() : "", false});
    }
    return atPointer(v["faces"], [&] { return Brep::fromFaces(faces, tol); });
  }
  v.expectObject({kind.c_str()});
  const JsonView c = v[kind.c_str()];
  if (kind == "extrude") {
    c.expectObject({"profile", "direction", "distance", "taper"});
    const NurbsCurve prof = readCurve(c["profile"]);
    const Vec3 dir = c["direction"].vec3();
    const double dist = c["distance"].positive();
    const double taper = c.has("taper") ? c["taper"].number() : 0.0;
    return atPointer(c, [&] { return extrude(prof, dir, dist, taper, tol); });
  }
  if (kind == "revolve") {
    c.expectObject({"profile", "axis", "angle"});
    const NurbsCurve prof = readCurve(c["profile"]);
    const JsonView ax = c["axis"];
    ax.expectObject({"point", "direction"});
    const Vec3 p = ax["point"].vec3(), d = ax["direction"].vec3();
    const double angle = c.has("angle") ? c["angle"].number() : 360.0;
    return atPointer(c, [&] { return revolve(prof, p, d, angle, tol); });
  }
  if (kind == "sweep") {
    c.expectObject({"profile", "path", "twist"});
    const NurbsCurve prof = readCurve(c["profile"]);
    const NurbsCurve path = readCurve(c["path"]);
    const double twist = c.has("twist") ? c["twist"].number() : 0.0;
    return atPointer(c, [&] { return sweep(prof, path, twist, tol); });
  }
  c.expectObject({"sections", "degree"});
  std::vector<NurbsCurve> secs;
  for (const auto& s : c["sections"].elements())
    secs.push_back(readCurve(s));
  const int degree = c.has("degree") ? c["degree"].integer(1, 5) : 3;
  return atPointer(c, [&] { return skin(secs, degree, tol); });
}

} // namespace semform::cli
