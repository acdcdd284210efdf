#include "occupancy.h"

#include "semform/nurbs/error.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>
#include <type_traits>

// Scan conversion by hand: OpenVDB's mesh-to-volume computes a narrow band
// of distances (and needs it to find the inside), which costs a band of
// voxels on every side of every surface; inside / outside at voxel centres
// needs only the ray crossings, one per boundary voxel face. No library
// here offers a watertight parity rasteriser over a column grid.

namespace semform::implicit {

namespace {

struct P2 {
  double x, y;
};

bool lexLess(const P2& a, const P2& b) {
  return a.x < b.x || (a.x == b.x && a.y < b.y);
}

double orient(const P2& u, const P2& v, const P2& p) {
  return (v.x - u.x) * (p.y - u.y) - (v.y - u.y) * (p.x - u.x);
}

/// One triangle projected along an axis.
struct Projected {
  P2 v[3];
  double t[3];
  double area = 0; ///< orient(v0, v1, v2); > 0: the normal points along +axis
  bool valid = false;
};

Projected project(const nurbs::TriangleMesh& m, std::size_t tri, int axis) {
  const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
  Projected p;
  for (int k = 0; k < 3; ++k) {
    const nurbs::Vec3& q = m.vertices[static_cast<std::size_t>(m.triangles[tri][static_cast<std::size_t>(k)])];
    p.v[k] = {q[a1], q[a2]};
    p.t[k] = q[axis];
  }
  p.area = orient(p.v[0], p.v[1], p.v[2]);
  p.valid = p.area != 0 && std::isfinite(p.area);
  return p;
}

Projected fromStored(const ProjectedTriangle& s) {
  Projected p;
  for (int k = 0; k < 3; ++k) {
    p.v[k] = {s.x[k], s.y[k]};
    p.t[k] = s.z[k];
  }
  p.area = s.area;
  p.valid = s.area != 0 && std::isfinite(s.area);
  return p;
}

/// A projected triangle's edges, each in lexicographic order of its ends, so
/// that the two triangles sharing an edge compute exactly opposite sides for
/// a point; a point on an edge takes the side of p + σ·δ·(1, δ) for an
/// infinitesimal δ (σ = ±1, the perturbation): orient(a, b, p + σδ(1, δ)) =
/// σ((b.x − a.x)·δ² − (b.y − a.y)·δ). Made once per triangle for the many
/// rays a scan line casts through it.
struct PreparedTriangle {
  struct Edge {
    P2 a, b;   // lexicographically ordered ends
    bool flip; // the triangle runs b -> a
    int tie;   // side of a point on the edge for perturbation +1, before the flip
  } e[3];
  const Projected* p;
};

PreparedTriangle prepare(const Projected& p) {
  PreparedTriangle q;
  q.p = &p;
  const int corner[3][2] = {{1, 2}, {2, 0}, {0, 1}}; // the edge opposite corner k, as crosses orders them
  for (int k = 0; k < 3; ++k) {
    const P2& u = p.v[corner[k][0]];
    const P2& v = p.v[corner[k][1]];
    auto& e = q.e[k];
    e.flip = lexLess(v, u);
    e.a = e.flip ? v : u;
    e.b = e.flip ? u : v;
    e.tie = e.b.y != e.a.y ? (e.b.y > e.a.y ? -1 : 1) : (e.b.x > e.a.x ? 1 : -1);
  }
  return q;
}

/// Whether the ray at pt crosses the prepared triangle, and where. Kept
/// inline: the scan runs it for every column of a triangle's span, millions
/// of times per model.
[[gnu::always_inline]] inline bool crossesPrepared(const PreparedTriangle& q, const P2& pt, double& t,
                                                   int perturbation = 1) {
  const Projected& p = *q.p;
  const int sigma = p.area > 0 ? 1 : -1;
  double v[3];
  for (int k = 0; k < 3; ++k) {
    const auto& e = q.e[k];
    double x = orient(e.a, e.b, pt);
    int s = x > 0 ? 1 : x < 0 ? -1 : e.tie * perturbation;
    if (e.flip) {
      x = -x;
      s = -s;
    }
    if (s != sigma)
      return false;
    v[k] = x;
  }
  const double l0 = v[0] / p.area, l1 = v[1] / p.area, l2 = v[2] / p.area;
  t = l0 * p.t[0] + l1 * p.t[1] + l2 * p.t[2];
  t = std::clamp(t, std::min({p.t[0], p.t[1], p.t[2]}), std::max({p.t[0], p.t[1], p.t[2]}));
  return true;
}

/// Whether the ray at q crosses the projected triangle, and where.
bool crosses(const Projected& p, const P2& q, double& t, int perturbation = 1) {
  return crossesPrepared(prepare(p), q, t, perturbation);
}

int floorDiv(int a, int b) {
  return a >= 0 ? a / b : -((-a + b - 1) / b);
}

/// The lattice every scan-converted vertex and crossing is put on, in
/// voxels: 2^-20 of a voxel (5·10⁻⁷ mm at h = 0.5). Voxel centres (i + 1/2)
/// lie on it, so a face through voxel centres — a fin of identical features
/// placed on the grid — lies exactly on them whatever the solver's 10⁻¹⁵
/// noise, and the one tie rule (a centre on an entering face is inside, on a
/// leaving face outside; a column on an edge takes the perturbed side)
/// decides every such face the same way (issue 27: identical fins got 2 or 3
/// voxels).
constexpr double kLattice = 0x1p20;

/// A world coordinate in voxels, on the lattice.
double onLattice(double x, double h) {
  return std::nearbyint(x / h * kLattice) / kLattice;
}

/// Index range of the voxel centres (i + 1/2)·h inside [lo, hi].
std::pair<int, int> centreRange(double lo, double hi, double h) {
  return {static_cast<int>(std::ceil(onLattice(lo, h) - 0.5)), static_cast<int>(std::floor(onLattice(hi, h) - 0.5))};
}

/// Puts the mesh's vertices on the lattice (kLattice), each moving at most
/// half a lattice step along each axis: the mesh's certified error grows by
/// that much.
void snapToLattice(nurbs::TriangleMesh& mesh, double h) {
  for (auto& v : mesh.vertices)
    for (int a = 0; a < 3; ++a)
      v[a] = onLattice(v[a], h) * h;
  const double moved = std::sqrt(3.0) * 0.5 * h / kLattice;
  mesh.errorBound += moved;
  mesh.regionErrorBound += moved;
  for (float& b : mesh.triangleBounds)
    b = std::nextafter(static_cast<float>(b + moved), std::numeric_limits<float>::infinity());
}

InputError keyRangeError() {
  return InputError("voxel_size", "the model spans more than 2^" + std::to_string(kKeyBits + 2) +
                                      " voxels along an axis; use a larger voxel size");
}

/// Before anything is allocated: voxel index v must fit the block keys.
void checkIndex(double v) {
  if (!(std::abs(v) < static_cast<double>(kKeyBias) * kBlockDim - 16))
    throw keyRangeError();
}

AxisScan scanAxis(const nurbs::TriangleMesh& m, const Occupancy& occ, int axis) {
  const double h = occ.h;
  const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
  AxisScan s;
  s.axis = axis;
  // Plain ints, not structured bindings: the lambda below captures them,
  // which clang before 16 refuses for bindings.
  int i0 = 0, i1 = 0, j0 = 0, j1 = 0;
  std::tie(i0, i1) = centreRange(occ.bounds.lo[a1], occ.bounds.hi[a1], h);
  std::tie(j0, j1) = centreRange(occ.bounds.lo[a2], occ.bounds.hi[a2], h);
  s.i0 = i0;
  s.j0 = j0;
  s.ni = std::max(0, i1 - i0 + 1);
  s.nj = std::max(0, j1 - j0 + 1);
  std::vector<std::pair<std::uint32_t, Crossing>> hits;
  for (std::size_t tri = 0; tri < m.triangles.size(); ++tri) {
    const Projected p = project(m, tri, axis);
    if (!p.valid)
      continue;
    const auto [xi0, xi1] =
        centreRange(std::min({p.v[0].x, p.v[1].x, p.v[2].x}), std::max({p.v[0].x, p.v[1].x, p.v[2].x}), h);
    const auto [yj0, yj1] =
        centreRange(std::min({p.v[0].y, p.v[1].y, p.v[2].y}), std::max({p.v[0].y, p.v[1].y, p.v[2].y}), h);
    const int ia = std::max(xi0, i0), ib = std::min(xi1, i1), ja = std::max(yj0, j0), jb = std::min(yj1, j1);
    if (ia > ib || ja > jb)
      continue;
    const PreparedTriangle prepared = prepare(p);
    const auto test = [&](int i, int j) {
      double t = 0;
      if (!crossesPrepared(prepared, {(i + 0.5) * h, (j + 0.5) * h}, t))
        return;
      Crossing c;
      c.t = t;
      c.face = m.faceIds[tri];
      c.dir = p.area > 0 ? -1 : 1;
      hits.emplace_back(static_cast<std::uint32_t>((i - i0) * s.nj + (j - j0)), c);
    };
    // Along the box's shorter side, line by line: only the centres of the
    // triangle's span on that line (where its edges cross it), widened by
    // one on each side for round-off, get the exact test, which decides
    // every one of them. A long thin triangle's box held three misses per
    // crossing.
    const bool byRows = ib - ia <= jb - ja; // lines of fixed i, spans along j
    const int oa = byRows ? ia : ja, ob = byRows ? ib : jb, na = byRows ? ja : ia, nb = byRows ? jb : ib;
    for (int o = oa; o <= ob; ++o) {
      const double X = (o + 0.5) * h;
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (int k = 0; k < 3; ++k) {
        const P2& u = p.v[k];
        const P2& v = p.v[(k + 1) % 3];
        const double ux = byRows ? u.x : u.y, uy = byRows ? u.y : u.x;
        const double vx = byRows ? v.x : v.y, vy = byRows ? v.y : v.x;
        if (std::min(ux, vx) > X || std::max(ux, vx) < X)
          continue;
        if (ux == vx) {
          lo = std::min({lo, uy, vy});
          hi = std::max({hi, uy, vy});
          continue;
        }
        const double y = uy + (X - ux) * (vy - uy) / (vx - ux);
        lo = std::min(lo, y);
        hi = std::max(hi, y);
      }
      int a = na, b = nb;
      if (lo <= hi) {
        const auto [ea, eb] = centreRange(lo, hi, h);
        a = std::max(a, ea - 1);
        b = std::min(b, eb + 1);
      }
      for (int q = a; q <= b; ++q) {
        if (byRows)
          test(o, q);
        else
          test(q, o);
      }
    }
  }
  const std::size_t cols = static_cast<std::size_t>(s.ni) * static_cast<std::size_t>(s.nj);
  s.start.assign(cols + 1, 0);
  for (const auto& [c, x] : hits)
    ++s.start[c + 1];
  for (std::size_t c = 0; c < cols; ++c)
    s.start[c + 1] += s.start[c];
  s.items.resize(hits.size());
  std::vector<std::uint32_t> fill(s.start.begin(), s.start.end() - 1);
  for (const auto& [c, x] : hits)
    s.items[fill[c]++] = x;
  const auto before = [](const Crossing& a, const Crossing& b) { return a.t != b.t ? a.t < b.t : a.dir < b.dir; };
  for (std::size_t c = 0; c < cols; ++c) {
    const std::uint32_t b = s.start[c], e = s.start[c + 1];
    if (e - b == 2) { // most columns: one surface in, one out
      if (before(s.items[b + 1], s.items[b]))
        std::swap(s.items[b], s.items[b + 1]);
    } else if (e - b > 2) {
      std::sort(s.items.begin() + b, s.items.begin() + e, before);
    }
  }
  return s;
}

/// Per triangle and edge k (corners k, k+1): the triangle across it, or −1
/// (a border, or an edge shared by more than two triangles).
std::vector<std::array<std::int32_t, 3>> adjacencyOf(const nurbs::TriangleMesh& m) {
  // The edges bucketed by their lower vertex (a counting sort: a sort of
  // all 3·T edges was 5 % of a 100-rod model from the document to the
  // overlaps); within a vertex's bucket, those to the same higher vertex
  // are one edge, whose two triangles are adjacent.
  struct E {
    std::uint32_t high; ///< the edge's higher vertex
    std::uint32_t tri;  ///< triangle << 2 | edge (the memory pre-flight keeps meshes far below 2^30 triangles)
  };
  const std::size_t nv = m.vertices.size();
  std::vector<std::uint32_t> start(nv + 1, 0);
  const auto low = [&](std::size_t t, std::size_t k) {
    return std::min(static_cast<std::uint32_t>(m.triangles[t][k]),
                    static_cast<std::uint32_t>(m.triangles[t][(k + 1) % 3]));
  };
  for (std::size_t t = 0; t < m.triangles.size(); ++t)
    for (std::size_t k = 0; k < 3; ++k)
      ++start[low(t, k) + 1];
  for (std::size_t v = 0; v < nv; ++v)
    start[v + 1] += start[v];
  std::vector<E> edges(start[nv]);
  {
    std::vector<std::uint32_t> at(start.begin(), start.end() - 1);
    for (std::size_t t = 0; t < m.triangles.size(); ++t)
      for (std::size_t k = 0; k < 3; ++k) {
        const auto p = static_cast<std::uint32_t>(m.triangles[t][k]);
        const auto q = static_cast<std::uint32_t>(m.triangles[t][(k + 1) % 3]);
        edges[at[std::min(p, q)]++] = {std::max(p, q), static_cast<std::uint32_t>(t << 2 | k)};
      }
  }
  std::vector<std::array<std::int32_t, 3>> adj(m.triangles.size(), {-1, -1, -1});
  const auto link = [&](const E& a, const E& b) {
    adj[a.tri >> 2][a.tri & 3] = static_cast<std::int32_t>(b.tri >> 2);
    adj[b.tri >> 2][b.tri & 3] = static_cast<std::int32_t>(a.tri >> 2);
  };
  for (std::size_t v = 0; v < nv; ++v) {
    // A vertex's few edges (a cap centre's hundreds) by higher vertex, then
    // triangle: the sort of every edge before, bucket by bucket.
    E* b = edges.data() + start[v];
    E* e = edges.data() + start[v + 1];
    std::sort(b, e, [](const E& x, const E& y) { return x.high != y.high ? x.high < y.high : x.tri < y.tri; });
    for (E* k = b; k != e;) {
      E* r = k + 1;
      while (r != e && r->high == k->high)
        ++r;
      if (r - k == 2) // an edge of exactly two triangles
        link(k[0], k[1]);
      k = r;
    }
  }
  return adj;
}

/// The fold edges of the mesh projected along z (see ColumnBuckets): edges
/// whose triangles' projected orientations differ (a vertical triangle, of
/// zero projected area, differs from every other), edges without exactly
/// one triangle across, and every edge of a vertical triangle (its
/// projection is where a wall stands). Edges projecting to a point are left out.
std::vector<Segment2> foldsOf(const Occupancy& occ) {
  const auto orientation = [&](std::size_t t) {
    const double a = occ.projected[t].area;
    return a > 0 ? 1 : a < 0 ? -1 : 0;
  };
  const nurbs::TriangleMesh& m = occ.mesh;
  std::vector<Segment2> out;
  for (std::size_t t = 0; t < m.triangles.size(); ++t)
    for (std::size_t k = 0; k < 3; ++k) {
      const std::int32_t o = occ.adjacent[t][k];
      if (o >= 0 && static_cast<std::size_t>(o) < t)
        continue; // seen from the other triangle
      const bool fold = o < 0 || orientation(t) == 0 || orientation(t) != orientation(static_cast<std::size_t>(o));
      const auto& p = m.vertices[static_cast<std::size_t>(m.triangles[t][k])];
      const auto& q = m.vertices[static_cast<std::size_t>(m.triangles[t][(k + 1) % 3])];
      if (fold && (p[0] != q[0] || p[1] != q[1]))
        out.push_back({p[0], p[1], q[0], q[1]});
    }
  return out;
}

/// Buckets of the triangles projected along z (occ.projected) and of the
/// fold edges (occ.folds) over the column squares.
/// The extent along u of the part of a projected triangle (corners (u[k],
/// v[k])) inside the band lo <= v <= hi, widened by `slack` on every side
/// (the band too), as [a, b]; false when the triangle misses the band. That
/// part is convex, its corners the triangle's corners in the band and its
/// edges' crossings of the band's two lines.
bool bandExtent(const double u[3], const double v[3], double lo, double hi, double slack, double& a, double& b) {
  lo -= slack;
  hi += slack;
  a = std::numeric_limits<double>::infinity();
  b = -a;
  for (int k = 0; k < 3; ++k) {
    if (v[k] >= lo && v[k] <= hi) {
      a = std::min(a, u[k]);
      b = std::max(b, u[k]);
    }
    const int j = (k + 1) % 3;
    for (const double line : {lo, hi})
      if ((v[k] < line && v[j] > line) || (v[k] > line && v[j] < line)) {
        const double x = u[k] + (line - v[k]) / (v[j] - v[k]) * (u[j] - u[k]);
        a = std::min(a, x);
        b = std::max(b, x);
      }
  }
  if (!(a <= b))
    return false;
  a -= slack;
  b += slack;
  return true;
}

/// The column buckets over the mesh's (x, y) extent, or over `footprint`'s
/// part of it (rays outside it then see nothing); with `folds`, also the
/// covered squares and the fold edges per square (the refined rays' search).
ColumnBuckets bucketsOf(const Occupancy& occ, const nurbs::Box3* footprint = nullptr, bool folds = true) {
  const double h = occ.h;
  ColumnBuckets b;
  double x0 = occ.bounds.lo[0], y0 = occ.bounds.lo[1], x1 = occ.bounds.hi[0], y1 = occ.bounds.hi[1];
  if (footprint) {
    x0 = std::max(x0, footprint->lo[0]);
    y0 = std::max(y0, footprint->lo[1]);
    x1 = std::max(x0, std::min(x1, footprint->hi[0]));
    y1 = std::max(y0, std::min(y1, footprint->hi[1]));
  }
  b.i0 = static_cast<int>(std::floor(x0 / h));
  b.j0 = static_cast<int>(std::floor(y0 / h));
  b.ni = static_cast<int>(std::floor(x1 / h)) - b.i0 + 1;
  b.nj = static_cast<int>(std::floor(y1 / h)) - b.j0 + 1;
  const std::size_t cols = static_cast<std::size_t>(b.ni) * static_cast<std::size_t>(b.nj);
  // The buckets' aspect follows the triangles': kx : ky as their summed
  // extents along x and y (powers of two up to 8, one of them 1).
  double ex = 0, ey = 0;
  for (const auto& p : occ.projected)
    if (p.area != 0) {
      ex += p.hi[0] - p.lo[0];
      ey += p.hi[1] - p.lo[1];
    }
  const auto ratio = [](double a, double c) {
    int k = 1;
    while (k < 8 && a > 2.0 * k * c)
      k *= 2;
    return k;
  };
  b.kx = ratio(ex, ey);
  b.ky = b.kx > 1 ? 1 : ratio(ey, ex);
  b.bni = (b.ni + b.kx - 1) / b.kx;
  b.bnj = (b.nj + b.ky - 1) / b.ky;
  const std::size_t buckets = static_cast<std::size_t>(b.bni) * static_cast<std::size_t>(b.bnj);
  // A box's squares [x0, x1] × [y0, y1] (clamped to the range), or false when it has none.
  const auto range = [&](double lx, double ly, double hx, double hy, int r[4]) {
    r[0] = std::max(static_cast<int>(std::floor(lx / h)) - b.i0, 0);
    r[1] = std::min(static_cast<int>(std::floor(hx / h)) - b.i0, b.ni - 1);
    r[2] = std::max(static_cast<int>(std::floor(ly / h)) - b.j0, 0);
    r[3] = std::min(static_cast<int>(std::floor(hy / h)) - b.j0, b.nj - 1);
    return r[0] <= r[1] && r[2] <= r[3];
  };
  // Counting sort in two passes over the items' buckets (no list of
  // (bucket, item) pairs: a long strip of a rod lies in hundreds of squares).
  const auto bucket = [&](std::size_t count, std::size_t slots, const auto& forSlots, std::vector<std::uint32_t>& start,
                          auto& items) {
    using Index = typename std::remove_reference_t<decltype(items)>::value_type;
    start.assign(slots + 1, 0);
    for (std::size_t k = 0; k < count; ++k)
      forSlots(k, [&](std::size_t c) { ++start[c + 1]; });
    for (std::size_t c = 0; c < slots; ++c)
      start[c + 1] += start[c];
    items.resize(start[slots]);
    std::vector<std::uint32_t> at(start.begin(), start.end() - 1);
    for (std::size_t k = 0; k < count; ++k)
      forSlots(k, [&](std::size_t c) { items[at[c]++] = static_cast<Index>(k); });
  };
  // A triangle is listed in the buckets its projection meets (not in
  // every bucket of its box: an oblique rod's side strips are long
  // diagonal slivers whose boxes cover its whole shadow, so a z ray there
  // tested every strip), band by band along the box's shorter side.
  const double slack = 1e-9 * h;
  const auto triangleBuckets = [&](std::size_t tri, const auto& visit) {
    const ProjectedTriangle& p = occ.projected[tri];
    int r[4];
    if (p.area == 0 || !range(p.lo[0], p.lo[1], p.hi[0], p.hi[1], r))
      return; // vertical: no z ray crosses it
    const int bi0 = r[0] / b.kx, bi1 = r[1] / b.kx, bj0 = r[2] / b.ky, bj1 = r[3] / b.ky;
    const auto at = [&](int i, int j) {
      visit(static_cast<std::size_t>(i) * static_cast<std::size_t>(b.bnj) + static_cast<std::size_t>(j));
    };
    // Bands across the box's shorter side (in buckets), the triangle's
    // extent along the other side in each.
    const bool ofX = bi1 - bi0 <= bj1 - bj0; // bands of fixed x
    const double* across = ofX ? p.x : p.y;
    const double* along = ofX ? p.y : p.x;
    const int k = ofX ? b.kx : b.ky, kAlong = ofX ? b.ky : b.kx, o0 = ofX ? b.i0 : b.j0, a0 = ofX ? b.j0 : b.i0;
    const int first = ofX ? r[2] : r[0], last = ofX ? r[3] : r[1];
    for (int band = ofX ? bi0 : bj0; band <= (ofX ? bi1 : bj1); ++band) {
      double e0 = 0, e1 = 0;
      if (!bandExtent(along, across, (o0 + band * k) * h, (o0 + (band + 1) * k) * h, slack, e0, e1))
        continue;
      const int c0 = std::max(static_cast<int>(std::floor(e0 / h)) - a0, first) / kAlong;
      const int c1 = std::min(static_cast<int>(std::floor(e1 / h)) - a0, last) / kAlong;
      for (int c = c0; c <= c1; ++c)
        at(ofX ? band : c, ofX ? c : band);
    }
  };
  b.wide = occ.projected.size() > 0xffff;
  if (b.wide)
    bucket(occ.projected.size(), buckets, triangleBuckets, b.start, b.items32);
  else
    bucket(occ.projected.size(), buckets, triangleBuckets, b.start, b.items16);
  if (!folds) {
    b.foldStart.assign(cols + 1, 0);
    return b;
  }
  // Covered squares: per row of squares (fixed x), the squares each
  // triangle's projection meets, added to a difference array along the
  // row, then summed.
  {
    const std::size_t w = static_cast<std::size_t>(b.nj) + 1;
    std::vector<std::int32_t> diff(static_cast<std::size_t>(b.ni) * w, 0);
    for (const auto& p : occ.projected) {
      int r[4];
      if (p.area == 0 || !range(p.lo[0], p.lo[1], p.hi[0], p.hi[1], r))
        continue;
      for (int i = r[0]; i <= r[1]; ++i) {
        double lo = 0, hi = 0;
        if (!bandExtent(p.y, p.x, (b.i0 + i) * h, (b.i0 + i + 1) * h, slack, lo, hi))
          continue;
        const int ja = std::max(static_cast<int>(std::floor(lo / h)) - b.j0, r[2]);
        const int jb = std::min(static_cast<int>(std::floor(hi / h)) - b.j0, r[3]);
        if (ja > jb)
          continue;
        ++diff[static_cast<std::size_t>(i) * w + static_cast<std::size_t>(ja)];
        --diff[static_cast<std::size_t>(i) * w + static_cast<std::size_t>(jb) + 1];
      }
    }
    b.covered.assign(cols, 0);
    for (std::size_t i = 0; i < static_cast<std::size_t>(b.ni); ++i) {
      std::int32_t run = 0;
      for (std::size_t j = 0; j < static_cast<std::size_t>(b.nj); ++j) {
        run += diff[i * w + j];
        b.covered[i * static_cast<std::size_t>(b.nj) + j] = run > 0;
      }
    }
  }
  bucket(
      occ.folds.size(), cols,
      [&](std::size_t f, const auto& visit) {
        const Segment2& s = occ.folds[f];
        int r[4];
        if (!range(std::min(s.x0, s.x1), std::min(s.y0, s.y1), std::max(s.x0, s.x1), std::max(s.y0, s.y1), r))
          return;
        for (int i = r[0]; i <= r[1]; ++i)
          for (int j = r[2]; j <= r[3]; ++j)
            if (segmentMeetsBox(s, (i + b.i0) * h, (j + b.j0) * h, (i + b.i0 + 1) * h, (j + b.j0 + 1) * h))
              visit(static_cast<std::size_t>(i) * static_cast<std::size_t>(b.nj) + static_cast<std::size_t>(j));
      },
      b.foldStart, b.foldItems);
  return b;
}

/// Interior blocks from the z scan: per block column, the voxels whose
/// centres lie where the winding count is positive.
FeatureBlocks blocksOf(const Occupancy& occ, double maxBlocks) {
  const AxisScan& s = occ.scans[2];
  const double h = occ.h;
  FeatureBlocks fb;
  if (s.ni == 0 || s.nj == 0)
    return fb;
  const auto [k0, k1] = centreRange(occ.bounds.lo[2], occ.bounds.hi[2], h);
  if (k1 < k0)
    return fb;
  const int bx0 = floorDiv(s.i0, kBlockDim), bx1 = floorDiv(s.i0 + s.ni - 1, kBlockDim);
  const int by0 = floorDiv(s.j0, kBlockDim), by1 = floorDiv(s.j0 + s.nj - 1, kBlockDim);
  const int bz0 = floorDiv(k0, kBlockDim), bz1 = floorDiv(k1, kBlockDim);
  const double blocks = double(bx1 - bx0 + 1) * double(by1 - by0 + 1) * double(bz1 - bz0 + 1);
  if (blocks > maxBlocks)
    throw InputError("voxel_size",
                     "the feature spans " + formatNumber(blocks) + " blocks of 8³ voxels; use a larger voxel size");
  const std::size_t nbz = static_cast<std::size_t>(bz1 - bz0 + 1);
  std::vector<BlockMask> col(nbz);
  std::vector<int> counts(nbz);
  for (int bx = bx0; bx <= bx1; ++bx)
    for (int by = by0; by <= by1; ++by) {
      std::fill(col.begin(), col.end(), BlockMask{});
      bool any = false;
      for (int lx = 0; lx < kBlockDim; ++lx)
        for (int ly = 0; ly < kBlockDim; ++ly) {
          const auto [b, e] = s.column(bx * kBlockDim + lx, by * kBlockDim + ly);
          int wind = 0;
          double enter = 0;
          for (const Crossing* c = b; c != e; ++c) {
            const int before = wind;
            wind += c->dir;
            if (before <= 0 && wind > 0)
              enter = c->t;
            if (before > 0 && wind <= 0) {
              // Voxels k with (k + 1/2)·h in [enter, c->t).
              const int ka = std::max(static_cast<int>(std::ceil(onLattice(enter, h) - 0.5)), k0);
              const int kb = std::min(static_cast<int>(std::ceil(onLattice(c->t, h) - 0.5)) - 1, k1);
              for (int k = ka; k <= kb;) {
                const int bz = floorDiv(k, kBlockDim);
                const int lz0 = k - bz * kBlockDim, lz1 = std::min(kb - bz * kBlockDim, kBlockDim - 1);
                const std::uint64_t bits = ((std::uint64_t{1} << (lz1 - lz0 + 1)) - 1) << lz0;
                col[static_cast<std::size_t>(bz - bz0)][static_cast<std::size_t>(lx)] |= bits << (ly * kBlockDim);
                any = true;
                k = (bz + 1) * kBlockDim;
              }
            }
          }
        }
      if (!any)
        continue;
      for (std::size_t z = 0; z < nbz; ++z) {
        const BlockMask& m = col[z];
        int count = 0;
        for (std::uint64_t w : m)
          count += __builtin_popcountll(w);
        if (count == 0)
          continue;
        fb.keys.push_back(blockKeyOf(bx * kBlockDim, by * kBlockDim, (bz0 + static_cast<int>(z)) * kBlockDim));
        if (count == kBlockVoxels) {
          fb.mask.push_back(-1);
        } else {
          fb.mask.push_back(static_cast<std::int32_t>(fb.masks.size()));
          fb.masks.push_back(m);
        }
      }
    }
  return fb;
}

} // namespace

bool tryBlockKeyOf(int x, int y, int z, BlockKey& key) {
  BlockKey k = 0;
  for (int v : {x, y, z}) {
    const std::int64_t b = (static_cast<std::int64_t>(v) >> 3) + kKeyBias;
    if (b < 1 || b >= (std::int64_t{1} << kKeyBits) - 1)
      return false;
    k = (k << kKeyBits) | static_cast<BlockKey>(b);
  }
  key = k;
  return true;
}

BlockKey blockKeyOf(int x, int y, int z) {
  BlockKey k = 0;
  if (!tryBlockKeyOf(x, y, z, k))
    throw keyRangeError();
  return k;
}

std::pair<const Crossing*, const Crossing*> AxisScan::column(int i, int j) const {
  if (i < i0 || j < j0 || i >= i0 + ni || j >= j0 + nj)
    return {nullptr, nullptr};
  const std::size_t c =
      static_cast<std::size_t>(i - i0) * static_cast<std::size_t>(nj) + static_cast<std::size_t>(j - j0);
  return {items.data() + start[c], items.data() + start[c + 1]};
}

OrientedBox orientedBox(const nurbs::TriangleMesh& mesh) {
  const auto& V = mesh.vertices;
  OrientedBox b;
  nurbs::Vec3 mean = nurbs::Vec3::Zero();
  for (const auto& v : V)
    mean += v;
  mean /= static_cast<double>(std::max<std::size_t>(V.size(), 1));
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& v : V)
    cov += (v - mean) * (v - mean).transpose();
  b.axes = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors();
  nurbs::Vec3 lo = nurbs::Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const auto& v : V) {
    const nurbs::Vec3 q = b.axes.transpose() * v;
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  b.centre = b.axes * (0.5 * (lo + hi));
  b.half = 0.5 * (hi - lo) + nurbs::Vec3::Constant(mesh.errorBound + 1e-9 * (1 + b.centre.norm()));
  return b;
}

