#include "semform/cells/clearance.h"

#include "occupancy.h"
#include "oriented_box.h"
#include "semform/implicit/level_set.h"
#include "semform/nurbs/brep.h"
#include "semform/nurbs/error.h"
#include "semform/nurbs/progress.h"
#include "semform/nurbs/tessellation.h"
#include "shared_volume.h"

#include <CGAL/box_intersection_d.h>
#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <set>
#include <tbb/parallel_for.h>

// Why by hand: CGAL 5.5's Triangle_3–Triangle_3 squared_distance gives the
// distance but not the closest points, and those points (their surface
// parameters) seed the Newton descent on the exact surfaces; the closest
// points of two triangles are the textbook tests (Ericson, Real-Time
// Collision Detection, 5.1.9 and 5.1.5: nurbs::closestPointsOnSegments and
// nurbs::closestPointOnTriangle).
// CGAL's box intersection finds the triangle pairs.

namespace semform::cells {

namespace {

using implicit::Occupancy;
using nurbs::Box3;
using nurbs::Vec3;

/// A mesh triangle as the gap analysis sees it.
struct Tri {
  Vec3 p[3];
  double eps = 0; ///< certified: the exact surface over it lies within eps of it
  int face = 0;
  std::uint32_t id = 0; ///< index in its mesh
  Vec3 lo, hi;
};

/// The mesh's triangles whose boxes meet `box` and that lie within `grow`
/// (plus their own bound) of the other solid's oriented box, when given.
std::vector<Tri> trianglesNear(const nurbs::TriangleMesh& m, const Box3& box,
                               const implicit::OrientedBox* other = nullptr, double grow = 0) {
  std::vector<Tri> out;
  const bool each = m.triangleBounds.size() == m.triangles.size();
  for (std::size_t i = 0; i < m.triangles.size(); ++i) {
    Tri t;
    for (int k = 0; k < 3; ++k)
      t.p[k] = m.vertices[static_cast<std::size_t>(m.triangles[i][static_cast<std::size_t>(k)])];
    t.lo = t.p[0].cwiseMin(t.p[1]).cwiseMin(t.p[2]);
    t.hi = t.p[0].cwiseMax(t.p[1]).cwiseMax(t.p[2]);
    if ((t.lo.array() > box.hi.array()).any() || (t.hi.array() < box.lo.array()).any())
      continue;
    if (!((t.p[1] - t.p[0]).cross(t.p[2] - t.p[0]).norm() > 0))
      continue; // collapsed: its edges belong to its neighbours
    t.eps = each ? static_cast<double>(m.triangleBounds[i]) : m.errorBound;
    if (other && implicit::outside(*other, t.p, grow + t.eps))
      continue; // farther than the gap from the other solid
    t.face = m.faceIds[i];
    t.id = static_cast<std::uint32_t>(i);
    out.push_back(t);
  }
  return out;
}

/// Where segment pq crosses triangle abc, if it does.
std::optional<Vec3> segmentThroughTriangle(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 n = (b - a).cross(c - a);
  const double dp = n.dot(p - a), dq = n.dot(q - a);
  if ((dp > 0 && dq > 0) || (dp < 0 && dq < 0) || dp == dq)
    return std::nullopt;
  const Vec3 x = p + dp / (dp - dq) * (q - p);
  const auto inside = [&](const Vec3& u, const Vec3& v) { return n.dot((v - u).cross(x - u)) >= 0; };
  if (inside(a, b) && inside(b, c) && inside(c, a))
    return x;
  return std::nullopt;
}

/// The closest points of two triangles: 0 apart where an edge of one
/// crosses the other, else the closest of the six corner–triangle and nine
/// edge–edge pairs.
struct Closest {
  double d = std::numeric_limits<double>::infinity();
  Vec3 p{0, 0, 0}, q{0, 0, 0};
};
Closest closestPoints(const Tri& A, const Tri& B) {
  Closest best;
  const auto take = [&](const Vec3& p, const Vec3& q) {
    const double d = (p - q).norm();
    if (d < best.d)
      best = {d, p, q};
  };
  for (int k = 0; k < 3; ++k) {
    const Vec3 &a0 = A.p[k], &a1 = A.p[(k + 1) % 3], &b0 = B.p[k], &b1 = B.p[(k + 1) % 3];
    if (auto x = segmentThroughTriangle(a0, a1, B.p[0], B.p[1], B.p[2]))
      return {0, *x, *x};
    if (auto x = segmentThroughTriangle(b0, b1, A.p[0], A.p[1], A.p[2]))
      return {0, *x, *x};
    take(A.p[k], nurbs::closestPointOnTriangle(A.p[k], B.p[0], B.p[1], B.p[2]));
    take(nurbs::closestPointOnTriangle(B.p[k], A.p[0], A.p[1], A.p[2]), B.p[k]);
    for (int j = 0; j < 3; ++j) {
      const auto c = nurbs::closestPointsOnSegments(a0, a1, B.p[j], B.p[(j + 1) % 3]);
      take(c.onFirst, c.onSecond);
    }
  }
  return best;
}

/// Barycentric coordinates of p (in the plane of abc) in abc.
Eigen::Vector3d barycentric(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 v0 = b - a, v1 = c - a, v2 = p - a;
  const double d00 = v0.dot(v0), d01 = v0.dot(v1), d11 = v1.dot(v1), d20 = v2.dot(v0), d21 = v2.dot(v1);
  const double denom = d00 * d11 - d01 * d01;
  if (!(std::abs(denom) > 0))
    return {1, 0, 0};
  const double v = (d11 * d20 - d01 * d21) / denom, w = (d00 * d21 - d01 * d20) / denom;
  return {1 - v - w, v, w};
}

/// A triangle pair that can hold the two surfaces' closest points.
struct NearPair {
  std::uint32_t a = 0, b = 0; ///< indices into the two triangle lists
  Closest c;
  double lower = 0; ///< c.d less both triangles' bounds: no exact pair of points over them is closer
};

/// Every triangle pair of A and B closer than `reach` (their distance less
/// both bounds), by CGAL's box intersection on boxes grown by the bounds.
std::vector<NearPair> nearPairs(const std::vector<Tri>& A, const std::vector<Tri>& B, double reach) {
  using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, std::uint32_t>;
  double epsB = 0;
  for (const Tri& t : B)
    epsB = std::max(epsB, t.eps);
  const auto boxes = [](const std::vector<Tri>& tris, double grow) {
    std::vector<Box> out;
    out.reserve(tris.size());
    for (std::uint32_t i = 0; i < tris.size(); ++i) {
      const double g = grow < 0 ? 0.0 : grow + tris[i].eps;
      double lo[3] = {tris[i].lo.x() - g, tris[i].lo.y() - g, tris[i].lo.z() - g};
      double hi[3] = {tris[i].hi.x() + g, tris[i].hi.y() + g, tris[i].hi.z() + g};
      out.emplace_back(lo, hi, i);
    }
    return out;
  };
  std::vector<Box> ba = boxes(A, reach + epsB), bb = boxes(B, -1);
  std::vector<std::uint64_t> candidates;
  CGAL::box_intersection_d(
      ba.begin(), ba.end(), bb.begin(), bb.end(),
      [&](const Box& x, const Box& y) { candidates.push_back(static_cast<std::uint64_t>(x.info()) << 32 | y.info()); },
      std::ptrdiff_t{500});
  std::sort(candidates.begin(), candidates.end()); // CGAL's order depends on nothing but the boxes; sorted anyway
  std::vector<NearPair> out;
  // A triangle wholly beyond the other's plane by more than the reach (and
  // both bounds) is not near it: most boxes of long oblique strips meet.
  const auto beyond = [](const Tri& x, const Tri& plane, double d) {
    const Vec3 n = (plane.p[1] - plane.p[0]).cross(plane.p[2] - plane.p[0]).normalized();
    int above = 0, below = 0;
    for (int k = 0; k < 3; ++k) {
      const double s = n.dot(x.p[k] - plane.p[0]);
      above += s > d;
      below += s < -d;
    }
    return above == 3 || below == 3;
  };
  for (const std::uint64_t k : candidates) {
    NearPair np;
    np.a = static_cast<std::uint32_t>(k >> 32);
    np.b = static_cast<std::uint32_t>(k & 0xffffffffu);
    const double d = reach + A[np.a].eps + B[np.b].eps;
    if (beyond(A[np.a], B[np.b], d) || beyond(B[np.b], A[np.a], d))
      continue;
    np.c = closestPoints(A[np.a], B[np.b]);
    np.lower = np.c.d - A[np.a].eps - B[np.b].eps;
    if (np.lower < reach)
      out.push_back(np);
  }
  return out;
}

/// The two faces' closest points by Levenberg–Marquardt on
/// ½|S_A(u, v) − S_B(s, t)|² (full Newton: the second derivatives of both
/// surfaces; variables on a bound whose gradient points out are held), from
/// (u, v, s, t) = x, within one knot span of each parameter: the surfaces
/// are smooth there, while across a knot they may only be C0 (a revolved
/// polyline's creases, where the closest points often lie). A result on a
/// span's side inside the domain goes on in the neighbouring span.
struct Polished {
  double d = std::numeric_limits<double>::infinity();
  Vec3 p{0, 0, 0}, q{0, 0, 0};
};

/// The distinct knots of the four parameters' domains (ends included).
std::array<std::vector<double>, 4> breaksOf(const nurbs::NurbsSurface& SA, const nurbs::NurbsSurface& SB) {
  return {SA.knotsU().distinctInDomain(), SA.knotsV().distinctInDomain(), SB.knotsU().distinctInDomain(),
          SB.knotsV().distinctInDomain()};
}

/// Levenberg–Marquardt within [lo, hi] from x (clamped); returns |F|².
double descendWithin(const nurbs::NurbsSurface& SA, const nurbs::NurbsSurface& SB, const Eigen::Vector4d& lo,
                     const Eigen::Vector4d& hi, Eigen::Vector4d& x) {
  x = x.cwiseMax(lo).cwiseMin(hi);
  const auto value = [&](const Eigen::Vector4d& y) {
    return (SA.point(y[0], y[1]) - SB.point(y[2], y[3])).squaredNorm();
  };
  double f = value(x);
  double lambda = 1e-6;
  Vec3 da[9], db[9]; // out[k * 3 + l] = d^(k+l) S / du^k dv^l
  for (int it = 0; it < 100 && f > 0; ++it) {
    SA.derivatives(x[0], x[1], 2, da);
    SB.derivatives(x[2], x[3], 2, db);
    const Vec3 F = da[0] - db[0];
    Eigen::Matrix<double, 3, 4> J;
    J.col(0) = da[3];
    J.col(1) = da[1];
    J.col(2) = -db[3];
    J.col(3) = -db[1];
    const Eigen::Vector4d g = J.transpose() * F;
    Eigen::Matrix4d H = J.transpose() * J;
    H(0, 0) += F.dot(da[6]);
    H(0, 1) += F.dot(da[4]);
    H(1, 0) += F.dot(da[4]);
    H(1, 1) += F.dot(da[2]);
    H(2, 2) -= F.dot(db[6]);
    H(2, 3) -= F.dot(db[4]);
    H(3, 2) -= F.dot(db[4]);
    H(3, 3) -= F.dot(db[2]);
    std::array<bool, 4> held{};
    for (int i = 0; i < 4; ++i)
      held[static_cast<std::size_t>(i)] = (x[i] <= lo[i] && g[i] > 0) || (x[i] >= hi[i] && g[i] < 0);
    const double scale = std::max(H.diagonal().cwiseAbs().maxCoeff(), 1e-300);
    bool moved = false;
    while (lambda < 1e10) {
      Eigen::Matrix4d M = H;
      Eigen::Vector4d r = -g;
      for (int i = 0; i < 4; ++i) {
        M(i, i) += lambda * (std::abs(H(i, i)) + 1e-9 * scale);
        if (held[static_cast<std::size_t>(i)]) {
          M.row(i).setZero();
          M.col(i).setZero();
          M(i, i) = 1;
          r[i] = 0;
        }
      }
      const Eigen::LDLT<Eigen::Matrix4d> ldlt(M);
      const Eigen::Vector4d step = ldlt.solve(r);
      if (ldlt.info() == Eigen::Success && ldlt.isPositive() && step.allFinite()) {
        const Eigen::Vector4d y = (x + step).cwiseMax(lo).cwiseMin(hi);
        const double fy = value(y);
        if (fy < f) {
          moved = f - fy > 1e-15 * f;
          x = y;
          f = fy;
          lambda = std::max(lambda / 4, 1e-12);
          break;
        }
      }
      lambda *= 8;
    }
    if (!moved)
      break;
  }
  return f;
}

Polished polish(const nurbs::NurbsSurface& SA, const nurbs::NurbsSurface& SB, Eigen::Vector4d x) {
  const std::array<std::vector<double>, 4> breaks = breaksOf(SA, SB);
  // The span [k, k + 1] of each parameter: that holding x, the lower one on a knot.
  std::array<std::size_t, 4> span{};
  for (std::size_t i = 0; i < 4; ++i) {
    const auto& b = breaks[i];
    x[static_cast<Eigen::Index>(i)] = std::clamp(x[static_cast<Eigen::Index>(i)], b.front(), b.back());
    const auto it = std::lower_bound(b.begin(), b.end(), x[static_cast<Eigen::Index>(i)]);
    span[i] = static_cast<std::size_t>(
        std::clamp<std::ptrdiff_t>(it - b.begin() - 1, 0, static_cast<std::ptrdiff_t>(b.size()) - 2));
  }
  const auto bounds = [&](Eigen::Vector4d& lo, Eigen::Vector4d& hi) {
    for (std::size_t i = 0; i < 4; ++i) {
      lo[static_cast<Eigen::Index>(i)] = breaks[i][span[i]];
      hi[static_cast<Eigen::Index>(i)] = breaks[i][span[i] + 1];
    }
  };
  Eigen::Vector4d lo, hi;
  bounds(lo, hi);
  double f = descendWithin(SA, SB, lo, hi, x);
  // On a span's side inside the domain: the neighbouring span, while that
  // brings the distance down (a few hops: the seeds are close).
  for (int hop = 0; hop < 16 && f > 0; ++hop) {
    bool better = false;
    for (std::size_t i = 0; i < 4 && !better; ++i)
      for (const int dir : {-1, 1}) {
        const auto e = static_cast<Eigen::Index>(i);
        const bool atLow = dir < 0 && span[i] > 0 && x[e] <= lo[e];
        const bool atHigh = dir > 0 && span[i] + 2 < breaks[i].size() && x[e] >= hi[e];
        if (!atLow && !atHigh)
          continue;
        const std::array<std::size_t, 4> was = span;
        span[i] = dir < 0 ? span[i] - 1 : span[i] + 1;
        Eigen::Vector4d l2, h2, y = x;
        bounds(l2, h2);
        const double fy = descendWithin(SA, SB, l2, h2, y);
        if (fy < f * (1 - 1e-12)) {
          x = y;
          f = fy;
          lo = l2;
          hi = h2;
          better = true;
          break;
        }
        span = was;
      }
    if (!better)
      break;
  }
  return {std::sqrt(f), SA.point(x[0], x[1]), SB.point(x[2], x[3])};
}

/// A feature's surface parameters at a point p of one of its mesh's
/// triangles: from its corners' parameters when the surface there lies
/// within the triangle's bound (plus rounding) of p; else (a map far from
/// linear over the triangle, as near a revolved face's pole) Newton's
/// closest point from there; failing that (or without corner parameters)
/// the face's closest point to p.
Eigen::Vector2d parametersAt(const nurbs::TriangleMesh& m, const nurbs::NurbsSurface& S, const Tri& t, const Vec3& p) {
  if (m.cornerUV.size() == m.triangles.size()) {
    const Eigen::Vector3d w = barycentric(p, t.p[0], t.p[1], t.p[2]);
    const auto& uv = m.cornerUV[t.id];
    const Eigen::Vector2d x = w[0] * uv[0] + w[1] * uv[1] + w[2] * uv[2];
    const double within = 2 * t.eps + 1e-9 * (1 + p.norm());
    if (x.allFinite() && x[0] >= S.uStart() && x[0] <= S.uEnd() && x[1] >= S.vStart() && x[1] <= S.vEnd()) {
      if ((S.point(x[0], x[1]) - p).norm() <= within)
        return x;
      // Far from linear there (near a pole): Newton from there first.
      const nurbs::SurfaceClosestPoint c = S.closestPointFrom(p, x[0], x[1]);
      if (c.distance <= within)
        return {c.u, c.v};
    }
  }
  const nurbs::SurfaceClosestPoint c = S.closestPoint(p);
  return {c.u, c.v};
}

/// Area of the part of triangle t (of A) over triangle u (of B), both in one
/// plane: t clipped (Sutherland–Hodgman) by the planes through u's edges
/// normal to it. `edges`: the piece's edges, each as (0–2: on t's edge k,
/// 3–5: on u's edge k − 3) and length; `centroid` its centre.
double overlapArea(const Tri& t, const Tri& u, std::vector<std::pair<int, double>>& edges, Vec3& centroid) {
  struct V {
    Vec3 x;
    int tag; ///< the edge leaving this vertex: 0–2 t's edges, 3–5 u's
  };
  std::vector<V> poly = {{t.p[0], 0}, {t.p[1], 1}, {t.p[2], 2}}, next;
  const Vec3 n = (u.p[1] - u.p[0]).cross(u.p[2] - u.p[0]);
  for (int j = 0; j < 3 && !poly.empty(); ++j) {
    const Vec3& a = u.p[j];
    const Vec3 inward = n.cross(u.p[(j + 1) % 3] - a); // points into u
    next.clear();
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const V& v0 = poly[i];
      const V& v1 = poly[(i + 1) % poly.size()];
      const double s0 = inward.dot(v0.x - a), s1 = inward.dot(v1.x - a);
      if (s0 >= 0)
        next.push_back(v0);
      if ((s0 >= 0) != (s1 >= 0)) {
        const Vec3 x = v0.x + s0 / (s0 - s1) * (v1.x - v0.x);
        next.push_back({x, s0 >= 0 ? 3 + j : v0.tag});
      }
    }
    poly.swap(next);
  }
  if (poly.size() < 3)
    return 0;
  Vec3 area = Vec3::Zero(), moment = Vec3::Zero();
  for (std::size_t i = 1; i + 1 < poly.size(); ++i) {
    const Vec3 a = (poly[i].x - poly[0].x).cross(poly[i + 1].x - poly[0].x);
    area += a;
    moment += a.norm() * (poly[0].x + poly[i].x + poly[i + 1].x) / 3;
  }
  double sum = 0;
  for (std::size_t i = 1; i + 1 < poly.size(); ++i)
    sum += (poly[i].x - poly[0].x).cross(poly[i + 1].x - poly[0].x).norm();
  centroid = sum > 0 ? Vec3(moment / sum) : poly[0].x;
  edges.clear();
  for (std::size_t i = 0; i < poly.size(); ++i)
    edges.emplace_back(poly[i].tag, (poly[(i + 1) % poly.size()].x - poly[i].x).norm());
  return 0.5 * area.norm();
}

/// Per triangle of a mesh (filled for `tris` only), the triangle of the
/// same face across each of its edges, or −1 on the face's boundary (or
/// none among `tris`: all triangles meeting a box; the one across an edge
/// of one meets it too).
std::vector<std::array<std::int32_t, 3>> acrossEdges(const nurbs::TriangleMesh& m, const std::vector<Tri>& tris) {
  struct Edge {
    std::uint64_t key;
    std::uint32_t tri;
    bool operator<(const Edge& o) const { return key != o.key ? key < o.key : tri < o.tri; }
  };
  const auto keyOf = [&](std::uint32_t t, int k) {
    const auto a = static_cast<std::uint32_t>(m.triangles[t][static_cast<std::size_t>(k)]);
    const auto b = static_cast<std::uint32_t>(m.triangles[t][static_cast<std::size_t>((k + 1) % 3)]);
    return static_cast<std::uint64_t>(std::min(a, b)) << 32 | std::max(a, b);
  };
  std::vector<Edge> edges;
  edges.reserve(3 * tris.size());
  for (const Tri& t : tris)
    for (int k = 0; k < 3; ++k)
      edges.push_back({keyOf(t.id, k), t.id});
  std::sort(edges.begin(), edges.end());
  std::vector<std::array<std::int32_t, 3>> out(m.triangles.size(), {-1, -1, -1});
  for (const Tri& t : tris)
    for (int k = 0; k < 3; ++k) {
      const std::uint64_t key = keyOf(t.id, k);
      for (auto it = std::lower_bound(edges.begin(), edges.end(), Edge{key, 0}); it != edges.end() && it->key == key;
           ++it)
        if (it->tri != t.id && m.faceIds[it->tri] == m.faceIds[t.id])
          out[t.id][static_cast<std::size_t>(k)] = static_cast<std::int32_t>(it->tri);
    }
  return out;
}

/// One pair's answer.
struct PairGap {
  enum class Kind { None, Contact, Clearance } kind = Kind::None;
  Contact contact;
  Clearance clearance;
};

class PairGapper {
public:
  PairGapper(const Occupancy& a, const Occupancy& b, const GapOptions& o) : A_(a), B_(b), o_(o) {}

