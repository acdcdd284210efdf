#include "semform/kernel/feature_model.h"

#include "semform/nurbs/blend.h"
#include "semform/nurbs/construction.h"
#include "semform/nurbs/interpolation.h"
#include "semform/nurbs/primitives.h"
#include "semform/nurbs/projection.h"
#include "semform/nurbs/suggest.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <numbers>
#include <optional>
#include <set>
#include <tbb/parallel_for.h>

namespace semform {

using namespace semform::nurbs;

namespace {

Eigen::Matrix3d rotationXYZ(const Vec3& deg) {
  const Vec3 r = deg * (std::numbers::pi / 180.0);
  return (Eigen::AngleAxisd(r.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(r.y(), Vec3::UnitY()) *
          Eigen::AngleAxisd(r.x(), Vec3::UnitX()))
      .toRotationMatrix();
}

std::string joinIds(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v)
    s += (s.empty() ? "" : ", ") + x;
  return s;
}
} // namespace

std::vector<double> parameterValues(const FeatureClass& c, const std::vector<std::pair<std::string, double>>& params) {
  std::vector<double> v;
  for (const auto& p : c.parameters)
    v.push_back(p.defaultValue);
  for (const auto& [name, value] : params) {
    const int i = c.parameterIndex(name);
    if (i >= 0)
      v[static_cast<std::size_t>(i)] = value;
  }
  return v;
}

namespace {
/// Per curve, the parameters it must be interpolated at ("" for its own).
/// A skin's interpolated sections through the same number of points (same
/// degree and closure) share theirs, the mean of each section's own: the
/// i-th points of all sections then sit at one parameter, so the loft joins
/// corner to corner (as OCCT's ThruSections does) instead of twisting where
/// the sections' proportions differ.
std::vector<std::vector<double>> skinSectionParameters(const FeatureClass& c, const std::vector<Vec3>& P) {
  std::vector<std::vector<double>> out(c.curves.size());
  const auto& secs = c.shape.sections;
  if (c.shape.kind != ShapeDef::Kind::Skin || secs.size() < 2)
    return out;
  const auto curve = [&](int si) -> const CurveDef& { return c.curves[static_cast<std::size_t>(si)]; };
  const CurveDef& first = curve(secs[0]);
  for (int si : secs) {
    const CurveDef& cd = curve(si);
    if (cd.circle || !cd.options.parameters.empty() || cd.through.size() != first.through.size() ||
        cd.options.degree != first.options.degree || cd.options.closed != first.options.closed)
      return out;
  }
  std::vector<double> mean;
  for (int si : secs) {
    const CurveDef& cd = curve(si);
    std::vector<Vec3> pts;
    for (int i : cd.through)
      pts.push_back(P[static_cast<std::size_t>(i)]);
    std::vector<double> t;
    try {
      t = interpolationParameters(pts, cd.options.closed, cd.options.parameterisation);
    } catch (const InputError&) {
      return out; // coincident points: reported by the interpolation itself
    }
    mean.resize(t.size(), 0.0);
    for (std::size_t k = 0; k < t.size(); ++k)
      mean[k] += t[k] / static_cast<double>(secs.size());
  }
  mean.front() = 0.0;
  mean.back() = 1.0;
  for (int si : secs)
    out[static_cast<std::size_t>(si)] = mean;
  return out;
}

/// True when every control point of S lies within tol of the plane (o, n).
bool isPlanarAt(const NurbsSurface& S, const Vec3& o, const Vec3& n, double tol) {
  for (std::size_t i = 0; i < S.countU(); ++i)
    for (std::size_t j = 0; j < S.countV(); ++j)
      if (std::abs((S.controlPoint(i, j) - o).dot(n)) > tol)
        return false;
  return true;
}

/// An extrusion placed in the world whose start conforms to `startOn` and
/// whose end (up_to) lies on `endOn`, when given.
Brep conformingExtrusion(const NurbsCurve& profile, const Vec3& dir, double distance, double taper,
                         const NurbsSurface* startOn, const NurbsSurface* endOn, double fitTol, double tol) {
  NurbsCurve endCurve;
  NurbsSurface endCap;
  if (endOn) {
    endCurve = projectAlong(profile, dir, *endOn, fitTol);
    endCap = projectAlong(makePlanarCap(profile, tol, "profile"), endCurve, dir, *endOn, fitTol);
  } else {
    const Brep nominal = extrude(profile, dir, distance, taper, tol);
    endCap = nominal.faces()[static_cast<std::size_t>(nominal.findFace("end"))].surface;
    endCurve = endCap.isoCurveAtV(endCap.vStart());
  }
  NurbsCurve startCurve = profile;
  NurbsSurface startCap = makePlanarCap(profile, tol, "profile");
  if (startOn) {
    startCurve = projectAlong(profile, dir, *startOn, fitTol);
    startCap = projectAlong(startCap, startCurve, dir, *startOn, fitTol);
  }
  std::vector<BrepFace> faces{
      {startCap, "start", false}, {endCap, "end", false}, {makeRuledSurface(startCurve, endCurve), "lateral", false}};
  return Brep::fromFaces(std::move(faces), tol);
}
} // namespace

SolvedFeature solveClassShape(const FeatureClass& c, const std::vector<double>& values, const std::string& id,
                              const ShapeContext* ctx) {
  SolvedFeature sf;
  sf.id = id;
  sf.className = c.name;
  for (std::size_t i = 0; i < c.parameters.size(); ++i)
    sf.parameters.emplace_back(c.parameters[i].name, values[i]);
  // 1. Definition points, prototype-driven.
  PointSystem sys;
  sys.names = c.pointNames;
  sys.prototype = c.prototype;
  std::vector<double> defaults;
  for (const auto& p : c.parameters)
    defaults.push_back(p.defaultValue);
  const auto evalAt = [&](const Expression& e, const std::vector<double>& vals, const std::string& cid) {
    try {
      return e.evaluate(vals.data());
    } catch (const InputError& err) {
      throw FeatureError(id, "solver", "constraint '" + cid + "': " + err.message(), {cid});
    }
  };
  for (const auto& d : c.pointConstraints) {
    PointConstraint pc;
    pc.id = d.id;
    pc.kind = d.kind;
    pc.points = d.points;
    pc.value = evalAt(d.value, values, d.id);
    pc.at = d.at ? *d.at : c.prototype[static_cast<std::size_t>(d.points[0])];
    pc.hasNormal = d.normal.has_value();
    if (d.normal)
      pc.normal = *d.normal;
    pc.hasThrough = d.through.has_value();
    if (d.through)
      pc.through = *d.through;
    if ((pc.kind == PointConstraint::Kind::Distance || pc.kind == PointConstraint::Kind::DistanceToLine) &&
        pc.value < 0)
      throw FeatureError(id, "solver",
                         "constraint '" + d.id + "' asks for a negative distance (" + formatNumber(pc.value) + ")",
                         {d.id});
    sys.constraints.push_back(pc);
  }
  // Continuation in parameter space: every constraint value follows the
  // parameters from their defaults (where the prototype holds) to `values`.
  const auto valuesAt = [&](double t) {
    std::vector<double> params(values.size()), out;
    for (std::size_t i = 0; i < values.size(); ++i)
      params[i] = (1 - t) * defaults[i] + t * values[i];
    for (const auto& d : c.pointConstraints)
      out.push_back(evalAt(d.value, params, d.id));
    return out;
  };
  sf.solve = solvePoints(sys, valuesAt);
  if (sf.solve.status != PointSolveStatus::Solved) {
    std::vector<std::string> ids = sf.solve.conflicting;
    for (const auto& r : sf.solve.residuals)
      if (std::abs(r.residual) > 1e-6 && std::find(ids.begin(), ids.end(), r.id) == ids.end())
        ids.push_back(r.id);
    throw FeatureError(id, "solver", "class " + c.name + ": " + sf.solve.message, ids);
  }
  if (!sf.solve.redundant.empty())
    sf.warnings.push_back("redundant point constraints (implied by others): " + joinIds(sf.solve.redundant));
  const std::vector<Vec3>& P = sf.solve.points;
  Box3 box;
  for (const auto& p : P)
    box.extend(p);
  const double tol = 1e-6 * std::max(1.0, box.diagonal());
  // 2. Curves through the points.
  const std::vector<std::vector<double>> sharedParameters = skinSectionParameters(c, P);
  std::vector<NurbsCurve> curves;
  for (const auto& cd : c.curves) {
    if (cd.circle) {
      const Vec3 ctr = P[static_cast<std::size_t>(cd.center)], on = P[static_cast<std::size_t>(cd.onCircle)];
      Vec3 x = on - ctr;
      x -= x.dot(cd.normal) * cd.normal;
      if (x.norm() <= tol)
        throw FeatureError(id, "shape",
                           "circle '" + cd.name + "': point '" + c.pointNames[static_cast<std::size_t>(cd.onCircle)] +
                               "' lies on the centre's normal line, so the radius is zero");
      curves.push_back(makeCircle(ctr, cd.normal, x.norm(), x));
      continue;
    }
    std::vector<Vec3> pts;
    for (int i : cd.through)
      pts.push_back(P[static_cast<std::size_t>(i)]);
    // Consecutive points the solver put (numerically) on top of each other:
    // interpolation would succeed on the round-off and build a degenerate shape.
    for (std::size_t k = 0; k < pts.size(); ++k) {
      const std::size_t next = k + 1 < pts.size() ? k + 1 : (cd.options.closed ? 0 : k);
      if (next != k && (pts[next] - pts[k]).norm() <= tol)
        throw FeatureError(id, "shape",
                           "curve '" + cd.name + "': points '" + c.pointNames[static_cast<std::size_t>(cd.through[k])] +
                               "' and '" + c.pointNames[static_cast<std::size_t>(cd.through[next])] + "' coincide");
    }
    try {
      InterpolationOptions options = cd.options;
      if (!sharedParameters[curves.size()].empty())
        options.parameters = sharedParameters[curves.size()];
      curves.push_back(interpolate(pts, options));
    } catch (const InputError& e) {
      std::string msg = e.message();
      if (e.item().rfind("points[", 0) == 0) {
        const int k = std::stoi(e.item().substr(7));
        msg = "point '" + c.pointNames[static_cast<std::size_t>(cd.through[static_cast<std::size_t>(k)])] + "': " + msg;
      }
      throw FeatureError(id, "shape", "curve '" + cd.name + "': " + msg);
    }
  }
  // 3. The construction.
  const ShapeDef& s = c.shape;
  const auto evalShape = [&](const std::optional<Expression>& e, double dflt, const char* what) {
    if (!e)
      return dflt;
    try {
      return e->evaluate(values.data());
    } catch (const InputError& err) {
      throw FeatureError(id, "shape", std::string(what) + ": " + err.message());
    }
  };
  Brep brep;
  bool placedInWorld = false;
  try {
    switch (s.kind) {
    case ShapeDef::Kind::Extrude: {
      const NurbsCurve& prof = curves[static_cast<std::size_t>(s.profile)];
      const double taper = evalShape(s.taper, 0, "taper");
      if (!s.upTo.empty() && (!ctx || !ctx->upToSurface))
        throw FeatureError(id, "shape",
                           "the extrusion goes up_to face '" + s.upTo +
                               "' of its parent, so the feature must be attached");
      if (!s.upTo.empty() && taper != 0)
        throw FeatureError(id, "shape", "an up_to extrusion cannot also be tapered");
      const bool attachedByStart = ctx && ctx->attachSurface && c.attachFace == c.classFaceOf("start");
      const bool conform = attachedByStart &&
                           !isPlanarAt(*ctx->attachSurface, ctx->frame.translation(), ctx->frame.linear().col(2), tol);
      if (ctx && (conform || !s.upTo.empty())) {
        // Built in world space directly: the parent faces are there.
        placedInWorld = true;
        brep = conformingExtrusion(prof.transformed(ctx->frame), ctx->frame.linear() * s.direction,
                                   evalShape(s.distance, 0, "distance"), taper, conform ? ctx->attachSurface : nullptr,
                                   s.upTo.empty() ? nullptr : ctx->upToSurface, ctx->fitTolerance, tol);
      } else {
        brep = extrude(prof, s.direction, evalShape(s.distance, 0, "distance"), taper, tol);
      }
      break;
    }
    case ShapeDef::Kind::Sweep:
      brep = sweep(curves[static_cast<std::size_t>(s.profile)], curves[static_cast<std::size_t>(s.path)],
                   evalShape(s.twist, 0, "twist"), tol);
      break;
    case ShapeDef::Kind::Revolve: {
      const Vec3 ap = s.axisPointIndex >= 0 ? P[static_cast<std::size_t>(s.axisPointIndex)] : s.axisPoint;
      brep = revolve(curves[static_cast<std::size_t>(s.profile)], ap, s.axisDirection, evalShape(s.angle, 360, "angle"),
                     tol);
      break;
    }
    case ShapeDef::Kind::Skin: {
      std::vector<NurbsCurve> secs;
      for (int i : s.sections)
        secs.push_back(curves[static_cast<std::size_t>(i)]);
      brep = skin(secs, s.degree, tol);
      break;
    }
    case ShapeDef::Kind::Wrap: {
      // The outline, drawn in the class frame, is projected along the
      // attachment frame's -z onto the parent face (bottom) and onto its
      // offset by the thickness (top): the volume between them follows the
      // parent surface. Additive wraps grow outward, subtractive ones inward.
      if (!ctx || !ctx->attachSurface)
        throw FeatureError(id, "shape", "a wrap feature must be attached to a parent face");
      const double thickness = evalShape(s.distance, 0, "thickness");
      if (!(thickness > 0))
        throw FeatureError(id, "shape", "the wrap thickness must be positive (got " + formatNumber(thickness) + ")");
      const double outward = ctx->attachReversed ? -1.0 : 1.0;
      const double offset = thickness * outward * (c.nature == Nature::Additive ? 1.0 : -1.0);
      const NurbsCurve outline = curves[static_cast<std::size_t>(s.profile)].transformed(ctx->frame);
      const Vec3 dir = -ctx->frame.linear().col(2);
      const NurbsSurface& S = *ctx->attachSurface;
      const NurbsCurve bottom = projectAlong(outline, dir, S, ctx->fitTolerance);
      const NurbsCurve top = projectAlong(outline, dir, S, ctx->fitTolerance, offset);
      const NurbsSurface fan = makePlanarCap(outline, tol, "outline");
      std::vector<BrepFace> wf{{projectAlong(fan, bottom, dir, S, ctx->fitTolerance), "bottom", false},
                               {projectAlong(fan, top, dir, S, ctx->fitTolerance, offset), "top", false},
                               {makeRuledSurface(bottom, top), "side", false}};
      brep = Brep::fromFaces(std::move(wf), tol);
      placedInWorld = true;
      break;
    }
    case ShapeDef::Kind::Blend: {
      if (!ctx || !ctx->blendFaces[0] || !ctx->blendFaces[1])
        throw FeatureError(id, "shape", "a blend needs the two faces it joins in the model");
      if (s.blendG2)
        throw FeatureError(id, "shape", "G2 blends are not available in this version of semform; declare the blend G1");
      brep = makeCornerBlend(*ctx->blendFaces[0], *ctx->blendFaces[1], evalShape(s.distance, 0, "radius"),
                             ctx->fitTolerance, tol);
      placedInWorld = true;
      break;
    }
    }
  } catch (const FeatureError&) {
    throw;
  } catch (const InputError& e) {
    throw FeatureError(id, "shape", "class " + c.name + ", " + shapeKindName(s.kind) + " " + e.what());
  }
  // 4. Class face names on the generic faces.
  // (Renaming keeps the edges and orientation: no second watertightness pass.)
  std::vector<std::string> roles;
  for (const auto& f : brep.faces()) {
    roles.push_back(c.classFaceOf(f.role));
    if (roles.back().empty())
      throw FeatureError(id, "shape",
                         "the construction produced face '" + f.role + "', which class " + c.name + " does not name");
  }
  sf.brep = brep.withRoles(roles);
  for (std::size_t i = 0; i < P.size(); ++i)
    sf.points.emplace_back(c.pointNames[i], P[i]);
  if (ctx) {
    sf.frame = ctx->frame;
    if (!placedInWorld)
      sf.brep = sf.brep.transformed(ctx->frame);
    for (auto& [n, p] : sf.points)
      p = ctx->frame * p;
  }
  return sf;
}

namespace {
/// Whether the solved feature `s` (an element of `solved`, which lines up
/// with the document's features) is an instance of a subtractive class.
bool isSubtractive(const ModelDocument& doc, const std::vector<SolvedFeature>& solved, const SolvedFeature& s) {
  const FeatureClass* c = doc.findClass(doc.features[static_cast<std::size_t>(&s - solved.data())].className);
  return c && c->nature == Nature::Subtractive;
}
} // namespace

Eigen::Affine3d featureFrame(const ModelDocument& doc, std::size_t index, const std::vector<SolvedFeature>& earlier) {
  const FeatureInstance& f = doc.features[index];
  Eigen::Affine3d T = Eigen::Affine3d::Identity();
  if (!f.placement && !f.attach)
    return T; // blends: placed by the faces they join
  if (f.placement) {
    T.linear() = rotationXYZ(f.placement->rotationDeg);
    T.translation() = f.placement->origin;
    return T;
  }
  const Attachment& a = *f.attach;
  const SolvedFeature* parent = nullptr;
  for (const auto& e : earlier)
    if (e.id == a.toFeature)
      parent = &e;
  if (!parent)
    throw FeatureError(f.id, "attachment", "the parent feature '" + a.toFeature + "' is not solved");
  const int fi = parent->brep.findFace(a.toFace);
  if (fi < 0)
    throw FeatureError(f.id, "attachment",
                       "feature '" + a.toFeature + "' has no face '" + a.toFace + "'" + didYouMean(a.toFace, [&] {
                         std::vector<std::string> roles;
                         for (const auto& face : parent->brep.faces())
                           roles.push_back(face.role);
                         return roles;
                       }()));
  const BrepFace& face = parent->brep.faces()[static_cast<std::size_t>(fi)];
  const NurbsSurface& S = face.surface;
  double u, v;
  if (a.at) {
    const auto cp = S.closestPoint(*a.at);
    u = cp.u;
    v = cp.v;
  } else {
    const double a0 = a.atUV->x(), a1 = a.atUV->y();
    const Vec3 c0 = S.point(S.uStart(), S.vEnd()), c1 = S.point(0.5 * (S.uStart() + S.uEnd()), S.vEnd());
    if ((c0 - c1).norm() <= 1e-9 * std::max(1.0, S.controlBounds().diagonal())) {
      // A planar cap collapsed at its centre (a "fan"): its own parameters are
      // polar, so at_uv means fractions of the face's bounding rectangle
      // along the parent frame's x and y axes (0.5, 0.5 is the middle).
      const Vec3 n =
          face.outwardNormal(S.uStart() + 0.5 * (S.uEnd() - S.uStart()), S.vStart() + 0.5 * (S.vEnd() - S.vStart()));
      Vec3 ex = parent->frame.linear().col(0);
      ex -= ex.dot(n) * n;
      if (ex.norm() < 1e-9)
        ex = anyPerpendicular(n);
      ex.normalize();
      const Vec3 ey = n.cross(ex);
      double lo0 = 1e300, hi0 = -1e300, lo1 = 1e300, hi1 = -1e300;
      for (int k = 0; k <= 256; ++k) {
        const Vec3 q = S.point(S.uStart() + (S.uEnd() - S.uStart()) * k / 256.0, S.vStart());
        lo0 = std::min(lo0, q.dot(ex)), hi0 = std::max(hi0, q.dot(ex));
        lo1 = std::min(lo1, q.dot(ey)), hi1 = std::max(hi1, q.dot(ey));
      }
      const Vec3 base = c0 - c0.dot(ex) * ex - c0.dot(ey) * ey;
      const Vec3 target = base + (lo0 + a0 * (hi0 - lo0)) * ex + (lo1 + a1 * (hi1 - lo1)) * ey;
      const auto cp = S.closestPoint(target);
      u = cp.u;
      v = cp.v;
    } else {
      u = S.uStart() + a0 * (S.uEnd() - S.uStart());
      v = S.vStart() + a1 * (S.vEnd() - S.vStart());
    }
  }
  const Vec3 o = S.point(u, v);
  // "Outward" is out of the material (MODEL_FORMAT.md): on a subtractive
  // parent (a pocket, a slot) that is into its void, against the normal of
  // the parent's own solid, so a hole on a pocket floor goes down into the
  // material and a boss there stands up inside the pocket.
  const Vec3 z = face.outwardNormal(u, v) * (isSubtractive(doc, earlier, *parent) ? -1.0 : 1.0);
  if (z.norm() == 0)
    throw FeatureError(f.id, "attachment", "the parent face '" + a.toFace + "' has no normal at the attachment point");
  Vec3 x = parent->frame.linear().col(0);
  x -= x.dot(z) * z;
  if (x.norm() < 1e-9) {
    x = parent->frame.linear().col(1);
    x -= x.dot(z) * z;
  }
  x.normalize();
  x = Eigen::AngleAxisd(a.rotationDeg * std::numbers::pi / 180.0, z) * x;
  const Vec3 y = z.cross(x);
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = o;
  return T;
}

FeatureModel::FeatureModel(ModelDocument doc) : doc_(std::move(doc)) {
  solveFrom(0);
}

void FeatureModel::solveFrom(std::size_t first, const std::vector<char>* keep) {
  // Features the change cannot reach keep their solution (same order, so
  // the old list lines up with the new one).
  std::vector<SolvedFeature> old;
  if (keep)
    old = std::move(solved_);
  solved_.resize(first);
  if (keep)
    std::move(old.begin(), old.begin() + static_cast<std::ptrdiff_t>(first), solved_.begin());
  const auto kept = [&](std::size_t i) { return keep && i < keep->size() && (*keep)[i] && i < old.size(); };
  // The distance model constraints whose later feature is feature i: they
  // move it (taking precedence over its attachment position).
  const auto distancesMoving = [&](std::size_t i) {
    std::vector<const ModelConstraint*> out;
    for (const auto& mc : doc_.modelConstraints) {
      if (mc.kind != ModelConstraint::Kind::Distance)
        continue;
      const int ia = doc_.featureIndex(mc.pointA.substr(0, mc.pointA.find('.')));
      const int ib = doc_.featureIndex(mc.pointB.substr(0, mc.pointB.find('.')));
      if (std::max(ia, ib) == static_cast<int>(i) && std::min(ia, ib) >= 0 && ia != ib)
        out.push_back(&mc);
    }
    return out;
  };
  // Features placed in the world (no attachment, no blended faces, no
  // distance constraint moving them) need no other feature: they are solved
  // side by side first, and the loop below takes each result (or rethrows
  // its failure) where it comes in order. One by one, a model of a hundred
  // placed rods spent 5 % of `semform cells` solving on one core.
  std::vector<std::optional<SolvedFeature>> presolved(doc_.features.size());
  std::vector<std::exception_ptr> prefailed(doc_.features.size());
  {
    std::vector<std::size_t> free;
    for (std::size_t i = first; i < doc_.features.size(); ++i) {
      const FeatureInstance& f = doc_.features[i];
      const FeatureClass* c = doc_.findClass(f.className);
      if (!kept(i) && c && f.placement && !f.attach && c->shape.blendFaces.empty() && distancesMoving(i).empty())
        free.push_back(i);
    }
    if (free.size() > 1)
      tbb::parallel_for(std::size_t{0}, free.size(), [&](std::size_t k) {
        const std::size_t i = free[k];
        const FeatureInstance& f = doc_.features[i];
        const FeatureClass* c = doc_.findClass(f.className);
        try {
          ShapeContext ctx;
          ctx.frame = featureFrame(doc_, i, solved_); // from the placement alone
          ctx.fitTolerance = doc_.sampling.effectiveTolerance();
          presolved[i] = solveClassShape(*c, parameterValues(*c, f.params), f.id, &ctx);
        } catch (...) {
          prefailed[i] = std::current_exception();
        }
      });
  }
  for (std::size_t i = first; i < doc_.features.size(); ++i) {
    if (kept(i)) {
      solved_.push_back(std::move(old[i]));
      continue;
    }
    if (prefailed[i])
      std::rethrow_exception(prefailed[i]);
    if (presolved[i]) {
      solved_.push_back(std::move(*presolved[i]));
      continue;
    }
    // The attachment point (or placement) is moved until the distance
    // constraints on this feature hold.
    FeatureInstance f = doc_.features[i];
    const FeatureClass* c = doc_.findClass(f.className);
    const std::vector<const ModelConstraint*> distances = distancesMoving(i);
    SolvedFeature sf;
    for (int iter = 0;; ++iter) {
      ShapeContext ctx;
      {
        // The frame of the instance as moved so far (without copying the document).
        std::swap(doc_.features[i], f);
        struct Restore {
          FeatureInstance& a;
          FeatureInstance& b;
          ~Restore() { std::swap(a, b); }
        } restore{doc_.features[i], f};
        ctx.frame = featureFrame(doc_, i, solved_);
      }
      ctx.fitTolerance = doc_.sampling.effectiveTolerance();
      for (std::size_t k = 0; k < c->shape.blendFaces.size() && k < 2; ++k) {
        const SolvedFeature* bf = find(c->shape.blendFaces[k].first);
        const int fi = bf ? bf->brep.findFace(c->shape.blendFaces[k].second) : -1;
        if (fi < 0)
          throw FeatureError(f.id, "shape",
                             "the blended face '" + c->shape.blendFaces[k].first + "." + c->shape.blendFaces[k].second +
                                 "' is missing");
        ctx.blendFaces[k] = &bf->brep.faces()[static_cast<std::size_t>(fi)];
      }
      if (f.attach) {
        const SolvedFeature* parent = find(f.attach->toFeature);
        const auto& attachFace =
            parent->brep.faces()[static_cast<std::size_t>(parent->brep.findFace(f.attach->toFace))];
        ctx.attachSurface = &attachFace.surface;
        // Out of the material: flipped on a subtractive parent (see featureFrame).
        ctx.attachReversed = attachFace.reversed != isSubtractive(doc_, solved_, *parent);
        if (!c->shape.upTo.empty()) {
          const int ui = parent->brep.findFace(c->shape.upTo);
          if (ui < 0)
            throw FeatureError(f.id, "shape",
                               "up_to names face '" + c->shape.upTo + "', which the parent '" + parent->id +
                                   "' does not have");
          ctx.upToSurface = &parent->brep.faces()[static_cast<std::size_t>(ui)].surface;
        }
      }
      sf = solveClassShape(*c, parameterValues(*c, f.params), f.id, &ctx);
      // The largest violation among the distance constraints, and the move that fixes it.
      double worst = 0;
      Vec3 shift = Vec3::Zero();
      std::string worstId;
      for (const ModelConstraint* mc : distances) {
        const bool mineIsB = doc_.featureIndex(mc->pointB.substr(0, mc->pointB.find('.'))) == static_cast<int>(i);
        const std::string& mineRef = mineIsB ? mc->pointB : mc->pointA;
        const std::string& otherRef = mineIsB ? mc->pointA : mc->pointB;
        const auto pointOf = [&](const SolvedFeature& s, const std::string& ref) {
          const std::string name = ref.substr(ref.find('.') + 1);
          for (const auto& [n, q] : s.points)
            if (n == name)
              return q;
          throw FeatureError(f.id, "model_constraint", "model constraint '" + mc->id + "': no point '" + ref + "'");
        };
        const Vec3 mine = pointOf(sf, mineRef);
        const Vec3 other = pointOf(*find(otherRef.substr(0, otherRef.find('.'))), otherRef);
        const double D = modelValue(mc->valueText, mc->id);
        const double d = (mine - other).norm();
        const Vec3 dir = d > 0 ? Vec3((mine - other) / d) : Vec3(sf.frame.linear().col(0));
        if (std::abs(d - D) > worst) {
          worst = std::abs(d - D);
          shift = other + D * dir - mine;
          worstId = mc->id;
        }
      }
      const double tol = 1e-9 * std::max(1.0, sf.brep.controlBounds().diagonal());
      if (worst <= tol)
        break;
      if (iter >= 20)
        throw FeatureError(f.id, "model_constraint",
                           "model constraint '" + worstId + "' cannot be met by moving '" + f.id +
                               "' on its parent face (off by " + formatNumber(worst) + ")");
      if (f.attach) {
        f.attach->at = ctx.frame.translation() + shift;
        f.attach->atUV.reset();
      } else {
        f.placement->origin += shift;
      }
    }
    solved_.push_back(std::move(sf));
  }
}

VariableResolver FeatureModel::parameterResolver(std::vector<double>& slots) const {
  return [this, &slots](const std::string& name) -> std::optional<int> {
    const auto dot = name.find('.');
    if (dot == std::string::npos)
      return std::nullopt;
    const SolvedFeature* sf = find(name.substr(0, dot));
    if (!sf)
      return std::nullopt;
    for (const auto& [k, v] : sf->parameters)
      if (k == name.substr(dot + 1)) {
        slots.push_back(v);
        return static_cast<int>(slots.size()) - 1;
      }
    return std::nullopt;
  };
}

double FeatureModel::modelValue(const std::string& text, const std::string& constraintId) const {
  std::vector<double> slots;
  const VariableResolver resolve = parameterResolver(slots);
  try {
    const Expression e = Expression::parse(text, resolve, "value");
    return e.evaluate(slots.data());
  } catch (const InputError& err) {
    throw FeatureError(constraintId, "model_constraint", "model constraint '" + constraintId + "': " + err.message());
  }
}

FeatureModel::RelationValue FeatureModel::evaluateRelation(const ModelConstraint& c) const {
  return semform::evaluateRelation(doc_, c);
}

FeatureModel::RelationValue evaluateRelation(const ModelDocument& doc, const ModelConstraint& c) {
  std::vector<double> slots;
  const VariableResolver resolve = [&](const std::string& name) -> std::optional<int> {
    const auto dot = name.find('.');
    const int fi = dot == std::string::npos ? -1 : doc.featureIndex(name.substr(0, dot));
    if (fi < 0)
      return std::nullopt;
    const FeatureInstance& f = doc.features[static_cast<std::size_t>(fi)];
    const FeatureClass* fc = doc.findClass(f.className);
    const int k = fc ? fc->parameterIndex(name.substr(dot + 1)) : -1;
    if (k < 0)
      return std::nullopt;
    slots.push_back(parameterValues(*fc, f.params)[static_cast<std::size_t>(k)]);
    return static_cast<int>(slots.size()) - 1;
  };
  try {
    const Relation r = Relation::parse(c.relationText, resolve, "relation");
    FeatureModel::RelationValue out;
    out.lhs = r.lhs().evaluate(slots.data());
    out.rhs = r.rhs().evaluate(slots.data());
    out.holds = r.holds(slots.data(), 1e-9 * std::max({1.0, std::abs(out.lhs), std::abs(out.rhs)}));
    return out;
  } catch (const InputError& err) {
    throw FeatureError(c.id, "model_constraint", "model constraint '" + c.id + "': " + err.message());
  }
}

const SolvedFeature* FeatureModel::find(const std::string& id) const {
  for (const auto& s : solved_)
    if (s.id == id)
      return &s;
  return nullptr;
}

std::vector<std::string> featuresOf(const ModelConstraint& c) {
  std::vector<std::string> out;
  const auto add = [&](const std::string& ref) {
    const auto dot = ref.find('.');
    if (dot != std::string::npos)
      out.push_back(ref.substr(0, dot));
  };
  if (c.kind == ModelConstraint::Kind::Distance) {
    add(c.pointA);
    add(c.pointB);
  }
  const std::string& t = c.kind == ModelConstraint::Kind::Relation ? c.relationText : c.valueText;
  std::string tok;
  for (std::size_t i = 0; i <= t.size(); ++i) {
    const char ch = i < t.size() ? t[i] : ' ';
    if (std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '.')
      tok += ch;
    else {
      if (tok.find('.') != std::string::npos)
        add(tok);
      tok.clear();
    }
  }
  return out;
}

std::vector<std::vector<int>> FeatureModel::dependencyGraph() const {
  std::vector<std::vector<int>> g(doc_.features.size());
  for (std::size_t i = 0; i < doc_.features.size(); ++i)
    if (doc_.features[i].attach)
      g[i].push_back(doc_.featureIndex(doc_.features[i].attach->toFeature));
  for (std::size_t i = 0; i < doc_.features.size(); ++i)
    for (const auto& bf : doc_.findClass(doc_.features[i].className)->shape.blendFaces)
      g[i].push_back(doc_.featureIndex(bf.first));
  for (const auto& c : doc_.modelConstraints) {
    std::vector<int> idx;
    for (const auto& f : featuresOf(c))
      idx.push_back(doc_.featureIndex(f));
    std::sort(idx.begin(), idx.end());
    idx.erase(std::unique(idx.begin(), idx.end()), idx.end());
    // The later feature depends on the earlier ones it is related to.
    for (std::size_t k = 1; k < idx.size(); ++k)
      for (std::size_t j = 0; j < k; ++j)
        if (idx[j] >= 0)
          g[static_cast<std::size_t>(idx[k])].push_back(idx[j]);
  }
  for (auto& d : g) {
    std::sort(d.begin(), d.end());
    d.erase(std::unique(d.begin(), d.end()), d.end());
  }
  return g;
}

std::vector<std::string> FeatureModel::dependents(const std::string& id) const {
  const int root = doc_.featureIndex(id);
  if (root < 0)
    return {};
  const auto g = dependencyGraph();
  std::vector<char> hit(g.size(), 0);
  hit[static_cast<std::size_t>(root)] = 1;
  // Dependencies point to earlier features, so one forward pass closes it.
  for (std::size_t i = static_cast<std::size_t>(root) + 1; i < g.size(); ++i)
    for (int d : g[i])
      if (hit[static_cast<std::size_t>(d)])
        hit[i] = 1;
  std::vector<std::string> out;
  for (std::size_t i = static_cast<std::size_t>(root) + 1; i < g.size(); ++i)
    if (hit[i])
      out.push_back(doc_.features[i].id);
  return out;
}

std::vector<std::string> FeatureModel::constraintsOn(const std::string& id) const {
  std::vector<std::string> out;
  for (const auto& c : doc_.modelConstraints) {
    const auto fs = featuresOf(c);
    if (std::find(fs.begin(), fs.end(), id) != fs.end())
      out.push_back(c.id);
  }
  return out;
}

int FeatureModel::precedence(const std::string& id) const {
  return doc_.featureIndex(id);
}

FeatureModel FeatureModel::apply(const Operation& op) const {
  FeatureModel m;
  m.solved_ = solved_;
  const std::string& file = operationFile(op, doc_);
  if (op.kind == Operation::Kind::Remove && doc_.featureIndex(op.feature) >= 0) {
    // The dependency graph is the solved model's: checked here, not in applyToDocument.
    const auto fail = [&](const std::string& msg) { throw DocumentError(file, op.pointer + "/feature", msg); };
    if (const auto deps = dependents(op.feature); !deps.empty())
      fail("feature '" + op.feature + "' cannot be removed: " + joinIds(deps) +
           " depend(s) on it; remove or re-attach them first");
    if (const auto cons = constraintsOn(op.feature); !cons.empty())
      fail("feature '" + op.feature + "' cannot be removed: model constraint(s) " + joinIds(cons) + " refer to it");
  }
  m.doc_ = doc_;
  applyToDocument(m.doc_, op);
  if (op.kind == Operation::Kind::Group)
    for (const Operation& o : op.ops) {
      // A group may remove a feature together with what depends on it.
      if (o.kind != Operation::Kind::Remove || doc_.featureIndex(o.feature) < 0)
        continue;
      const auto fail = [&](const std::string& msg) { throw DocumentError(file, o.pointer + "/feature", msg); };
      std::vector<std::string> left;
      for (const auto& d : dependents(o.feature))
        if (m.doc_.featureIndex(d) >= 0)
          left.push_back(d);
      if (!left.empty())
        fail("feature '" + o.feature + "' cannot be removed: " + joinIds(left) +
             " depend(s) on it; remove or re-attach them first (in the group or before it)");
      std::vector<std::string> refer;
      for (const auto& c : m.doc_.modelConstraints)
        for (const auto& f : featuresOf(c))
          if (f == o.feature && std::find(refer.begin(), refer.end(), c.id) == refer.end())
            refer.push_back(c.id);
      if (!refer.empty())
        fail("feature '" + o.feature + "' cannot be removed: model constraint(s) " + joinIds(refer) + " refer to it");
    }
  switch (op.kind) {
  case Operation::Kind::Modify: {
    // Re-solve the feature and what depends on it (the dependency graph:
    // attachments, model constraints, blends of its faces); the others keep
    // their solution.
    const auto i = static_cast<std::size_t>(doc_.featureIndex(op.feature));
    std::vector<char> keep(m.doc_.features.size(), 1);
    keep[i] = 0;
    for (const auto& d : dependents(op.feature))
      keep[static_cast<std::size_t>(m.doc_.featureIndex(d))] = 0;
    m.solveFrom(i, &keep);
    break;
  }
  case Operation::Kind::Add: m.solveFrom(m.doc_.features.size() - 1); break;
  case Operation::Kind::Remove: m.solveFrom(static_cast<std::size_t>(doc_.featureIndex(op.feature))); break;
  case Operation::Kind::AddConstraint: m.resolveFromConstraint(*op.constraint); break;
  case Operation::Kind::RemoveConstraint: {
    for (const auto& c : doc_.modelConstraints)
      if (c.id == op.constraintId)
        m.resolveFromConstraint(c);
    break;
  }
  case Operation::Kind::Group: {
    // Solved once, at the group's end. Modifications alone re-solve their
    // features and what depends on them, as one modification does; a group
    // that adds, removes or constrains re-solves the whole model.
    const bool modifiesOnly =
        std::all_of(op.ops.begin(), op.ops.end(), [](const Operation& o) { return o.kind == Operation::Kind::Modify; });
    if (!modifiesOnly) {
      m.solveFrom(0);
      break;
    }
    std::vector<char> keep(m.doc_.features.size(), 1);
    std::size_t first = keep.size();
    const auto change = [&](const std::string& id) {
      const auto i = static_cast<std::size_t>(doc_.featureIndex(id));
      keep[i] = 0;
      first = std::min(first, i);
    };
    for (const Operation& o : op.ops) {
      change(o.feature);
      for (const auto& d : dependents(o.feature))
        change(d);
    }
    m.solveFrom(first, &keep);
    break;
  }
  }
  return m;
}

void FeatureModel::resolveFromConstraint(const ModelConstraint& c) {
  // Distance constraints move features: re-solve from the earliest one involved.
  if (c.kind != ModelConstraint::Kind::Distance)
    return;
  std::size_t first = doc_.features.size();
  for (const auto& f : featuresOf(c)) {
    const int i = doc_.featureIndex(f);
    if (i >= 0)
      first = std::min(first, static_cast<std::size_t>(i));
  }
  if (first < doc_.features.size())
    solveFrom(first);
}

std::vector<char> builtOnFaces(const FeatureModel& model) {
  std::vector<char> out;
  for (const auto& f : model.features()) {
    const FeatureClass* c = model.document().findClass(f.className);
    out.push_back(c && (c->shape.kind == ShapeDef::Kind::Blend || c->shape.kind == ShapeDef::Kind::Wrap) ? 1 : 0);
  }
  return out;
}

} // namespace semform