namespace {

/// The mesh's box, checked against the block keys' range.
void boundsOf(const nurbs::TriangleMesh& mesh, Occupancy& occ) {
  for (const auto& v : mesh.vertices)
    occ.bounds.extend(v);
  if (mesh.vertices.empty())
    occ.bounds.lo = occ.bounds.hi = nurbs::Vec3::Zero();
  occ.oriented = orientedBox(mesh);
  for (int a = 0; a < 3; ++a) {
    checkIndex(occ.bounds.lo[a] / occ.h);
    checkIndex(occ.bounds.hi[a] / occ.h);
  }
}

/// What castZ and the exact tier read: the triangles projected along z,
/// their adjacency, the fold edges and the column buckets (see bucketsOf).
void prepareRays(nurbs::TriangleMesh mesh, Occupancy& occ, const nurbs::Box3* footprint = nullptr, bool folds = true) {
  occ.projected.resize(mesh.triangles.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Projected p = project(mesh, t, 2);
    ProjectedTriangle& q = occ.projected[t];
    for (int k = 0; k < 3; ++k) {
      q.x[k] = p.v[k].x;
      q.y[k] = p.v[k].y;
      q.z[k] = p.t[k];
    }
    q.lo[0] = std::min({q.x[0], q.x[1], q.x[2]});
    q.hi[0] = std::max({q.x[0], q.x[1], q.x[2]});
    q.lo[1] = std::min({q.y[0], q.y[1], q.y[2]});
    q.hi[1] = std::max({q.y[0], q.y[1], q.y[2]});
    q.area = p.valid ? p.area : 0.0;
  }
  occ.adjacent = adjacencyOf(mesh);
  occ.mesh = std::move(mesh);
  if (folds)
    occ.folds = foldsOf(occ);
  occ.buckets = bucketsOf(occ, footprint, folds);
}

} // namespace