  PairGap run() {
    const std::optional<Coarse> coarse = coarsePass();
    if (!coarse)
      return {}; // apart by the gap or more
    const double touch = o_.contactTolerance > 0 ? o_.contactTolerance : 1e-9 * (1 + coarse->extent);
    // The exact faces from the sampled meshes' closest triangles: solids
    // that touch are told apart here.
    const Seed first = descend(A_.mesh, B_.mesh, coarse->ta, coarse->tb, coarse->near);
    const bool touching = first.p.d <= touch;
    const double fine = fineTolerance(touching, first.p.d, coarse->extent);
    Fine f;
    refine(*coarse, touching, fine, f);
    return touching ? contactAnswer(f, first, touch) : clearanceAnswer(f, first, coarse->cut);
  }

private:
  /// Pass 1, on the sampled meshes: the triangle pairs that can hold points
  /// closer than the gap, and an upper bound on the distance.
  struct Coarse {
    std::vector<Tri> ta, tb;
    std::vector<NearPair> near;
    double cut = 0;          ///< min(gap, the upper bound on the distance)
    std::vector<Box3> where; ///< the boxes of the triangles of pairs that can be closer than `cut`
    double extent = 1;       ///< the pair's scale, for rounding floors
  };

  std::optional<Coarse> coarsePass() const {
    const double gap = o_.gap;
    const Box3 &boxA = A_.bounds, &boxB = B_.bounds;
    const double reach0 = gap + A_.mesh.errorBound + B_.mesh.errorBound;
    const Box3 around = {boxA.lo.cwiseMax(boxB.lo) - Vec3::Constant(reach0),
                         boxA.hi.cwiseMin(boxB.hi) + Vec3::Constant(reach0)};
    Coarse c;
    c.ta = trianglesNear(A_.mesh, around, &B_.oriented, gap);
    c.tb = trianglesNear(B_.mesh, around, &A_.oriented, gap);
    c.near = nearPairs(c.ta, c.tb, gap);
    if (c.near.empty())
      return std::nullopt;
    double upper = std::numeric_limits<double>::infinity();
    for (const NearPair& np : c.near)
      upper = std::min(upper, np.c.d + c.ta[np.a].eps + c.tb[np.b].eps);
    c.cut = std::min(upper, gap);
    for (const NearPair& np : c.near)
      if (np.lower <= c.cut) {
        c.where.push_back({c.ta[np.a].lo, c.ta[np.a].hi});
        c.where.push_back({c.tb[np.b].lo, c.tb[np.b].hi});
      }
    c.extent = std::max({around.lo.cwiseAbs().maxCoeff(), around.hi.cwiseAbs().maxCoeff(), 1.0});
    return c;
  }

