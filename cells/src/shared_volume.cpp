#include "shared_volume.h"

#include "semform/nurbs/brep.h"
#include "union_find.h"

#include <CGAL/box_intersection_d.h>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>

// Why by hand: CGAL's corefinement (Polygon_mesh_processing) builds the
// intersection mesh itself, with exact constructions and a halfedge
// structure per feature; a volume only needs each triangle's part inside the
// other solid as a soup of edges (no topology, no output mesh), and the
// point tests reuse the scan conversion's z buckets.

namespace semform::cells::detail {

namespace {

using implicit::Crossing;
using implicit::Occupancy;
using nurbs::Vec3;

struct Tri {
  Vec3 p[3];
  std::int32_t v[3]; ///< the mesh's vertex indices
  std::int32_t id;   ///< the mesh's triangle index
  Vec3 n;            ///< (p1 − p0) × (p2 − p0): twice the area along the outward normal
  double nlen = 0;
  double eps = 0; ///< certified distance from the exact surface over it (its cell's bound)
  Vec3 lo, hi;
};

/// A point where a triangle meets the other triangle's plane: the crossing
/// of its edge k = (p[k], p[k+1]) at parameter t.
struct PlanePoint {
  Vec3 x;
  int edge = -1;
  double t = 0;
};

struct Seg {
  std::uint32_t tri;
  Vec3 p, q; ///< the other solid's inside lies on the left (about the triangle's normal)
};
struct Cut {
  std::uint32_t tri;
  int edge;
  double t;
  bool soft; ///< at the edge of the other triangle (within rounding): maybe not a crossing
};

/// One mesh's triangles near the pair and what the other mesh does to them.
struct Side {
  const Occupancy* self = nullptr;
  const Occupancy* other = nullptr;
  bool lower = true; ///< this is A (B counts as displaced by (−δ, −δ², +ε), see distances)
  std::vector<Tri> tris;
  std::vector<Seg> segs;
  std::vector<Cut> cuts;
  /// The other mesh's triangles each triangle is near (by triangle: CSR
  /// offsets into nearWith), for nearArea.
  std::vector<std::uint32_t> nearStart, nearWith;
  const Side* otherSide = nullptr;
  double tau = 0; ///< two triangles t, u are near within t.eps + u.eps + tau
  /// The triangles counted in the bound (inside the other solid or near its surface).
  std::vector<std::uint32_t> movers;
  /// Triangles counted whole in the bound for now, with the area counted:
  /// nearArea may replace it (see sharedVolume).
  std::vector<std::pair<std::uint32_t, double>> deferred;
};

/// Area of the part of triangle t within `reach` of triangle u's prism:
/// t clipped (Sutherland–Hodgman) by u's slab (its plane ± reach) and its
/// three edges' planes along the normal, each pushed out by reach, then the
/// polygon's vector area. A point within reach of u is within reach of its
/// plane and of each edge's half-space, so the part of t within reach of u
/// lies there (a long oblique strip's box would hold most of t).
double areaNear(const Tri& t, const Tri& u, double reach) {
  struct Plane {
    Vec3 n;
    double c; ///< inside: n · p <= c
  };
  std::array<Plane, 5> planes;
  const Vec3 n = u.n / u.nlen;
  planes[0] = {n, n.dot(u.p[0]) + reach}; // the slab first: it cuts most
  planes[1] = {-n, -n.dot(u.p[0]) + reach};
  for (int k = 0; k < 3; ++k) {
    // (edge × n) points away from the triangle (u.n is (p1 − p0) × (p2 − p0)).
    const Vec3 out = (u.p[(k + 1) % 3] - u.p[k]).cross(n).normalized();
    planes[static_cast<std::size_t>(2 + k)] = {out, out.dot(u.p[k]) + reach};
  }
  std::array<Vec3, 12> bufA, bufB;
  Vec3* a = bufA.data();
  Vec3* b = bufB.data();
  std::size_t m = 3;
  for (int k = 0; k < 3; ++k)
    a[k] = t.p[k];
  std::array<double, 12> d;
  bool clipped = false;
  for (const Plane& pl : planes) {
    bool all = true, none = true;
    for (std::size_t i = 0; i < m; ++i) {
      d[i] = pl.n.dot(a[i]) - pl.c;
      all = all && d[i] <= 0;
      none = none && d[i] > 0;
    }
    if (none)
      return 0;
    if (all)
      continue; // the polygon is on the inside of this plane
    std::size_t out = 0;
    for (std::size_t i = 0; i < m && out + 2 <= bufB.size(); ++i) {
      const std::size_t j = (i + 1) % m;
      if (d[i] <= 0)
        b[out++] = a[i];
      if ((d[i] <= 0) != (d[j] <= 0))
        b[out++] = a[i] + d[i] / (d[i] - d[j]) * (a[j] - a[i]);
    }
    std::swap(a, b);
    m = out;
    clipped = true;
  }
  if (!clipped)
    return 0.5 * t.nlen;
  Vec3 area = Vec3::Zero();
  for (std::size_t i = 1; i + 1 < m; ++i)
    area += (a[i] - a[0]).cross(a[i + 1] - a[0]);
  return 0.5 * area.norm();
}

/// Whether a separating axis of the two triangles (their normals, then the
/// nine cross products of their edges) parts their projections by more than
/// `d`: then they are more than d apart.
bool apart(const Tri& t, const Tri& u, double d) {
  const auto side = [d](const Tri& x, const Tri& plane) {
    int above = 0, below = 0;
    for (int k = 0; k < 3; ++k) {
      const double s = plane.n.dot(x.p[k] - plane.p[0]) / plane.nlen;
      above += s > d;
      below += s < -d;
    }
    return above == 3 || below == 3;
  };
  if (side(t, u) || side(u, t))
    return true;
  // The nine axes across an edge of each (the separating axes two
  // triangles have besides their normals): two long strips of crossing
  // rods are rarely parted by either plane.
  for (int i = 0; i < 3; ++i) {
    const Vec3 e = t.p[(i + 1) % 3] - t.p[i];
    for (int j = 0; j < 3; ++j) {
      const Vec3 L = e.cross(u.p[(j + 1) % 3] - u.p[j]);
      const double len2 = L.squaredNorm();
      if (!(len2 > 1e-24 * e.squaredNorm() * e.squaredNorm()))
        continue;
      double tlo = L.dot(t.p[0]), thi = tlo, ulo = L.dot(u.p[0]), uhi = ulo;
      for (int k = 1; k < 3; ++k) {
        const double a = L.dot(t.p[k]), b = L.dot(u.p[k]);
        tlo = std::min(tlo, a);
        thi = std::max(thi, a);
        ulo = std::min(ulo, b);
        uhi = std::max(uhi, b);
      }
      const double gap = std::max(ulo - thi, tlo - uhi); // > d·|L|, without the root
      if (gap > 0 && gap * gap > d * d * len2)
        return true;
    }
  }
  return false;
}

/// The area of triangle t's parts within the two errors of the triangles
/// of the other mesh it is near (their prisms, summed), at most its area: made only for the triangles whose error can
/// move the volume there (not those wholly inside the other solid).
double nearArea(const Side& s, std::uint32_t t, double limit) {
  double a = 0;
  for (std::uint32_t k = s.nearStart[t]; k < s.nearStart[t + 1] && a < limit; ++k) {
    const Tri& u = s.otherSide->tris[s.nearWith[k]];
    a += areaNear(s.tris[t], u, s.tris[t].eps + u.eps + s.tau);
  }
  return std::min(a, limit);
}

/// The mesh's triangles whose boxes meet [lo, hi], each with its certified
/// error (the mesh's regional bound when it has none per triangle).
std::vector<Tri> trianglesIn(const nurbs::TriangleMesh& m, const Vec3& lo, const Vec3& hi) {
  std::vector<Tri> out;
  const bool each = m.triangleBounds.size() == m.triangles.size();
  for (std::size_t i = 0; i < m.triangles.size(); ++i) {
    const auto& t = m.triangles[i];
    Tri x;
    x.id = static_cast<std::int32_t>(i);
    x.eps = each ? static_cast<double>(m.triangleBounds[i]) : m.regionErrorBound;
    for (int k = 0; k < 3; ++k) {
      x.v[k] = t[static_cast<std::size_t>(k)];
      x.p[k] = m.vertices[static_cast<std::size_t>(x.v[k])];
    }
    x.lo = x.p[0].cwiseMin(x.p[1]).cwiseMin(x.p[2]);
    x.hi = x.p[0].cwiseMax(x.p[1]).cwiseMax(x.p[2]);
    if ((x.lo.array() > hi.array()).any() || (x.hi.array() < lo.array()).any())
      continue;
    x.n = (x.p[1] - x.p[0]).cross(x.p[2] - x.p[0]);
    x.nlen = x.n.norm();
    if (!(x.nlen > 0))
      continue; // a collapsed triangle bounds nothing
    out.push_back(x);
  }
  return out;
}

/// The sections s ∈ [0, 1] of the triangle A0 + s·[u, v] (the segment
/// from A0 + s·u to A0 + s·v) that meet the oriented box grown by `grow`:
/// an interval (empty: first > second). Along each axis the section's
/// projection runs between two linear functions of s, so the interval is
/// exact; it is widened by rounding.
std::pair<double, double> sectionsIn(const Vec3& A0, const Vec3& u, const Vec3& v, const implicit::OrientedBox& b,
                                     double grow) {
  double s0 = 0, s1 = 1;
  for (int k = 0; k < 3 && s0 <= s1; ++k) {
    const Vec3 axis = b.axes.col(k);
    const double alpha = axis.dot(A0 - b.centre), H = b.half[k] + grow;
    const double bu = axis.dot(u), bv = axis.dot(v);
    const double bmin = std::min(bu, bv), bmax = std::max(bu, bv);
    const double slack = 1e-9 * (std::abs(alpha) + H + std::abs(bmin) + std::abs(bmax));
    // c + s·beta <= limit for s in [s0, s1]: a half-line each (or all, or none).
    const auto atMost = [&](double c, double beta, double limit) {
      if (beta > 0)
        s1 = std::min(s1, (limit - c) / beta);
      else if (beta < 0)
        s0 = std::max(s0, (limit - c) / beta);
      else if (c > limit)
        s1 = -1;
    };
    atMost(alpha, bmin, H + slack);   // the section's low end is not above the slab
    atMost(-alpha, -bmax, H + slack); // its high end is not below it
  }
  return {std::max(0.0, s0 - 1e-9), std::min(1.0, s1 + 1e-9)};
}

/// Where triangle t crosses the plane its signed distances d (none zero,
/// see distances) describe: two points, on the two edges whose ends are on
/// opposite sides.
void planePoints(const Tri& t, const double d[3], PlanePoint out[2]) {
  int n = 0;
  for (int k = 0; k < 3; ++k) {
    const int j = (k + 1) % 3;
    if ((d[k] > 0) != (d[j] > 0)) {
      const double s = d[k] / (d[k] - d[j]);
      out[n++] = {t.p[k] + s * (t.p[j] - t.p[k]), k, s};
    }
  }
}

/// Signed distances of t's corners from the plane of u. Within tau of the
/// plane a corner is moved off it by the symbolic displacement of its mesh:
/// B is displaced by (−δ, −δ², +ε) relative to A with ε ≫ δ ≫ δ² > 0
/// infinitesimal (lift = +1 for B's corners, −1 for A's), the displacement
/// the point tests use (castZ's tie rule and the z rule of insideOther), so
/// no corner stays on a plane and coincident faces are decided one way
/// everywhere. False when all three corners are on one side.
bool distances(const Tri& t, const Tri& u, double tau, double lift, double d[3]) {
  const Vec3& n = u.n;
  // n ≠ 0 (collapsed triangles are not kept), so the sign is never 0.
  const double sign =
      lift * (n.z() != 0 ? (n.z() > 0 ? 1 : -1) : -(n.x() != 0 ? (n.x() > 0 ? 1 : -1) : (n.y() > 0 ? 1 : -1)));
  int pos = 0;
  for (int k = 0; k < 3; ++k) {
    d[k] = n.dot(t.p[k] - u.p[0]) / u.nlen;
    if (std::abs(d[k]) <= tau)
      d[k] = sign * 1e-300;
    pos += d[k] > 0;
  }
  return pos == 1 || pos == 2;
}

/// The segment where triangles a (of side A) and b (of side B) cross,
/// recorded on both sides with the cuts it makes on their edges.
void intersect(const Tri& a, std::uint32_t ia, const Tri& b, std::uint32_t ib, double tau, Side& A, Side& B) {
  double da[3], db[3];
  if (!distances(a, b, tau, -1, da) || !distances(b, a, tau, +1, db))
    return;
  PlanePoint pa[2], pb[2];
  planePoints(a, da, pa);
  planePoints(b, db, pb);
  const Vec3 dir = a.n.cross(b.n);
  double sa[2] = {dir.dot(pa[0].x), dir.dot(pa[1].x)}, sb[2] = {dir.dot(pb[0].x), dir.dot(pb[1].x)};
  if (sa[0] > sa[1]) {
    std::swap(sa[0], sa[1]);
    std::swap(pa[0], pa[1]);
  }
  if (sb[0] > sb[1]) {
    std::swap(sb[0], sb[1]);
    std::swap(pb[0], pb[1]);
  }
  const double slack = tau * dir.norm();
  if (std::min(sa[1], sb[1]) < std::max(sa[0], sb[0]) - slack)
    return; // the two chords on the common line do not overlap
  // The segment's ends P (low) and Q (high) along dir, each taken from the
  // triangle whose chord ends there (from a on a tie).
  const Vec3& P = sa[0] >= sb[0] ? pa[0].x : pb[0].x;
  const Vec3& Q = sa[1] <= sb[1] ? pa[1].x : pb[1].x;
  A.segs.push_back({ia, P, Q}); // dir = n_a × n_b: b's solid lies on the left
  B.segs.push_back({ib, Q, P});
  // Where an edge's crossing of the other plane lies inside the other
  // triangle (within tau: where edges of both cross, rounding must not lose
  // the cut; a cut too many only splits an edge piece), the other surface
  // cuts that edge.
  for (int k = 0; k < 2; ++k) {
    if (sa[k] >= sb[0] - slack && sa[k] <= sb[1] + slack)
      A.cuts.push_back({ia, pa[k].edge, pa[k].t, sa[k] - sb[0] <= slack || sb[1] - sa[k] <= slack});
    if (sb[k] >= sa[0] - slack && sb[k] <= sa[1] + slack)
      B.cuts.push_back({ib, pb[k].edge, pb[k].t, sb[k] - sa[0] <= slack || sa[1] - sb[k] <= slack});
  }
}

/// Whether p lies inside the other solid of `s`, B displaced by
/// (−δ, −δ², +ε) relative to A (see distances): a point of A on B's top is
/// inside, a point of B on A's top is outside; on walls the castZ tie rule,
/// mirrored for B's points.
bool insideOther(const Side& s, const Vec3& p, double tau, std::vector<Crossing>& buf) {
  implicit::castZ(*s.other, p.x(), p.y(), buf, s.lower ? 1 : -1);
  int w = 0;
  for (const Crossing& c : buf)
    if (s.lower ? c.t < p.z() - tau : c.t <= p.z() + tau)
      w += c.dir;
  return w > 0;
}

/// ∫ (z − z0) n_z dS over the planar region bounded by the edge p → q and
/// its fan apex o (exact for z linear over the plane).
double fanTerm(const Vec3& o, const Vec3& p, const Vec3& q, double z0) {
  const double cz = (p.x() - o.x()) * (q.y() - o.y()) - (p.y() - o.y()) * (q.x() - o.x());
  return 0.5 * cz * ((o.z() + p.z() + q.z()) / 3 - z0);
}

/// The volume between triangle T and the exact surface it was made from
/// (positive where the surface bulges outward of it), to second order: the
/// surface's offset from the flat triangle is quadratic over it to leading
/// order, vanishes at the corners, and a quadratic's integral over a
/// triangle is a third of its area times the sum of its values at the edge
/// midpoints (so (1/6) n · Σ (S(edge midpoint's parameters) − chord
/// midpoint), n twice the area along the normal). 0 without the B-rep or
/// the corners' parameters, and on planar faces.
double capOf(const Side& s, const std::vector<char>& planarFace, const Tri& T) {
  const Occupancy& o = *s.self;
  if (!o.brep || o.mesh.cornerUV.empty())
    return 0;
  const auto id = static_cast<std::size_t>(T.id);
  const auto face = static_cast<std::size_t>(o.mesh.faceIds[id]);
  if (planarFace[face])
    return 0;
  const nurbs::NurbsSurface& S = o.brep->faces()[face].surface;
  const auto& uv = o.mesh.cornerUV[id];
  Vec3 d = Vec3::Zero();
  for (std::size_t k = 0; k < 3; ++k) {
    const std::size_t j = (k + 1) % 3;
    const nurbs::Vec2 m = 0.5 * (uv[k] + uv[j]);
    d += S.point(m.x(), m.y()) - 0.5 * (T.p[k] + T.p[j]);
  }
  return T.n.dot(d) / 6;
}

/// The sum over one side's triangles of the integral over their parts inside the other solid.
void integrate(Side& s, double tau, double z0, SharedVolume& out) {
  // Each triangle's part inside the other solid also adds that part of its
  // cap (capOf): the exact surface's volume, not the flat triangle's.
  std::vector<char> planarFace;
  if (s.self->brep)
    for (const auto& f : s.self->brep->faces())
      planarFace.push_back(nurbs::isPlanar(f.surface) ? 1 : 0);
  const auto addCap = [&](const Tri& T, double fraction) {
    if (fraction > 0)
      out.curvature += fraction * capOf(s, planarFace, T);
  };
  const auto n = static_cast<std::uint32_t>(s.tris.size());
  // Segments and cuts grouped by triangle (a counting sort: a pair of
  // parallel rods has hundreds of thousands), cuts then ordered along each
  // edge within their triangle's few.
  const auto byTriangle = [n](auto& items) {
    std::vector<std::uint32_t> start(n + 1, 0);
    for (const auto& x : items)
      ++start[x.tri + 1];
    for (std::uint32_t t = 0; t < n; ++t)
      start[t + 1] += start[t];
    std::remove_reference_t<decltype(items)> sorted(items.size());
    for (const auto& x : items)
      sorted[start[x.tri]++] = x;
    items.swap(sorted);
  };
  byTriangle(s.segs);
  byTriangle(s.cuts);
  for (std::size_t a = 0; a < s.cuts.size();) {
    std::size_t b = a + 1;
    while (b < s.cuts.size() && s.cuts[b].tri == s.cuts[a].tri)
      ++b;
    std::sort(s.cuts.begin() + static_cast<std::ptrdiff_t>(a), s.cuts.begin() + static_cast<std::ptrdiff_t>(b),
              [](const Cut& x, const Cut& y) { return x.edge != y.edge ? x.edge < y.edge : x.t < y.t; });
    a = b;
  }
  std::vector<Crossing> buf;
  // Triangles the other surface does not touch, joined across edges it
  // does not cut, are all inside or all outside: one point test per group.
  std::vector<char> touched(n, 0);
  for (const Seg& g : s.segs)
    touched[g.tri] = 1;
  for (const Cut& c : s.cuts)
    touched[c.tri] = 1;
  for (std::uint32_t t = 0; t < n; ++t)
    if (s.tris[t].n.z() == 0)
      touched[t] = 1; // vertical pairs are not intersected (neither contributes): no cuts to trust
  UnionFind group(n);
  std::vector<std::int32_t> local(s.self->mesh.triangles.size(), -1);
  for (std::uint32_t t = 0; t < n; ++t)
    local[static_cast<std::size_t>(s.tris[t].id)] = static_cast<std::int32_t>(t);
  for (std::uint32_t t = 0; t < n; ++t)
    for (const std::int32_t across : s.self->adjacent[static_cast<std::size_t>(s.tris[t].id)]) {
      const std::int32_t u = across < 0 ? -1 : local[static_cast<std::size_t>(across)];
      if (u >= 0 && !touched[t] && !touched[static_cast<std::size_t>(u)])
        group.unite(t, static_cast<std::uint32_t>(u));
    }
  std::vector<signed char> groupInside(n, -1);
  // The side of each mesh vertex, tested once (shared by its triangles).
  std::vector<signed char> vertexSide(s.self->mesh.vertices.size(), -1);
  const auto vertexInside = [&](std::int32_t v, const Vec3& p) {
    signed char& side = vertexSide[static_cast<std::size_t>(v)];
    if (side < 0)
      side = insideOther(s, p, tau, buf) ? 1 : 0;
    return side == 1;
  };
  std::vector<double> ts;
  std::size_t si = 0, ci = 0;
  std::vector<std::pair<Vec3, Vec3>> boundary;
  for (std::uint32_t t = 0; t < s.tris.size(); ++t) {
    const Tri& T = s.tris[t];
    const std::size_t s0 = si, c0 = ci;
    while (si < s.segs.size() && s.segs[si].tri == t)
      ++si;
    while (ci < s.cuts.size() && s.cuts[ci].tri == t)
      ++ci;
    // The bound: the triangle's error times the area of its part that can
    // move the volume (see SharedVolume::boundA).
    double& bound = s.lower ? out.boundA : out.boundB;
    const auto count = [&](double area) {
      bound += T.eps * area;
      s.movers.push_back(t);
    };
    if (T.n.z() == 0) {
      // Vertical: (z − z0) n_z vanishes on it; its error still counts where
      // it is inside the other solid (untouched: one point test) or near it.
      const Vec3 centre = (T.p[0] + T.p[1] + T.p[2]) / 3;
      const bool outside = s0 == si && c0 == ci && !insideOther(s, centre, tau, buf);
      if (outside && s.nearStart[t + 1] == s.nearStart[t])
        continue; // neither inside nor near
      // Not clipped (vertical pairs are not intersected): a cut one counts half its cap.
      addCap(T, outside ? 0 : (s0 == si && c0 == ci ? 1 : 0.5));
      count(0.5 * T.nlen);
      if (outside)
        s.deferred.emplace_back(t, 0.5 * T.nlen);
      continue;
    }
    const Vec3 o = (T.p[0] + T.p[1] + T.p[2]) / 3;
    const double whole = 0.5 * T.n.z() * (o.z() - z0);
    if (s0 == si && c0 == ci) {
      signed char& in = groupInside[group.find(t)];
      if (in < 0)
        in = insideOther(s, o, tau, buf) ? 1 : 0;
      if (in) {
        out.volume += whole;
        out.area += 0.5 * T.nlen;
        addCap(T, 1);
      }
      if (!in && s.nearStart[t + 1] > s.nearStart[t]) {
        count(0.5 * T.nlen);
        s.deferred.emplace_back(t, 0.5 * T.nlen);
      } else if (in) {
        count(0.5 * T.nlen);
      }
      continue;
    }
    boundary.clear();
    for (std::size_t k = s0; k < si; ++k)
      boundary.emplace_back(s.segs[k].p, s.segs[k].q);
    std::size_t c = c0;
    for (int e = 0; e < 3; ++e) {
      const Vec3& a = T.p[e];
      const Vec3& b = T.p[(e + 1) % 3];
      ts.clear();
      bool clean = true;
      for (; c < ci && s.cuts[c].edge == e; ++c) {
        const double tc = s.cuts[c].t;
        clean = clean && !s.cuts[c].soft && tc >= 1e-9 && tc <= 1 - 1e-9;
        if (ts.empty() || tc - ts.back() > 1e-9)
          ts.push_back(tc); // one crossing seen from two triangles of the other mesh counts once
      }
      ts.push_back(1);
      // The pieces alternate inside / outside from the first corner's side
      // when every cut is a clean crossing inside the edge and the parity
      // brings it to the other corner's side; otherwise (a corner on the
      // other surface, a tangency, a cut at the edge of the other triangle)
      // each piece is tested at its middle.
      const bool ia = vertexInside(T.v[e], a);
      const bool alternate = clean && (ia != ((ts.size() - 1) % 2 == 1)) == vertexInside(T.v[(e + 1) % 3], b);
      bool in = ia;
      double from = 0;
      for (double to : ts) {
        if (to > from) {
          if (!alternate)
            in = insideOther(s, a + (0.5 * (from + to)) * (b - a), tau, buf);
          if (in)
            boundary.emplace_back(from == 0 ? a : Vec3(a + from * (b - a)), to == 1 ? b : Vec3(a + to * (b - a)));
        }
        in = !in;
        from = to;
      }
    }
    // A closed boundary sums to zero; anything else is a degenerate
    // configuration the cuts did not resolve: settle the triangle whole.
    Vec3 sum = Vec3::Zero();
    double perimeter = 0;
    for (const auto& [p, q] : boundary) {
      sum += q - p;
      perimeter += (q - p).norm();
    }
    if (sum.norm() > 1e-9 * (perimeter + (T.hi - T.lo).norm())) {
      if (insideOther(s, o, tau, buf)) {
        out.volume += whole;
        out.area += 0.5 * T.nlen;
        addCap(T, 1);
      }
      out.unresolved += std::abs(whole);
      count(0.5 * T.nlen);
      continue;
    }
    Vec3 vectorArea = Vec3::Zero();
    for (const auto& [p, q] : boundary) {
      out.volume += fanTerm(o, p, q, z0);
      vectorArea += (p - o).cross(q - o);
    }
    const double inside = 0.5 * std::abs(vectorArea.dot(T.n)) / T.nlen;
    out.area += inside;
    addCap(T, std::min(1.0, inside / (0.5 * T.nlen)));
    // Cut by the other surface: its part inside, and its part near that surface.
    count(0.5 * T.nlen);
    s.deferred.emplace_back(t, std::max(0.0, 0.5 * T.nlen - inside));
  }
}

} // namespace

SharedVolume sharedVolume(const Occupancy& a, const Occupancy& b, const double lo[3], const double hi[3],
                          bool onlyIfCrossing, bool orInside, double relativeTarget, double absoluteTarget) {
  SharedVolume out;
  Vec3 blo(lo[0], lo[1], lo[2]), bhi(hi[0], hi[1], hi[2]);
  const double scale = 1 + std::max(blo.cwiseAbs().maxCoeff(), bhi.cwiseAbs().maxCoeff());
  // Faces closer than this are one face (decided by the +z lift).
  // Regional meshes (the exact tier's contact meshes) are fine in the box: their fine bound counts.
  const double tau = std::max(1e-3 * std::min(a.mesh.regionErrorBound, b.mesh.regionErrorBound), 1e-10 * scale);
  // Triangles within their two errors of the other mesh can move the
  // volume (boundA, boundB): each triangle's own error (a regional mesh's
  // coarse parts have the sampling's), so the box is grown by the largest.
  const double reach = a.mesh.errorBound + b.mesh.errorBound + tau;
  blo.array() -= 4 * tau + reach;
  bhi.array() += 4 * tau + reach;
  Side A, B;
  A.self = &a;
  A.other = &b;
  A.lower = true;
  B.self = &b;
  B.other = &a;
  B.lower = false;
  A.tris = trianglesIn(a.mesh, blo, bhi);
  B.tris = trianglesIn(b.mesh, blo, bhi);
  // A triangle outside the other mesh's oriented box (grown by the two
  // errors) is outside the other solid and not near its surface: it can
  // move nothing (two long oblique rods' boxes hold most of both).
  double epsA = 0, epsB = 0;
  for (const Tri& t : A.tris)
    epsA = std::max(epsA, t.eps);
  for (const Tri& t : B.tris)
    epsB = std::max(epsB, t.eps);
  const auto keepNear = [&](std::vector<Tri>& tris, const Occupancy& other, double otherEps) {
    tris.erase(std::remove_if(
                   tris.begin(), tris.end(),
                   [&](const Tri& t) { return implicit::outside(other.oriented, t.p, t.eps + otherEps + 5 * tau); }),
               tris.end());
  };
  keepNear(A.tris, b, epsB);
  keepNear(B.tris, a, epsA);
  if (A.tris.empty() && B.tris.empty())
    return out;
  A.tau = B.tau = tau;

  // Candidate triangle pairs: CGAL's box intersection (a streaming segment
  // tree over the three axes) on the triangles' boxes, each of A's grown by
  // its error plus B's largest (and tau).
  // A one-way sweep along one axis met every pair overlapping along that
  // axis: two revolved knobs meeting at a random angle held tens of millions.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> nearPairs;
  using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, std::uint32_t>;
  // A long thin triangle (an oblique rod's side strip) is given one box per
  // slice across its length (up to 16, about 4 h long): its own box is a
  // diagonal's cube and met every strip of the other rod.
  const double slice = 4 * a.h;
  const auto boxes = [slice, tau](const std::vector<Tri>& tris, double other, const implicit::OrientedBox& far,
                                  double farEps) {
    std::vector<Box> list;
    list.reserve(tris.size());
    double g = 0;
    const auto add = [&](const Vec3& from, const Vec3& to, std::uint32_t t) {
      double lo3[3] = {from.x() - g, from.y() - g, from.z() - g};
      double hi3[3] = {to.x() + g, to.y() + g, to.z() + g};
      list.emplace_back(lo3, hi3, t);
    };
    for (std::uint32_t t = 0; t < tris.size(); ++t) {
      const Tri& x = tris[t];
      g = other < 0 ? 0.0 : x.eps + other + tau;
      // The apex: the corner opposite the shortest edge.
      int apex = 0;
      double shortest = std::numeric_limits<double>::infinity(), longest = 0;
      for (int k = 0; k < 3; ++k) {
        const double e = (x.p[(k + 2) % 3] - x.p[(k + 1) % 3]).norm();
        longest = std::max(longest, e);
        if (e < shortest) {
          shortest = e;
          apex = k;
        }
      }
      const Vec3& A0 = x.p[apex];
      const Vec3 u = x.p[(apex + 1) % 3] - A0, v = x.p[(apex + 2) % 3] - A0;
      // The part of the triangle that can meet the other mesh: its sections
      // A0 + s·[u, v] that reach the other's oriented box grown by the two
      // errors (the triangle is outside it past that range: keepNear).
      const auto [s0, s1] = sectionsIn(A0, u, v, far, x.eps + farEps + 5 * tau);
      if (!(s0 <= s1))
        continue;
      // Sliced only where the box is fat: its middle extent well over the
      // triangle's width (an axis-aligned strip's box is already thin).
      Vec3 ext = x.hi - x.lo;
      std::sort(ext.data(), ext.data() + 3);
      const double width = x.nlen / std::max(longest, 1e-300);
      const int n =
          ext[1] > 4 * width ? static_cast<int>(std::clamp(std::ceil((s1 - s0) * longest / slice), 1.0, 16.0)) : 1;
      if (n == 1 && s0 == 0 && s1 == 1) {
        add(x.lo, x.hi, t);
        continue;
      }
      for (int i = 0; i < n; ++i) {
        const double a0 = s0 + (s1 - s0) * i / n, a1 = i + 1 == n ? s1 : s0 + (s1 - s0) * (i + 1) / n;
        const Vec3 c[4] = {A0 + a0 * u, A0 + a0 * v, A0 + a1 * u, A0 + a1 * v};
        Vec3 from = c[0], to = c[0];
        for (const Vec3& q : c) {
          from = from.cwiseMin(q);
          to = to.cwiseMax(q);
        }
        add(from, to, t);
      }
    }
    return list;
  };
  std::vector<Box> ba = boxes(A.tris, epsB, b.oriented, epsB), bb = boxes(B.tris, -1, a.oriented, epsA);
  // Boxes within their two errors: the pair is looked at for nearness, and crossed
  // when both boxes meet within tau and one of them is not vertical
  // (vertical pairs contribute nothing to the integral).
  const auto visit = [&](std::uint32_t ia, std::uint32_t ib) {
    const Tri& ta = A.tris[ia];
    const Tri& tb = B.tris[ib];
    bool crossing = !(ta.n.z() == 0 && tb.n.z() == 0);
    const double grow = ta.eps + tb.eps + tau;
    for (int k = 0; k < 3; ++k) {
      const double gap = std::max(ta.lo[k] - tb.hi[k], tb.lo[k] - ta.hi[k]);
      if (gap > grow)
        return;
      crossing = crossing && gap <= tau;
    }
    // Near when they cross, else unless a separating axis parts them by
    // more than the two errors.
    const std::size_t crossed = A.segs.size();
    if (crossing)
      intersect(ta, ia, tb, ib, tau, A, B);
    if (A.segs.size() == crossed && apart(ta, tb, grow))
      return;
    nearPairs.emplace_back(ia, ib);
  };
  // Triangle pairs met by several slices are visited once, in order.
  // The cutoff below which CGAL scans instead of splitting its segment tree:
  // 200 rather than its default 10 (fastest on the benchmark families'
  // pairs, a few hundred to tens of thousands of boxes a side, since the
  // boxes cover only the part of each triangle in the other's oriented box:
  // 200 oblique cylinders' shared volumes 0.48 s → 0.39 s against 500, the
  // lofts unchanged; the same pairs).
  std::vector<std::uint64_t> candidates;
  CGAL::box_intersection_d(
      ba.begin(), ba.end(), bb.begin(), bb.end(),
      [&](const Box& x, const Box& y) { candidates.push_back(static_cast<std::uint64_t>(x.info()) << 32 | y.info()); },
      std::ptrdiff_t{200});
  std::sort(candidates.begin(), candidates.end());
  candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
  for (const std::uint64_t c : candidates)
    visit(static_cast<std::uint32_t>(c >> 32), static_cast<std::uint32_t>(c & 0xffffffffu));
  // The near pairs by triangle, for each side (counting sorts).
  const auto byTriangle = [&](Side& side, bool first) {
    const std::size_t n = side.tris.size();
    side.nearStart.assign(n + 1, 0);
    for (const auto& pr : nearPairs)
      ++side.nearStart[(first ? pr.first : pr.second) + 1];
    for (std::size_t t = 0; t < n; ++t)
      side.nearStart[t + 1] += side.nearStart[t];
    side.nearWith.resize(nearPairs.size());
    std::vector<std::uint32_t> at(side.nearStart.begin(), side.nearStart.end() - 1);
    for (const auto& pr : nearPairs)
      side.nearWith[at[first ? pr.first : pr.second]++] = first ? pr.second : pr.first;
  };
  A.otherSide = &B;
  B.otherSide = &A;
  out.crossed = !A.segs.empty() || !B.segs.empty();
  out.near = !nearPairs.empty();
  if (onlyIfCrossing && !out.crossed) {
    if (!orInside)
      return out;
    // Surfaces that do not cross: one solid inside the other, or apart.
    std::vector<Crossing> buf;
    const auto someInside = [&](const Side& s) {
      return !s.tris.empty() && insideOther(s, (s.tris[0].p[0] + s.tris[0].p[1] + s.tris[0].p[2]) / 3, tau, buf);
    };
    out.contained = someInside(A) || someInside(B);
    if (!out.contained)
      return out;
  }
  byTriangle(A, true);
  byTriangle(B, false);
  const double z0 = 0.5 * (lo[2] + hi[2]);
  integrate(A, tau, z0, out);
  integrate(B, tau, z0, out);
  // Over the target, the triangles near the other surface count only their
  // parts near it (clipped: costly, so only when the whole ones do not do).
  if (out.boundA + out.boundB + out.unresolved + std::abs(out.curvature) >
      std::max(relativeTarget * std::abs(out.volume + out.curvature), absoluteTarget))
    for (Side* side : {&A, &B})
      for (const auto& [t, counted] : side->deferred)
        (side == &A ? out.boundA : out.boundB) -= side->tris[t].eps * (counted - nearArea(*side, t, counted));
  // The movers' boxes, gathered (the exact tier refines only there).
  std::vector<nurbs::Box3> moving;
  for (const Side* side : {&A, &B})
    for (const std::uint32_t t : side->movers)
      moving.push_back({side->tris[t].lo, side->tris[t].hi});
  out.movers = gatheredBoxes(moving, 0);
  return out;
}

std::vector<nurbs::Box3> gatheredBoxes(const std::vector<nurbs::Box3>& boxes, double grow) {
  nurbs::Box3 all;
  for (const nurbs::Box3& b : boxes) {
    all.extend(b.lo);
    all.extend(b.hi);
  }
  if (all.empty())
    return {};
  const double cell = std::max((all.hi - all.lo).maxCoeff() / 4, 1e-300);
  std::array<nurbs::Box3, 64> grid;
  for (const nurbs::Box3& b : boxes) {
    const Vec3 c = 0.5 * (b.lo + b.hi) - all.lo;
    std::size_t key = 0;
    for (int k = 0; k < 3; ++k)
      key = 4 * key + static_cast<std::size_t>(std::clamp(static_cast<int>(c[k] / cell), 0, 3));
    grid[key].extend(b.lo);
    grid[key].extend(b.hi);
  }
  std::vector<nurbs::Box3> out;
  for (const nurbs::Box3& g : grid)
    if (!g.empty())
      out.push_back({g.lo - Vec3::Constant(grow), g.hi + Vec3::Constant(grow)});
  return out;
}

} // namespace semform::cells::detail