std::shared_ptr<const Occupancy> contactOccupancy(nurbs::TriangleMesh mesh, double h, const nurbs::Box3& footprint,
                                                  std::shared_ptr<const nurbs::Brep> brep) {
  auto occ = std::make_shared<Occupancy>();
  occ->h = h;
  occ->brep = std::move(brep);
  boundsOf(mesh, *occ);
  prepareRays(std::move(mesh), *occ, &footprint, false);
  return occ;
}

std::shared_ptr<const Occupancy> scanConvert(nurbs::TriangleMesh mesh, double h, double maxBlocks,
                                             std::shared_ptr<const nurbs::Brep> brep, double tolerance) {
  auto occ = std::make_shared<Occupancy>();
  occ->h = h;
  occ->brep = std::move(brep);
  occ->tolerance = tolerance;
  snapToLattice(mesh, h);
  boundsOf(mesh, *occ);
  const nurbs::Vec3 span = (occ->bounds.hi - occ->bounds.lo) / h; // in voxels
  const double cols = span.x() * span.y() + span.y() * span.z() + span.z() * span.x();
  if (cols > 64.0 * maxBlocks)
    throw InputError("voxel_size",
                     "the feature spans " + formatNumber(cols) + " voxel columns; use a larger voxel size");
  for (int a = 0; a < 3; ++a)
    occ->scans[static_cast<std::size_t>(a)] = scanAxis(mesh, *occ, a);
  prepareRays(std::move(mesh), *occ);
  occ->blocks = blocksOf(*occ, maxBlocks);
  return occ;
}