  /// Pass 2's tolerance. For a contact, whose regions are whole faces, the
  /// exact tier's finest. For a clearance, a hundredth of the distance found
  /// (the bound is about twice this), never coarser than a tenth of the
  /// sampling's error nor finer than the relative bound asks: the distance
  /// itself is Newton's, exact to rounding; the meshes only certify that
  /// nothing is closer.
  double fineTolerance(bool touching, double found, double extent) const {
    const double sampled = std::max(A_.mesh.errorBound, B_.mesh.errorBound);
    return touching ? std::max(A_.h * implicit::kExactTierTolerance, 1e-8 * (1 + extent))
                    : std::max({0.5 * o_.relativeBound * o_.gap, std::min(0.01 * found, 0.1 * sampled),
                                1e-8 * (1 + extent)});
  }

  /// Pass 2: both B-reps tessellated again at `fine` around pass 1's
  /// triangles (the exact points closer than `cut` lie within the sampled
  /// bounds of them), and their fine triangle pairs closer than that.
  struct Fine {
    std::optional<nurbs::TriangleMesh> keepA, keepB; ///< the refined meshes (none: the sampled one is fine enough)
    const nurbs::TriangleMesh* sampledA = nullptr;
    const nurbs::TriangleMesh* sampledB = nullptr;
    std::vector<Tri> fa, fb;
    std::vector<Tri> allA, allB; ///< a contact's: the coarse neighbours too (its region's boundary)
    std::vector<NearPair> near;
    const nurbs::TriangleMesh& ma() const { return keepA ? *keepA : *sampledA; }
    const nurbs::TriangleMesh& mb() const { return keepB ? *keepB : *sampledB; }
  };

