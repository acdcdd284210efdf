#include "semform/nurbs/brep.h"

#include "fit_internal.h"
#include "semform/nurbs/basis.h"
#include "semform/nurbs/error.h"

#include <algorithm>
#include <cmath>
#include <queue>
#include <string>
#include <type_traits>

namespace semform::nurbs {

const char* sideName(Side s) {
  switch (s) {
  case Side::VMin: return "v=min";
  case Side::UMax: return "u=max";
  case Side::VMax: return "v=max";
  case Side::UMin: return "u=min";
  }
  return "?";
}

namespace {

constexpr int kSideSamples = 9;

/// Point on side s at normalised natural parameter t in [0, 1].
Vec3 sidePoint(const NurbsSurface& S, Side s, double t) {
  const double u = S.uStart() + t * (S.uEnd() - S.uStart());
  const double v = S.vStart() + t * (S.vEnd() - S.vStart());
  switch (s) {
  case Side::VMin: return S.point(u, S.vStart());
  case Side::UMax: return S.point(S.uEnd(), v);
  case Side::VMax: return S.point(u, S.vEnd());
  case Side::UMin: return S.point(S.uStart(), v);
  }
  return Vec3::Zero();
}

/// +1 when the counter-clockwise boundary runs along the natural parameter.
int ccwDirection(Side s) {
  return (s == Side::VMin || s == Side::UMax) ? 1 : -1;
}

std::string faceItem(const std::vector<BrepFace>& faces, int f) {
  return "faces[" + std::to_string(f) + "]" +
         (faces[static_cast<std::size_t>(f)].role.empty() ? "" : " (" + faces[static_cast<std::size_t>(f)].role + ")");
}

} // namespace

WatertightReport Brep::checkWatertight(const std::vector<BrepFace>& faces, double tol) {
  WatertightReport rep;
  struct SideRec {
    int face;
    Side side;
    std::vector<Vec3> pts;
    bool used = false;
  };
  std::vector<SideRec> sides;
  for (int f = 0; f < static_cast<int>(faces.size()); ++f)
    for (int s = 0; s < 4; ++s) {
      SideRec r{f, static_cast<Side>(s), {}, false};
      for (int k = 0; k < kSideSamples; ++k)
        r.pts.push_back(
            sidePoint(faces[static_cast<std::size_t>(f)].surface, r.side, static_cast<double>(k) / (kSideSamples - 1)));
      double spread = 0;
      for (const auto& p : r.pts)
        spread = std::max(spread, (p - r.pts[0]).norm());
      if (spread <= tol) {
        rep.degenerate.emplace_back(f, r.side);
        continue;
      }
      sides.push_back(std::move(r));
    }
  for (std::size_t a = 0; a < sides.size(); ++a) {
    if (sides[a].used)
      continue;
    double bestGap = std::numeric_limits<double>::infinity();
    std::size_t best = sides.size();
    bool bestSame = true;
    for (std::size_t b = a + 1; b < sides.size(); ++b) {
      if (sides[b].used)
        continue;
      for (int same = 1; same >= 0; --same) {
        double gap = 0;
        for (int k = 0; k < kSideSamples && gap <= tol; ++k)
          gap = std::max(gap, (sides[a].pts[static_cast<std::size_t>(k)] -
                               sides[b].pts[static_cast<std::size_t>(same ? k : kSideSamples - 1 - k)])
                                  .norm());
        if (gap <= tol && gap < bestGap) {
          bestGap = gap;
          best = b;
          bestSame = same != 0;
        }
      }
    }
    if (best == sides.size()) {
      rep.problems.push_back(faceItem(faces, sides[a].face) + " side " + sideName(sides[a].side) +
                             " is not shared with any other side within " + formatNumber(tol) +
                             ": the B-rep is open there");
      continue;
    }
    sides[a].used = sides[best].used = true;
    rep.edges.push_back({sides[a].face, sides[a].side, sides[best].face, sides[best].side, bestSame, bestGap});
    rep.maxGap = std::max(rep.maxGap, bestGap);
  }
  rep.watertight = rep.problems.empty() && !faces.empty();
  if (faces.empty())
    rep.problems.push_back("the B-rep has no faces");
  return rep;
}

Brep Brep::fromFaces(std::vector<BrepFace> faces, double tol) {
  if (!(std::isfinite(tol) && tol > 0))
    throw InputError("tolerance", "tolerance must be a positive finite number");
  WatertightReport rep = checkWatertight(faces, tol);
  if (!rep.watertight)
    throw InputError("faces", rep.problems.front());
  // Consistent orientation by breadth-first propagation over the edges:
  // across an edge the two faces must traverse it in opposite directions.
  const int nf = static_cast<int>(faces.size());
  std::vector<int> orient(static_cast<std::size_t>(nf), 0);
  std::vector<std::vector<std::size_t>> byFace(static_cast<std::size_t>(nf));
  for (std::size_t e = 0; e < rep.edges.size(); ++e) {
    byFace[static_cast<std::size_t>(rep.edges[e].face0)].push_back(e);
    byFace[static_cast<std::size_t>(rep.edges[e].face1)].push_back(e);
  }
  for (int start = 0; start < nf; ++start) {
    if (orient[static_cast<std::size_t>(start)] != 0)
      continue;
    orient[static_cast<std::size_t>(start)] = 1;
    std::queue<int> q;
    q.push(start);
    while (!q.empty()) {
      const int f = q.front();
      q.pop();
      for (std::size_t e : byFace[static_cast<std::size_t>(f)]) {
        const BrepEdge& E = rep.edges[e];
        // Need ccw0*o0 == -(same ? 1 : -1) * ccw1*o1.
        const int sgn = E.sameDirection ? -1 : 1;
        if (E.face0 == E.face1) {
          if (ccwDirection(E.side0) != sgn * ccwDirection(E.side1))
            throw InputError(faceItem(faces, f), "the face is glued to itself with a twist (non-orientable seam)");
          continue;
        }
        const int other = E.face0 == f ? E.face1 : E.face0;
        const Side mySide = E.face0 == f ? E.side0 : E.side1;
        const Side otherSide = E.face0 == f ? E.side1 : E.side0;
        const int want = sgn * ccwDirection(mySide) * orient[static_cast<std::size_t>(f)] * ccwDirection(otherSide);
        int& o = orient[static_cast<std::size_t>(other)];
        if (o == 0) {
          o = want;
          q.push(other);
        } else if (o != want) {
          throw InputError(faceItem(faces, other),
                           "faces cannot be oriented consistently (the surface is non-orientable)");
        }
      }
    }
  }
  for (int f = 0; f < nf; ++f)
    faces[static_cast<std::size_t>(f)].reversed = orient[static_cast<std::size_t>(f)] < 0;
  Brep b;
  b.faces_ = std::move(faces);
  b.edges_ = std::move(rep.edges);
  b.tol_ = tol;
  // Only the sign matters here: one Gauss-Legendre pass per cell is plenty.
  if (b.signedVolume(false) < 0)
    for (auto& f : b.faces_)
      f.reversed = !f.reversed;
  return b;
}

int Brep::findFace(const std::string& role) const {
  for (std::size_t i = 0; i < faces_.size(); ++i)
    if (faces_[i].role == role)
      return static_cast<int>(i);
  return -1;
}

namespace {

/// Whether a refined estimate agrees with the previous one (each component, relative 1e-13).
bool converged(double cur, double prev) {
  return std::abs(cur - prev) <= 1e-13 * std::max(std::abs(cur), 1e-300);
}
bool converged(const Eigen::Vector2d& cur, const Eigen::Vector2d& prev) {
  return converged(cur[0], prev[0]) && converged(cur[1], prev[1]);
}

/// Integrates f(S, Su x Sv) over a face with GL16 per knot-span cell,
/// subdividing each cell k x k (k doubling) until the relative change is small.
///
/// The surface and its first derivatives at the 16 x 16 nodes of a cell are
/// evaluated as a tensor product: the basis functions and their derivatives
/// once per node along u and along v, the control net contracted along v
/// once per v node, then O(p) work per node — not a generic derivative
/// evaluation (span search, basis, rational quotient rule) per point. f
/// returns a double, or an Eigen::Vector2d for two integrands at once.
template <class F> auto integrateFace(const NurbsSurface& S, const F& f, bool refine = true) {
  using T = std::decay_t<decltype(f(Vec3::Zero(), Vec3::Zero()))>;
  const auto zero = [] {
    if constexpr (std::is_same_v<T, double>)
      return 0.0;
    else
      return T(T::Zero());
  };
  const auto ku = S.knotsU().distinctInDomain(), kv = S.knotsV().distinctInDomain();
  const double* x = detail::GaussLegendre16::nodes();
  const double* w = detail::GaussLegendre16::weights();
  const int p = S.degreeU(), q = S.degreeV();
  const auto P1 = static_cast<std::size_t>(p + 1), Q1 = static_cast<std::size_t>(q + 1);
  std::vector<double> Nu(16 * 2 * P1), Nv(16 * 2 * Q1); // per node: values, then first derivatives
  std::vector<Vec4> C(16 * P1), D(16 * P1);             // per v node and u row: net contracted along v (value, d/dv)
  int su[16], sv[16];
  const auto rule = [&](int k) {
    T total = zero();
    for (std::size_t a = 0; a + 1 < ku.size(); ++a)
      for (std::size_t b = 0; b + 1 < kv.size(); ++b)
        for (int ca = 0; ca < k; ++ca)
          for (int cb = 0; cb < k; ++cb) {
            const double u0 = ku[a] + (ku[a + 1] - ku[a]) * ca / k, u1 = ku[a] + (ku[a + 1] - ku[a]) * (ca + 1) / k;
            const double v0 = kv[b] + (kv[b + 1] - kv[b]) * cb / k, v1 = kv[b] + (kv[b + 1] - kv[b]) * (cb + 1) / k;
            const double hu = 0.5 * (u1 - u0), hv = 0.5 * (v1 - v0);
            for (int i = 0; i < 16; ++i) {
              const double u = 0.5 * (u0 + u1) + hu * x[i];
              su[i] = S.knotsU().findSpan(u);
              basisFunctionDerivatives(S.knotsU(), su[i], u, 1, &Nu[static_cast<std::size_t>(i) * 2 * P1]);
              const double v = 0.5 * (v0 + v1) + hv * x[i];
              sv[i] = S.knotsV().findSpan(v);
              basisFunctionDerivatives(S.knotsV(), sv[i], v, 1, &Nv[static_cast<std::size_t>(i) * 2 * Q1]);
            }
            T cell = zero();
            for (int i = 0; i < 16; ++i) {
              const double* nu = &Nu[static_cast<std::size_t>(i) * 2 * P1];
              for (int j = 0; j < 16; ++j) {
                // The net's rows of u-span su[i] contracted along v at node j (cached per (span, j)).
                const double* nv = &Nv[static_cast<std::size_t>(j) * 2 * Q1];
                if (i == 0 || su[i] != su[i - 1])
                  for (std::size_t r = 0; r < P1; ++r) {
                    Vec4 c = Vec4::Zero(), d = Vec4::Zero();
                    for (std::size_t t = 0; t < Q1; ++t) {
                      const Vec4& cw = S.homogeneous(static_cast<std::size_t>(su[i] - p) + r,
                                                     static_cast<std::size_t>(sv[j] - q) + t);
                      c += nv[t] * cw;
                      d += nv[Q1 + t] * cw;
                    }
                    C[static_cast<std::size_t>(j) * P1 + r] = c;
                    D[static_cast<std::size_t>(j) * P1 + r] = d;
                  }
                Vec4 A = Vec4::Zero(), Au = Vec4::Zero(), Av = Vec4::Zero();
                for (std::size_t r = 0; r < P1; ++r) {
                  const Vec4& c = C[static_cast<std::size_t>(j) * P1 + r];
                  A += nu[r] * c;
                  Au += nu[P1 + r] * c;
                  Av += nu[r] * D[static_cast<std::size_t>(j) * P1 + r];
                }
                const Vec3 pt = A.head<3>() / A.w();
                const Vec3 Su = (Au.head<3>() - Au.w() * pt) / A.w();
                const Vec3 Sv = (Av.head<3>() - Av.w() * pt) / A.w();
                cell += w[i] * w[j] * f(pt, Su.cross(Sv));
              }
            }
            total += cell * hu * hv;
          }
    return total;
  };
  T prev = rule(1);
  if (!refine)
    return prev;
  for (int k = 2; k <= 8; k *= 2) {
    const T cur = rule(k);
    if (converged(cur, prev))
      return cur;
    prev = cur;
  }
  return prev;
}

} // namespace

double Brep::faceArea(std::size_t i) const {
  return integrateFace(faces_[i].surface, [](const Vec3&, const Vec3& n) { return n.norm(); });
}

double Brep::area() const {
  double a = 0;
  for (std::size_t i = 0; i < faces_.size(); ++i)
    a += faceArea(i);
  return a;
}

double Brep::volume() const {
  return signedVolume(true);
}

Brep::Measures Brep::measures() const {
  // One pass per face for both integrands.
  const Box3 b = controlBounds();
  const Vec3 c = 0.5 * (b.lo + b.hi);
  Measures m;
  for (const auto& f : faces_) {
    const double s = f.reversed ? -1.0 : 1.0;
    const Eigen::Vector2d r = integrateFace(
        f.surface, [&](const Vec3& p, const Vec3& n) { return Eigen::Vector2d(n.norm(), (p - c).dot(n)); });
    m.area += r[0];
    m.volume += s * r[1] / 3.0;
  }
  return m;
}

double Brep::signedVolume(bool refine) const {
  const Box3 b = controlBounds();
  const Vec3 c = 0.5 * (b.lo + b.hi);
  double v = 0;
  for (const auto& f : faces_) {
    const double s = f.reversed ? -1.0 : 1.0;
    v += s * integrateFace(
                 f.surface, [&](const Vec3& p, const Vec3& n) { return (p - c).dot(n); }, refine);
  }
  return v / 3.0;
}

Box3 Brep::controlBounds() const {
  Box3 b;
  for (const auto& f : faces_) {
    const Box3 fb = f.surface.controlBounds();
    b.extend(fb.lo);
    b.extend(fb.hi);
  }
  return b;
}

Brep Brep::withRoles(const std::vector<std::string>& roles) const {
  SEMFORM_ASSERT(roles.size() == faces_.size());
  Brep b = *this;
  for (std::size_t i = 0; i < roles.size() && i < b.faces_.size(); ++i)
    b.faces_[i].role = roles[i];
  return b;
}

Brep Brep::transformed(const Eigen::Affine3d& T) const {
  Brep b = *this;
  for (auto& f : b.faces_)
    f.surface = f.surface.transformed(T);
  if (T.linear().determinant() < 0)
    for (auto& f : b.faces_)
      f.reversed = !f.reversed;
  return b;
}

} // namespace semform::nurbs