namespace {
std::ptrdiff_t bucketOf(const ColumnBuckets& b, int i, int j) {
  i -= b.i0;
  j -= b.j0;
  if (i < 0 || j < 0 || i >= b.ni || j >= b.nj)
    return -1;
  return static_cast<std::ptrdiff_t>(i) * b.nj + j;
}
} // namespace

void castZ(const Occupancy& occ, double x, double y, std::vector<Crossing>& out, int perturbation) {
  out.clear();
  const ColumnBuckets& b = occ.buckets;
  const int i = static_cast<int>(std::floor(x / occ.h)) - b.i0, j = static_cast<int>(std::floor(y / occ.h)) - b.j0;
  if (i < 0 || j < 0 || i >= b.ni || j >= b.nj)
    return;
  const std::size_t c =
      static_cast<std::size_t>(i / b.kx) * static_cast<std::size_t>(b.bnj) + static_cast<std::size_t>(j / b.ky);
  const auto test = [&](std::size_t tri) { // vertical triangles are not bucketed
    const ProjectedTriangle& pt = occ.projected[tri];
    if (x < pt.lo[0] || x > pt.hi[0] || y < pt.lo[1] || y > pt.hi[1])
      return;
    const Projected p = fromStored(pt);
    double t = 0;
    if (!p.valid || !crosses(p, {x, y}, t, perturbation))
      return;
    Crossing cr;
    cr.t = t;
    cr.face = occ.mesh.faceIds[tri];
    cr.dir = p.area > 0 ? -1 : 1;
    out.push_back(cr);
  };
  if (b.wide)
    for (std::uint32_t k = b.start[c]; k < b.start[c + 1]; ++k)
      test(b.items32[k]);
  else
    for (std::uint32_t k = b.start[c]; k < b.start[c + 1]; ++k)
      test(b.items16[k]);
  std::sort(out.begin(), out.end(),
            [](const Crossing& a, const Crossing& b2) { return a.t != b2.t ? a.t < b2.t : a.dir < b2.dir; });
}