  void refine(const Coarse& coarse, bool touching, double fine, Fine& f) const {
    const double grow = 2 * (A_.mesh.errorBound + B_.mesh.errorBound) + fine;
    const std::vector<Box3> regions = detail::gatheredBoxes(coarse.where, grow);
    const auto remesh = [&](const Occupancy& o, std::optional<nurbs::TriangleMesh>& keep) {
      if (!o.brep || o.mesh.regionErrorBound <= fine)
        return;
      nurbs::TessellationOptions to;
      to.tolerance = fine;
      to.coarseTolerance = std::max(o.tolerance, fine);
      to.fineRegions = regions;
      keep = nurbs::tessellate(*o.brep, to);
    };
    f.sampledA = &A_.mesh;
    f.sampledB = &B_.mesh;
    remesh(A_, f.keepA);
    remesh(B_, f.keepB);
    Box3 inside;
    for (const Box3& r : regions) {
      inside.extend(r.lo);
      inside.extend(r.hi);
    }
    f.fa = trianglesNear(f.ma(), inside, &B_.oriented, coarse.cut);
    f.fb = trianglesNear(f.mb(), inside, &A_.oriented, coarse.cut);
    // Only the fine triangles: every exact point pair closer than `cut` lies
    // over fine cells (their control boxes meet the regions).
    const auto keepFine = [&](std::vector<Tri>& v) {
      v.erase(std::remove_if(v.begin(), v.end(), [&](const Tri& t) { return t.eps > fine * (1 + 1e-6); }), v.end());
    };
    if (touching) {
      f.allA = f.fa;
      f.allB = f.fb;
    }
    if (f.ma().regionErrorBound < f.ma().errorBound)
      keepFine(f.fa);
    if (f.mb().regionErrorBound < f.mb().errorBound)
      keepFine(f.fb);
    f.near = nearPairs(f.fa, f.fb, coarse.cut + 2 * fine);
  }

