#include "shared_volume.h"

#include "union_find.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <unordered_map>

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
};

/// The mesh's triangles whose boxes meet [lo, hi], and their area.
std::vector<Tri> trianglesIn(const nurbs::TriangleMesh& m, const Vec3& lo, const Vec3& hi, double& area) {
  std::vector<Tri> out;
  area = 0;
  for (std::size_t i = 0; i < m.triangles.size(); ++i) {
    const auto& t = m.triangles[i];
    Tri x;
    x.id = static_cast<std::int32_t>(i);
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
    area += 0.5 * x.nlen;
    out.push_back(x);
  }
  return out;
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

/// The sum over one side's triangles of the integral over their parts inside the other solid.
void integrate(Side& s, double tau, double z0, SharedVolume& out) {
  const auto byTri = [](const auto& x, const auto& y) { return x.tri < y.tri; };
  std::sort(s.segs.begin(), s.segs.end(), byTri);
  std::sort(s.cuts.begin(), s.cuts.end(), [](const Cut& x, const Cut& y) {
    return x.tri != y.tri ? x.tri < y.tri : x.edge != y.edge ? x.edge < y.edge : x.t < y.t;
  });
  std::vector<Crossing> buf;
  // Triangles the other surface does not touch, joined across edges it
  // does not cut, are all inside or all outside: one point test per group.
  const auto n = static_cast<std::uint32_t>(s.tris.size());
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
  std::unordered_map<std::int32_t, bool> vertexSide;
  const auto vertexInside = [&](std::int32_t v, const Vec3& p) {
    const auto it = vertexSide.find(v);
    if (it != vertexSide.end())
      return it->second;
    const bool in = insideOther(s, p, tau, buf);
    vertexSide.emplace(v, in);
    return in;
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
    if (T.n.z() == 0)
      continue; // vertical: (z − z0) n_z vanishes on it
    const Vec3 o = (T.p[0] + T.p[1] + T.p[2]) / 3;
    const double whole = 0.5 * T.n.z() * (o.z() - z0);
    if (s0 == si && c0 == ci) {
      signed char& in = groupInside[group.find(t)];
      if (in < 0)
        in = insideOther(s, o, tau, buf) ? 1 : 0;
      if (in) {
        out.volume += whole;
        out.area += 0.5 * T.nlen;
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
      }
      out.unresolved += std::abs(whole);
      continue;
    }
    Vec3 vectorArea = Vec3::Zero();
    for (const auto& [p, q] : boundary) {
      out.volume += fanTerm(o, p, q, z0);
      vectorArea += (p - o).cross(q - o);
    }
    out.area += 0.5 * std::abs(vectorArea.dot(T.n)) / T.nlen;
  }
}

} // namespace