void foldsAt(const Occupancy& occ, int i, int j, std::vector<Segment2>& out) {
  const std::ptrdiff_t c = bucketOf(occ.buckets, i, j);
  if (c < 0)
    return;
  const auto& b = occ.buckets;
  for (std::uint32_t k = b.foldStart[static_cast<std::size_t>(c)]; k < b.foldStart[static_cast<std::size_t>(c) + 1];
       ++k)
    out.push_back(occ.folds[b.foldItems[k]]);
}

bool bucketHas(const Occupancy& occ, int i, int j, bool* folds) {
  const std::ptrdiff_t c = bucketOf(occ.buckets, i, j);
  const auto& b = occ.buckets;
  const auto u = static_cast<std::size_t>(c);
  const bool f = c >= 0 && b.foldStart[u + 1] > b.foldStart[u];
  if (folds)
    *folds = f;
  return f || (c >= 0 && b.covered[u]);
}

bool segmentMeetsBox(const Segment2& s, double x0, double y0, double x1, double y1) {
  // Liang–Barsky: clip the parameter range [0, 1] by the four slabs.
  double lo = 0, hi = 1;
  const double d[2] = {s.x1 - s.x0, s.y1 - s.y0};
  const double p0[2] = {s.x0, s.y0}, blo[2] = {x0, y0}, bhi[2] = {x1, y1};
  for (int a = 0; a < 2; ++a) {
    if (d[a] == 0) {
      if (p0[a] < blo[a] || p0[a] > bhi[a])
        return false;
      continue;
    }
    double t0 = (blo[a] - p0[a]) / d[a], t1 = (bhi[a] - p0[a]) / d[a];
    if (t0 > t1)
      std::swap(t0, t1);
    lo = std::max(lo, t0);
    hi = std::min(hi, t1);
    if (lo > hi)
      return false;
  }
  return true;
}

int faceBetween(const Occupancy& occ, const int ijk[3], int axis) {
  const AxisScan& s = occ.scans[static_cast<std::size_t>(axis)];
  const auto [b, e] = s.column(ijk[(axis + 1) % 3], ijk[(axis + 2) % 3]);
  if (b == e)
    return -1;
  const double lo = (ijk[axis] + 0.5) * occ.h, hi = lo + occ.h, mid = lo + 0.5 * occ.h;
  const Crossing* c = std::lower_bound(b, e, lo, [](const Crossing& x, double v) { return x.t < v; });
  int best = -1;
  double dist = 0;
  for (; c != e && c->t <= hi; ++c)
    if (best < 0 || std::abs(c->t - mid) < dist) {
      best = c->face;
      dist = std::abs(c->t - mid);
    }
  return best;
}

} // namespace semform::implicit