  struct Seed {
    Polished p;
    int faceA = -1, faceB = -1;
  };

  /// Newton on the exact faces from the closest triangle pairs (the best
  /// few overall and the best of each face pair); the closest result.
  Seed descend(const nurbs::TriangleMesh& ma, const nurbs::TriangleMesh& mb, const std::vector<Tri>& fa,
               const std::vector<Tri>& fb, const std::vector<NearPair>& near) const {
    std::vector<std::size_t> order(near.size());
    for (std::size_t i = 0; i < order.size(); ++i)
      order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
      return near[x].c.d != near[y].c.d ? near[x].c.d < near[y].c.d : x < y;
    });
    std::vector<std::size_t> seeds;
    std::set<std::pair<int, int>> facePairs;
    for (std::size_t k = 0; k < order.size() && seeds.size() < 12; ++k) {
      const NearPair& np = near[order[k]];
      if (facePairs.insert({fa[np.a].face, fb[np.b].face}).second || k < 4)
        seeds.push_back(order[k]);
    }
    Seed best;
    for (const std::size_t s : seeds) {
      const NearPair& np = near[s];
      const Tri& t = fa[np.a];
      const Tri& u = fb[np.b];
      Polished p;
      if (A_.brep && B_.brep) {
        const nurbs::NurbsSurface& SA = A_.brep->faces()[static_cast<std::size_t>(t.face)].surface;
        const nurbs::NurbsSurface& SB = B_.brep->faces()[static_cast<std::size_t>(u.face)].surface;
        const Eigen::Vector2d x = parametersAt(ma, SA, t, np.c.p), y = parametersAt(mb, SB, u, np.c.q);
        p = polish(SA, SB, {x[0], x[1], y[0], y[1]});
      } else {
        p = {np.c.d, np.c.p, np.c.q}; // a mesh given as is is the solid
      }
      if (p.d < best.p.d)
        best = {p, t.face, u.face};
    }
    return best;
  }

  /// A contact: where the two touch, its area and faces.
  PairGap contactAnswer(const Fine& f, const Seed& first, double touch) const {
    PairGap out;
    out.kind = PairGap::Kind::Contact;
    Contact& c = out.contact;
    c.point = 0.5 * (first.p.p + first.p.q);
    contactArea(f.ma(), f.mb(), f.allA, f.allB, f.fa, f.fb, f.near, touch, c);
    if (c.facesA.empty()) {
      c.facesA = {first.faceA};
      c.facesB = {first.faceB};
    }
    return out;
  }

  /// A clearance: Newton's closest points from the fine triangle pairs (or
  /// pass 1's, when closer), the bound from the fine meshes' lower bounds.
  PairGap clearanceAnswer(const Fine& f, const Seed& first, double cut) const {
    PairGap out;
    double lower = cut; // pairs left out in pass 1 are at least that far apart
    for (const NearPair& np : f.near)
      lower = std::min(lower, std::max(0.0, np.lower));
    Seed best = descend(f.ma(), f.mb(), f.fa, f.fb, f.near);
    if (first.p.d < best.p.d)
      best = first;
    if (!(best.p.d < o_.gap))
      return out;
    out.kind = PairGap::Kind::Clearance;
    Clearance& c = out.clearance;
    c.distance = best.p.d;
    c.bound = std::max(0.0, best.p.d - lower);
    c.pointA = best.p.p;
    c.pointB = best.p.q;
    c.faceA = best.faceA;
    c.faceB = best.faceB;
    return out;
  }

  /// The area of planar faces lying on each other with opposite normals,
  /// over the fine triangle pairs in contact.
  void contactArea(const nurbs::TriangleMesh& ma, const nurbs::TriangleMesh& mb, const std::vector<Tri>& allA,
                   const std::vector<Tri>& allB, const std::vector<Tri>& fa, const std::vector<Tri>& fb,
                   const std::vector<NearPair>& near, double touch, Contact& c) const {
    std::vector<char> planarA, planarB;
    for (const auto& f : A_.brep ? A_.brep->faces() : std::vector<nurbs::BrepFace>{})
      planarA.push_back(nurbs::isPlanar(f.surface) ? 1 : 0);
    for (const auto& f : B_.brep ? B_.brep->faces() : std::vector<nurbs::BrepFace>{})
      planarB.push_back(nurbs::isPlanar(f.surface) ? 1 : 0);
    const auto planar = [](const std::vector<char>& v, int face) {
      return v.empty() || (static_cast<std::size_t>(face) < v.size() && v[static_cast<std::size_t>(face)]);
    };
    struct Piece {
      std::uint32_t t, u;
      std::vector<std::pair<int, double>> edges;
    };
    std::vector<Piece> pieces;
    std::vector<char> inA(ma.triangles.size(), 0), inB(mb.triangles.size(), 0);
    std::set<int> facesA, facesB;
    double area = 0;
    std::vector<std::pair<int, double>> edges;
    for (const NearPair& np : near) {
      const Tri& t = fa[np.a];
      const Tri& u = fb[np.b];
      const bool flat = planar(planarA, t.face) && planar(planarB, u.face);
      // Planar faces: the triangles touch and lie in one plane. Curved faces
      // on each other: the triangles are within their bounds of each other.
      if (flat ? np.c.d > touch : np.lower > touch)
        continue;
      const Vec3 nt = (t.p[1] - t.p[0]).cross(t.p[2] - t.p[0]).normalized();
      const Vec3 nu = (u.p[1] - u.p[0]).cross(u.p[2] - u.p[0]).normalized();
      if (nt.dot(nu) > (flat ? -(1 - 1e-9) : -0.99))
        continue; // not facing each other
      if (flat) {
        bool onPlane = true;
        for (int k = 0; k < 3; ++k)
          onPlane = onPlane && std::abs(nu.dot(t.p[k] - u.p[0])) <= touch;
        if (!onPlane)
          continue;
      }
      Vec3 centre;
      const double a = overlapArea(t, u, edges, centre);
      if (!(a > 0))
        continue;
      if (!flat && A_.brep && B_.brep) {
        // The piece counts where the exact faces lie on each other: its
        // centre on A's surface, projected onto B's.
        const nurbs::NurbsSurface& SA = A_.brep->faces()[static_cast<std::size_t>(t.face)].surface;
        const nurbs::NurbsSurface& SB = B_.brep->faces()[static_cast<std::size_t>(u.face)].surface;
        const Eigen::Vector2d x = parametersAt(ma, SA, t, centre);
        const Vec3 onA = SA.point(x[0], x[1]);
        const Eigen::Vector2d y = parametersAt(mb, SB, u, nurbs::closestPointOnTriangle(onA, u.p[0], u.p[1], u.p[2]));
        if (SB.closestPointFrom(onA, y[0], y[1]).distance > touch)
          continue;
      }
      area += a;
      inA[t.id] = inB[u.id] = 1;
      pieces.push_back({t.id, u.id, edges});
      facesA.insert(t.face);
      facesB.insert(u.face);
    }
    // The bound: the region's boundary — the pieces' edges on a triangle
    // edge with no triangle in contact across it (the face's boundary, or
    // where the contact ends inside a face, as at a revolved profile's
    // crease) — times that triangle's bound.
    double boundary = 0;
    if (!pieces.empty()) {
      const auto acrossA = acrossEdges(ma, allA), acrossB = acrossEdges(mb, allB);
      std::vector<double> epsA(ma.triangles.size(), 0), epsB(mb.triangles.size(), 0);
      for (const Tri& t : fa)
        epsA[t.id] = t.eps;
      for (const Tri& u : fb)
        epsB[u.id] = u.eps;
      for (const Piece& p : pieces)
        for (const auto& [tag, length] : p.edges) {
          const bool ofA = tag < 3;
          const std::int32_t across =
              ofA ? acrossA[p.t][static_cast<std::size_t>(tag)] : acrossB[p.u][static_cast<std::size_t>(tag - 3)];
          const std::vector<char>& in = ofA ? inA : inB;
          if (across < 0 || !in[static_cast<std::size_t>(across)])
            boundary += length * (ofA ? epsA[p.t] : epsB[p.u]);
        }
    }
    if (facesA.empty()) {
      // No area (a line or points): the faces whose triangles touch facing
      // each other (two rods side by side: their sides, not the rims' caps).
      for (const NearPair& np : near) {
        const Tri& t = fa[np.a];
        const Tri& u = fb[np.b];
        const Vec3 nt = (t.p[1] - t.p[0]).cross(t.p[2] - t.p[0]).normalized();
        const Vec3 nu = (u.p[1] - u.p[0]).cross(u.p[2] - u.p[0]).normalized();
        if (np.c.d <= touch && nt.dot(nu) < -0.9) {
          facesA.insert(t.face);
          facesB.insert(u.face);
        }
      }
    }
    c.area = area;
    c.areaBound = boundary;
    c.facesA.assign(facesA.begin(), facesA.end());
    c.facesB.assign(facesB.begin(), facesB.end());
  }

  const Occupancy& A_;
  const Occupancy& B_;
  const GapOptions& o_;
};

} // namespace