SharedVolume sharedVolume(const Occupancy& a, const Occupancy& b, const double lo[3], const double hi[3],
                          bool onlyIfCrossing) {
  SharedVolume out;
  Vec3 blo(lo[0], lo[1], lo[2]), bhi(hi[0], hi[1], hi[2]);
  const double scale = 1 + std::max(blo.cwiseAbs().maxCoeff(), bhi.cwiseAbs().maxCoeff());
  // Faces closer than this are one face (decided by the +z lift).
  const double tau = std::max(1e-3 * std::min(a.mesh.errorBound, b.mesh.errorBound), 1e-10 * scale);
  blo.array() -= 4 * tau;
  bhi.array() += 4 * tau;
  Side A, B;
  A.self = &a;
  A.other = &b;
  A.lower = true;
  B.self = &b;
  B.other = &a;
  B.lower = false;
  A.tris = trianglesIn(a.mesh, blo, bhi, out.nearAreaA);
  B.tris = trianglesIn(b.mesh, blo, bhi, out.nearAreaB);
  if (A.tris.empty() && B.tris.empty())
    return out;

  // Candidate triangle pairs through a uniform grid over the box: each pair
  // whose boxes meet is tested once, in the cell holding the low corner of
  // the boxes' intersection.
  const Vec3 ext = bhi - blo;
  const double n = static_cast<double>(A.tris.size() + B.tris.size());
  double g = std::cbrt(std::max(ext.prod(), 1e-300) / (2 * n));
  std::array<int, 3> dim{};
  for (;;) {
    double cells = 1;
    for (int k = 0; k < 3; ++k) {
      dim[static_cast<std::size_t>(k)] = std::clamp(static_cast<int>(std::ceil(ext[k] / g)), 1, 256);
      cells *= dim[static_cast<std::size_t>(k)];
    }
    if (cells <= 8 * n + 512)
      break;
    g *= 1.5;
  }
  const auto cellOf = [&](int k, double v) {
    return std::clamp(static_cast<int>((v - blo[k]) / ext[k] * dim[static_cast<std::size_t>(k)]), 0,
                      dim[static_cast<std::size_t>(k)] - 1);
  };
  const auto index = [&](int i, int j, int k) {
    return (static_cast<std::size_t>(i) * static_cast<std::size_t>(dim[1]) + static_cast<std::size_t>(j)) *
               static_cast<std::size_t>(dim[2]) +
           static_cast<std::size_t>(k);
  };
  const std::size_t cells =
      static_cast<std::size_t>(dim[0]) * static_cast<std::size_t>(dim[1]) * static_cast<std::size_t>(dim[2]);
  const auto bin = [&](const std::vector<Tri>& tris, std::vector<std::uint32_t>& start,
                       std::vector<std::uint32_t>& items) {
    std::vector<std::pair<std::uint32_t, std::uint32_t>> entries;
    for (std::uint32_t t = 0; t < tris.size(); ++t) {
      const Tri& T = tris[t];
      const int i0 = cellOf(0, T.lo.x()), i1 = cellOf(0, T.hi.x());
      const int j0 = cellOf(1, T.lo.y()), j1 = cellOf(1, T.hi.y());
      const int k0 = cellOf(2, T.lo.z()), k1 = cellOf(2, T.hi.z());
      for (int i = i0; i <= i1; ++i)
        for (int j = j0; j <= j1; ++j)
          for (int k = k0; k <= k1; ++k)
            entries.emplace_back(static_cast<std::uint32_t>(index(i, j, k)), t);
    }
    start.assign(cells + 1, 0);
    for (const auto& e : entries)
      ++start[e.first + 1];
    for (std::size_t c = 0; c < cells; ++c)
      start[c + 1] += start[c];
    items.resize(entries.size());
    std::vector<std::uint32_t> at(start.begin(), start.end() - 1);
    for (const auto& e : entries)
      items[at[e.first]++] = e.second;
  };
  std::vector<std::uint32_t> startA, itemsA, startB, itemsB;
  bin(A.tris, startA, itemsA);
  bin(B.tris, startB, itemsB);
  for (int i = 0; i < dim[0]; ++i)
    for (int j = 0; j < dim[1]; ++j)
      for (int k = 0; k < dim[2]; ++k) {
        const std::size_t c = index(i, j, k);
        for (std::uint32_t x = startA[c]; x < startA[c + 1]; ++x) {
          const Tri& ta = A.tris[itemsA[x]];
          for (std::uint32_t y = startB[c]; y < startB[c + 1]; ++y) {
            const Tri& tb = B.tris[itemsB[y]];
            if (ta.n.z() == 0 && tb.n.z() == 0)
              continue; // neither contributes
            const Vec3 mlo = ta.lo.cwiseMax(tb.lo), mhi = ta.hi.cwiseMin(tb.hi);
            if ((mlo.array() > mhi.array() + tau).any())
              continue;
            if (cellOf(0, mlo.x()) != i || cellOf(1, mlo.y()) != j || cellOf(2, mlo.z()) != k)
              continue; // tested in another cell
            intersect(ta, itemsA[x], tb, itemsB[y], tau, A, B);
          }
        }
      }
  out.crossed = !A.segs.empty() || !B.segs.empty();
  if (onlyIfCrossing && !out.crossed)
    return out;
  const double z0 = 0.5 * (lo[2] + hi[2]);
  integrate(A, tau, z0, out);
  integrate(B, tau, z0, out);
  return out;
}

} // namespace semform::cells::detail
