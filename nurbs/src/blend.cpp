#include "semform/nurbs/blend.h"

#include "fit_internal.h"
#include "semform/nurbs/error.h"
#include "semform/nurbs/primitives.h"

#include <algorithm>
#include <cmath>
#include <optional>

namespace semform::nurbs {

namespace {

struct Spine {
  Side side;
  NurbsCurve curve; ///< the side of b as a curve
};

NurbsCurve sideCurve(const NurbsSurface& S, Side s) {
  switch (s) {
  case Side::VMin: return S.isoCurveAtV(S.vStart());
  case Side::VMax: return S.isoCurveAtV(S.vEnd());
  case Side::UMin: return S.isoCurveAtU(S.uStart());
  case Side::UMax: return S.isoCurveAtU(S.uEnd());
  }
  return {};
}

/// The section of the blend at spine parameter t: arc end points and corner.
struct Section {
  Vec3 p0, corner, p2;
  double w = 1;
};

} // namespace

Brep makeCornerBlend(const BrepFace& a, const BrepFace& b, double r, double fitTol, double tol) {
  if (!(std::isfinite(r) && r > 0))
    throw InputError("radius", "the blend radius must be positive");
  // 1. The spine: a closed side of b lying on a.
  std::optional<Spine> spine;
  for (int k = 0; k < 4 && !spine; ++k) {
    const Side s = static_cast<Side>(k);
    NurbsCurve c;
    try {
      c = sideCurve(b.surface, s);
    } catch (const InputError&) {
      continue; // collapsed side
    }
    if (!c.isClosed(tol))
      continue;
    bool on = true;
    for (int i = 0; i <= 16 && on; ++i)
      on = a.surface.closestPoint(c.point(c.domainStart() + (c.domainEnd() - c.domainStart()) * i / 16.0)).distance <=
           tol;
    if (on)
      spine = Spine{s, c};
  }
  if (!spine)
    throw InputError("faces",
                     "the second face has no closed boundary lying on the first face: there is no corner to blend");
  const NurbsSurface& B = b.surface;
  const bool alongU = spine->side == Side::VMin || spine->side == Side::VMax;
  const double sB = spine->curve.domainStart(), eB = spine->curve.domainEnd();
  const auto section = [&](double t) {
    Vec3 d[3];
    spine->curve.derivatives(t, 1, d);
    const Vec3 C = d[0], tan = d[1].normalized();
    const auto cp = a.surface.closestPoint(C);
    const Vec3 n0 = a.outwardNormal(cp.u, cp.v);
    // b's parameters on the spine and the direction into b, away from a.
    const double u = alongU ? t : (spine->side == Side::UMin ? B.uStart() : B.uEnd());
    const double v = alongU ? (spine->side == Side::VMin ? B.vStart() : B.vEnd()) : t;
    const Vec3 n1 = b.outwardNormal(u, v);
    Vec3 D[4];
    B.derivatives(u, v, 1, D);
    Vec3 into = alongU ? D[1] : D[2]; // Sv or Su
    if ((alongU && spine->side == Side::VMax) || (!alongU && spine->side == Side::UMax))
      into = -into;
    Vec3 dd = (into - into.dot(tan) * tan).normalized();
    Vec3 aa = n1 - n1.dot(n0) * n0; // along a, away from b
    if (aa.norm() < 1e-9)
      throw InputError("faces", "the faces are tangent along the spine: nothing to blend");
    aa.normalize();
    const double phi = std::acos(std::clamp(aa.dot(dd), -1.0, 1.0));
    if (phi < 1e-3 || phi > 3.14159265358979323846 - 1e-3)
      throw InputError("faces", "the faces meet at " + formatNumber(phi * 180 / 3.14159265358979323846) +
                                    " degrees: too open or closed to blend");
    const double L = r / std::tan(0.5 * phi);
    return Section{C + L * aa, C, C + L * dd, std::sin(0.5 * phi)};
  };
  // 2. Fit the three rows (homogeneous) in the spine's spline space, refined
  // until the fitted arc surface matches the exact sections.
  NurbsCurve spineR = spine->curve.clamped().reparameterised(0, 1);
  const auto at = [&](double s) { return sB + s * (eB - sB); };
  for (int round = 0; round < 8; ++round) {
    const KnotVector& ku = spineR.knotVector();
    const auto g = ku.greville();
    std::vector<Vec4> r0(g.size()), r1(g.size()), r2(g.size());
    // Rows carry the spine's own weight function W: for a rational spine (a
    // circle) offset radially the rows are then exact in this space.
    for (std::size_t i = 0; i < g.size(); ++i) {
      const Section sc = section(at(g[i]));
      const double W = spineR.homogeneousPoint(g[i]).w();
      r0[i] << W * sc.p0, W;
      r1[i] << sc.w * W * sc.corner, sc.w * W;
      r2[i] << W * sc.p2, W;
    }
    const auto c0 = detail::solveCollocation(ku, g, r0, "blend");
    const auto c1 = detail::solveCollocation(ku, g, r1, "blend");
    const auto c2 = detail::solveCollocation(ku, g, r2, "blend");
    std::vector<Vec4> cw(g.size() * 3);
    for (std::size_t i = 0; i < g.size(); ++i) {
      cw[i * 3] = c0[i];
      cw[i * 3 + 1] = c1[i];
      cw[i * 3 + 2] = c2[i];
    }
    const NurbsSurface arc(ku, KnotVector({0, 0, 0, 1, 1, 1}, 2), cw);
    double err = 0;
    for (std::size_t i = 0; i + 1 < g.size(); ++i) {
      const double m = 0.5 * (g[i] + g[i + 1]);
      const Section sc = section(at(m));
      // Compare the mid-arc point with the exact one.
      const Vec3 exact = (0.25 * sc.p0 + 0.5 * sc.w * sc.corner + 0.25 * sc.p2) / (0.5 + 0.5 * sc.w);
      err = std::max({err, (arc.point(m, 0) - sc.p0).norm(), (arc.point(m, 1) - sc.p2).norm(),
                      (arc.point(m, 0.5) - exact).norm()});
    }
    if (err <= fitTol || round == 7) {
      // The corner row as a curve of its own (the spine, from the fit) and the contact strips.
      std::vector<Vec4> corner(g.size());
      // Dividing out the section weight w leaves (W·C, W): the spine itself.
      for (std::size_t i = 0; i < g.size(); ++i) {
        const double w = section(at(g[i])).w;
        corner[i] = c1[i] / w;
      }
      const NurbsCurve cornerCurve(ku, corner);
      const NurbsCurve edge0(ku, c0), edge2(ku, c2);
      std::vector<BrepFace> faces{{arc, "blend", false},
                                  {makeRuledSurface(cornerCurve, edge0), "contact0", false},
                                  {makeRuledSurface(cornerCurve, edge2), "contact1", false}};
      return Brep::fromFaces(std::move(faces), tol);
    }
    // Halve every span.
    std::vector<double> X;
    const auto ks = ku.distinctInDomain();
    for (std::size_t i = 0; i + 1 < ks.size(); ++i)
      X.push_back(0.5 * (ks[i] + ks[i + 1]));
    spineR = spineR.refined(X);
  }
  throw InputError("blend", "could not fit the blend surface");
}

} // namespace semform::nurbs