void validateGap(double gap) {
  if (!(gap > 0) || !std::isfinite(gap)) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", gap);
    throw InputError("gap", std::string("must be a positive length in model units, not ") + text);
  }
}

GapReport gapAnalysis(const std::vector<FeatureInput>& features, const std::vector<ExactOverlap>& overlaps,
                      const GapOptions& options) {
  validateGap(options.gap);
  std::vector<const Occupancy*> feats;
  for (const auto& f : features) {
    const Occupancy* occ = f.levelSet.occupancy().get();
    if (!occ)
      throw InputError("feature '" + f.id + "'", "has not been sampled");
    feats.push_back(occ);
  }
  std::set<std::pair<int, int>> overlapping;
  for (const auto& o : overlaps)
    overlapping.insert({std::min(o.a, o.b), std::max(o.a, o.b)});
  // Pairs whose boxes come within the gap (plus the sampled meshes' bounds).
  std::vector<int> order(feats.size());
  for (std::size_t i = 0; i < order.size(); ++i)
    order[i] = static_cast<int>(i);
  const auto box = [&](int i) -> const Box3& { return feats[static_cast<std::size_t>(i)]->bounds; };
  std::sort(order.begin(), order.end(),
            [&](int x, int y) { return box(x).lo.x() != box(y).lo.x() ? box(x).lo.x() < box(y).lo.x() : x < y; });
  double eps = 0;
  for (const Occupancy* f : feats)
    eps = std::max(eps, f->mesh.errorBound);
  const double reach = options.gap + 2 * eps;
  std::vector<std::pair<int, int>> pairs;
  for (std::size_t p = 0; p < order.size(); ++p)
    for (std::size_t q = p + 1; q < order.size(); ++q) {
      if (box(order[q]).lo.x() > box(order[p]).hi.x() + reach)
        break;
      const int a = std::min(order[p], order[q]), b = std::max(order[p], order[q]);
      if (!box(a).meets(box(b), reach) || overlapping.count({a, b}))
        continue;
      // Oriented boxes (they hold the exact solids) each grown by half the
      // gap along every axis: parted, the solids are farther apart than it.
      implicit::OrientedBox oa = feats[static_cast<std::size_t>(a)]->oriented,
                            ob = feats[static_cast<std::size_t>(b)]->oriented;
      oa.half.array() += 0.5 * options.gap;
      ob.half.array() += 0.5 * options.gap;
      if (!implicit::separated(oa, ob))
        pairs.emplace_back(a, b);
    }
  std::sort(pairs.begin(), pairs.end());
  std::vector<PairGap> found(pairs.size());
  ProgressStage progress("clearances and contacts", pairs.size());
  tbb::parallel_for(std::size_t{0}, pairs.size(), [&](std::size_t k) {
    const auto [a, b] = pairs[k];
    found[k] = PairGapper(*feats[static_cast<std::size_t>(a)], *feats[static_cast<std::size_t>(b)], options).run();
    progress.step();
  });
  GapReport out;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    if (found[k].kind == PairGap::Kind::Contact) {
      found[k].contact.a = pairs[k].first;
      found[k].contact.b = pairs[k].second;
      out.contacts.push_back(std::move(found[k].contact));
    } else if (found[k].kind == PairGap::Kind::Clearance) {
      found[k].clearance.a = pairs[k].first;
      found[k].clearance.b = pairs[k].second;
      out.clearances.push_back(found[k].clearance);
    }
  }
  std::stable_sort(out.contacts.begin(), out.contacts.end(),
                   [](const Contact& x, const Contact& y) { return x.area > y.area; });
  std::stable_sort(out.clearances.begin(), out.clearances.end(),
                   [](const Clearance& x, const Clearance& y) { return x.distance < y.distance; });
  return out;
}

} // namespace semform::cells
