// The volume mesh (semform mesh, issue 27): CGAL's Mesh_3 on a labelled
// domain whose oracle is the features' certified tessellations.
//
// Why CGAL's Mesh_3 and not Gmsh: the cells are the model's truth, and
// Mesh_3 meshes a domain given as a labelling function — the label of a
// point is the cell whose owner list is the set of features containing it —
// so every cell face (a hole's wall inside the block, the interface between
// a boss and its parent) comes out of one oracle, located on the features'
// own surfaces, with no boolean of NURBS solids first (Gmsh would need the
// part as OCC solids, and its booleans on semform's B-spline faces are
// the very weakness issue 27 reports). Feature edges are Mesh_3's protected
// polylines; its refinement is sequential and seeded, so the mesh does not
// depend on the thread count (the parallel mesher's does).

#include "semform/cells/volume_mesh.h"

#include "occupancy.h"
#include "semform/nurbs/brep.h"
#include "semform/nurbs/error.h"
#include "semform/nurbs/tessellation.h"
#include "union_find.h"

// GCC 12 at -O1 (the sanitizer build) reports CGAL's boost::optional<int>
// in Labeled_mesh_domain_3 as maybe uninitialized: a known false positive of
// boost::optional (GCC bug 80635).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Cartesian_converter.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Labeled_mesh_domain_3.h>
#include <CGAL/Mesh_complex_3_in_triangulation_3.h>
#include <CGAL/Mesh_criteria_3.h>
#include <CGAL/Mesh_domain_with_polyline_features_3.h>
#include <CGAL/Mesh_triangulation_3.h>
#include <CGAL/box_intersection_d.h>
#include <CGAL/intersections.h>
#include <CGAL/make_mesh_3.h>
#pragma GCC diagnostic pop
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <set>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <unordered_map>

namespace semform::cells {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using KE = CGAL::Exact_predicates_exact_constructions_kernel;
using LabelDomain = CGAL::Labeled_mesh_domain_3<K>;
using Domain = CGAL::Mesh_domain_with_polyline_features_3<LabelDomain>;
using Tr = CGAL::Mesh_triangulation_3<Domain, CGAL::Default, CGAL::Sequential_tag>::type;
using C3t3 = CGAL::Mesh_complex_3_in_triangulation_3<Tr, Domain::Corner_index, Domain::Curve_index>;
using Criteria = CGAL::Mesh_criteria_3<Tr>;
using Point = K::Point_3;

using implicit::Crossing;
using implicit::Occupancy;
using nurbs::Box3;

Point toPoint(const Vec3& v) {
  return {v.x(), v.y(), v.z()};
}
Vec3 toVec(const Point& p) {
  return {p.x(), p.y(), p.z()};
}
const CGAL::Cartesian_converter<K, KE> toExact;
const CGAL::Cartesian_converter<KE, K> fromExact;

/// A feature's occupancy mesh for nearest-face questions.
struct FaceTree {
  using Triangles = std::vector<K::Triangle_3>;
  using Primitive = CGAL::AABB_triangle_primitive<K, Triangles::const_iterator>;
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;
  Triangles triangles;
  std::vector<int> faces; ///< per triangle
  std::unique_ptr<Tree> tree;
  explicit FaceTree(const nurbs::TriangleMesh& m) {
    for (std::size_t t = 0; t < m.triangles.size(); ++t) {
      const auto& tri = m.triangles[t];
      const K::Triangle_3 kt(toPoint(m.vertices[static_cast<std::size_t>(tri[0])]),
                             toPoint(m.vertices[static_cast<std::size_t>(tri[1])]),
                             toPoint(m.vertices[static_cast<std::size_t>(tri[2])]));
      if (kt.is_degenerate())
        continue;
      triangles.push_back(kt);
      faces.push_back(m.faceIds[t]);
    }
    tree = std::make_unique<Tree>(triangles.cbegin(), triangles.cend());
    // Built here, not on the first query: queries run in parallel.
    tree->build();
    tree->accelerate_distance_queries();
    if (!triangles.empty())
      tree->closest_point(triangles.front()[0]);
  }
  /// The closest point of the mesh, its face and the triangle's unit normal.
  struct Nearest {
    double distance = std::numeric_limits<double>::infinity();
    int face = -1;
    Vec3 normal = Vec3::Zero();
  };
  Nearest nearest(const Vec3& p) const {
    Nearest out;
    if (triangles.empty())
      return out;
    const auto [q, it] = tree->closest_point_and_primitive(toPoint(p));
    const std::size_t i = static_cast<std::size_t>(it - triangles.cbegin());
    out.distance = std::sqrt(CGAL::to_double(CGAL::squared_distance(toPoint(p), q)));
    out.face = faces[i];
    const K::Vector_3 n = CGAL::normal(triangles[i][0], triangles[i][1], triangles[i][2]);
    out.normal = toVec(CGAL::ORIGIN + n).normalized();
    return out;
  }
};

/// The domain's oracle: which material cell a point lies in (0: none).
class Labeller {
public:
  Labeller(const std::vector<FeatureInput>& features, const CellularModel& model, const Box3& box, double bin)
      : features_(features), model_(model), box_(box), bin_(bin) {
    for (const auto& f : features)
      occ_.push_back(f.levelSet.occupancy().get());
    for (int a = 0; a < 3; ++a)
      n_[a] = std::max(1, static_cast<int>(std::ceil((box.hi[a] - box.lo[a]) / bin)));
    bins_.resize(static_cast<std::size_t>(n_[0]) * n_[1] * n_[2]);
    for (std::size_t f = 0; f < occ_.size(); ++f) {
      const Box3& b = occ_[f]->bounds;
      int lo[3], hi[3];
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::clamp(static_cast<int>(std::floor((b.lo[a] - box.lo[a]) / bin)), 0, n_[a] - 1);
        hi[a] = std::clamp(static_cast<int>(std::floor((b.hi[a] - box.lo[a]) / bin)), 0, n_[a] - 1);
      }
      for (int i = lo[0]; i <= hi[0]; ++i)
        for (int j = lo[1]; j <= hi[1]; ++j)
          for (int k = lo[2]; k <= hi[2]; ++k)
            bins_[index(i, j, k)].push_back(static_cast<int>(f));
    }
    const auto& lists = model.ownerLists();
    for (std::size_t l = 0; l < lists.size(); ++l)
      listId_.emplace(lists[l], static_cast<int>(l));
    cellsOfList_.resize(lists.size());
    for (const Cell& c : model.cells()) {
      const auto it = listId_.find(c.owners);
      if (it != listId_.end())
        cellsOfList_[static_cast<std::size_t>(it->second)].push_back(c.id);
    }
  }

  /// The features whose tessellation contains p, in precedence order.
  void owners(const Vec3& p, std::vector<int>& out) const {
    out.clear();
    const std::vector<int>* candidates = binAt(p);
    if (!candidates)
      return;
    for (const int f : *candidates)
      if (inside(static_cast<std::size_t>(f), p))
        out.push_back(f);
  }

  /// The cell with owner list `owners` at p, or -1 (no such cell: a sliver
  /// thinner than the voxels, which the cellular model does not have).
  int cellOf(const std::vector<int>& owners, const Vec3& p) const {
    const auto it = listId_.find(owners);
    if (it == listId_.end())
      return -1;
    const auto& cells = cellsOfList_[static_cast<std::size_t>(it->second)];
    if (cells.empty())
      return -1;
    if (cells.size() == 1)
      return cells[0];
    // Several cells share the list (pieces apart): the voxels' cell here, or
    // within a voxel.
    const double h = model_.voxelSize();
    const auto listed = [&](int c) { return c >= 0 && std::find(cells.begin(), cells.end(), c) != cells.end(); };
    if (const int c = model_.cellAt(p); listed(c))
      return c;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz)
          if (const int c = model_.cellAt(p + h * Vec3(dx, dy, dz)); listed(c))
            return c;
    return cells[0];
  }

  /// Mesh_3's subdomain index: the material cell's id + 1, or 0.
  int label(const Vec3& p) const {
    thread_local std::vector<int> scratch;
    owners(p, scratch);
    if (scratch.empty() || !features_[static_cast<std::size_t>(scratch.back())].additive)
      return 0; // no owner, or the highest-precedence owner removes material
    const int c = cellOf(scratch, p);
    return c < 0 ? 0 : c + 1;
  }

  const Occupancy& occupancy(std::size_t f) const { return *occ_[f]; }
  const std::vector<int>* binAt(const Vec3& p) const {
    int ijk[3];
    for (int a = 0; a < 3; ++a) {
      const double t = std::floor((p[a] - box_.lo[a]) / bin_);
      if (!(t >= 0 && t < n_[a]))
        return nullptr;
      ijk[a] = static_cast<int>(t);
    }
    return &bins_[index(ijk[0], ijk[1], ijk[2])];
  }

private:
  std::size_t index(int i, int j, int k) const {
    return (static_cast<std::size_t>(i) * static_cast<std::size_t>(n_[1]) + static_cast<std::size_t>(j)) *
               static_cast<std::size_t>(n_[2]) +
           static_cast<std::size_t>(k);
  }
  /// The z ray's winding number below p (the scan conversion's tie rule).
  bool inside(std::size_t f, const Vec3& p) const {
    const Occupancy& o = *occ_[f];
    if (!o.bounds.contains(p))
      return false;
    thread_local std::vector<Crossing> crossings;
    implicit::castZ(o, p.x(), p.y(), crossings);
    int winding = 0;
    for (const Crossing& c : crossings) {
      if (!(c.t < p.z()))
        break;
      winding += c.dir;
    }
    return winding > 0;
  }

  const std::vector<FeatureInput>& features_;
  const CellularModel& model_;
  Box3 box_;
  double bin_ = 1;
  int n_[3] = {1, 1, 1};
  std::vector<const Occupancy*> occ_;
  std::vector<std::vector<int>> bins_;
  std::map<std::vector<int>, int> listId_;
  std::vector<std::vector<int>> cellsOfList_;
};

using Polyline = std::vector<Vec3>;

/// The point of a face side at its natural parameter t ∈ [0, 1] (u along
/// VMin and VMax, v along UMin and UMax), and the surface parameters there.
Vec3 sidePoint(const nurbs::BrepFace& f, nurbs::Side side, double t, double& u, double& v) {
  const auto& s = f.surface;
  const double us = s.uStart(), ue = s.uEnd(), vs = s.vStart(), ve = s.vEnd();
  switch (side) {
  case nurbs::Side::VMin: u = us + t * (ue - us), v = vs; break;
  case nurbs::Side::VMax: u = us + t * (ue - us), v = ve; break;
  case nurbs::Side::UMin: u = us, v = vs + t * (ve - vs); break;
  case nurbs::Side::UMax: u = ue, v = vs + t * (ve - vs); break;
  }
  return s.point(u, v);
}

/// The face's outward normal at a side point, taken a little inside the
/// face (a side can be where the parameterisation degenerates).
Vec3 normalNear(const nurbs::BrepFace& f, nurbs::Side side, double u, double v) {
  const auto& s = f.surface;
  const double du = 1e-6 * (s.uEnd() - s.uStart()), dv = 1e-6 * (s.vEnd() - s.vStart());
  if (side == nurbs::Side::VMin)
    v += dv;
  if (side == nurbs::Side::VMax)
    v -= dv;
  if (side == nurbs::Side::UMin)
    u += du;
  if (side == nurbs::Side::UMax)
    u -= du;
  return f.outwardNormal(u, v);
}

/// Where the oracle shows a cell face: around q, in the plane across the
/// direction `along`, the labels at distance r differ.
bool onCellFace(const Labeller& l, const Vec3& q, const Vec3& along, double r) {
  Vec3 a = along.unitOrthogonal(), b = along.normalized().cross(a);
  int first = -1;
  for (int k = 0; k < 8; ++k) {
    const double t = k * std::numbers::pi / 4;
    const int lab = l.label(q + r * (std::cos(t) * a + std::sin(t) * b));
    if (first < 0)
      first = lab;
    else if (lab != first)
      return true;
  }
  return false;
}

/// The runs of `points` where `keep` holds, as polylines of two points or more.
void keepRuns(const Polyline& points, const std::vector<bool>& keep, std::vector<Polyline>& out) {
  Polyline run;
  for (std::size_t i = 0; i <= points.size(); ++i) {
    if (i < points.size() && keep[i]) {
      run.push_back(points[i]);
      continue;
    }
    if (run.size() >= 2)
      out.push_back(run);
    run.clear();
  }
}

/// Keeps the points of a polyline that lie on a cell face of the oracle.
void clipToCellFaces(const Labeller& l, const Polyline& pl, double r, std::vector<Polyline>& out) {
  std::vector<bool> keep(pl.size());
  for (std::size_t i = 0; i < pl.size(); ++i) {
    const Vec3 along = pl[std::min(i + 1, pl.size() - 1)] - pl[i > 0 ? i - 1 : 0];
    keep[i] = along.norm() > 0 && onCellFace(l, pl[i], along, r);
  }
  // One sample more at each end of a run: an end on a face's plane (a
  // corner) has its probes on that plane, where they can all tie.
  std::vector<bool> grown = keep;
  for (std::size_t i = 0; i < pl.size(); ++i)
    if (keep[i]) {
      if (i > 0)
        grown[i - 1] = true;
      if (i + 1 < pl.size())
        grown[i + 1] = true;
    }
  keepRuns(pl, grown, out);
}

/// n + 1 uniform parameters over [0, 1] and the knots of `kv` mapped there
/// (a curve's corners are at its knots), sorted.
std::vector<double> samplesWithKnots(int n, const nurbs::KnotVector& kv) {
  std::vector<double> ts;
  for (int k = 0; k <= n; ++k)
    ts.push_back(static_cast<double>(k) / n);
  const double a = kv.domainStart(), b = kv.domainEnd();
  for (const double k : kv.distinctInDomain())
    ts.push_back(std::clamp((k - a) / (b - a), 0.0, 1.0));
  std::sort(ts.begin(), ts.end());
  ts.erase(std::unique(ts.begin(), ts.end(), [n](double x, double y) { return y - x < 1e-3 / n; }), ts.end());
  ts.back() = 1;
  return ts;
}

/// Each feature's sharp edges (where two of its faces meet at more than
/// 30°), sampled on the exact B-rep every `step` at most.
std::vector<Polyline> sharpEdges(const nurbs::Brep& brep, double step) {
  std::vector<Polyline> out;
  const double cosSharp = std::cos(30 * std::numbers::pi / 180);
  for (const auto& e : brep.edges()) {
    const auto& f0 = brep.faces()[static_cast<std::size_t>(e.face0)];
    const auto& f1 = brep.faces()[static_cast<std::size_t>(e.face1)];
    double u = 0, v = 0;
    double length = 0;
    Vec3 prev = sidePoint(f0, e.side0, 0, u, v);
    for (int k = 1; k <= 64; ++k) {
      const Vec3 q = sidePoint(f0, e.side0, k / 64.0, u, v);
      length += (q - prev).norm();
      prev = q;
    }
    if (!(length > 1e-9 * (1 + step)))
      continue; // a collapsed side (a pole, a fan centre)
    const int n = std::clamp(static_cast<int>(std::ceil(length / step)), 16, 100000);
    Polyline points;
    std::vector<bool> sharp;
    const bool alongU0 = e.side0 == nurbs::Side::VMin || e.side0 == nurbs::Side::VMax;
    for (const double t : samplesWithKnots(n, alongU0 ? f0.surface.knotsU() : f0.surface.knotsV())) {
      double u1 = 0, v1 = 0;
      points.push_back(sidePoint(f0, e.side0, t, u, v));
      sidePoint(f1, e.side1, e.sameDirection ? t : 1 - t, u1, v1);
      const Vec3 n0 = normalNear(f0, e.side0, u, v), n1 = normalNear(f1, e.side1, u1, v1);
      const double c = n0.normalized().dot(n1.normalized());
      sharp.push_back(std::isfinite(c) && c < cosSharp);
    }
    keepRuns(points, sharp, out);
  }
  // Creases inside a face: interior knots of full multiplicity where the
  // normal turns (the vertical edges of a block whose side is one face).
  for (const auto& f : brep.faces()) {
    const auto& sf = f.surface;
    for (const bool alongU : {true, false}) {
      const auto& kv = alongU ? sf.knotsU() : sf.knotsV();
      const double lo = alongU ? sf.vStart() : sf.uStart(), hi = alongU ? sf.vEnd() : sf.uEnd();
      const double delta = 1e-6 * (kv.domainEnd() - kv.domainStart());
      for (const double k : kv.distinctInDomain()) {
        if (k <= kv.domainStart() || k >= kv.domainEnd() || kv.multiplicity(k) < kv.degree())
          continue;
        const auto at = [&](double a, double t) { return alongU ? sf.point(a, t) : sf.point(t, a); };
        const auto normal = [&](double a, double t) { return alongU ? f.outwardNormal(a, t) : f.outwardNormal(t, a); };
        double length = 0;
        for (int j = 1; j <= 64; ++j)
          length += (at(k, lo + (hi - lo) * j / 64.0) - at(k, lo + (hi - lo) * (j - 1) / 64.0)).norm();
        if (!(length > 1e-9 * (1 + step)))
          continue;
        const int n = std::clamp(static_cast<int>(std::ceil(length / step)), 16, 100000);
        Polyline points;
        std::vector<bool> sharp;
        for (const double tj : samplesWithKnots(n, alongU ? sf.knotsV() : sf.knotsU())) {
          const double t = lo + (hi - lo) * tj;
          points.push_back(at(k, t));
          const double c = normal(k - delta, t).normalized().dot(normal(k + delta, t).normalized());
          sharp.push_back(std::isfinite(c) && c < cosSharp);
        }
        keepRuns(points, sharp, out);
      }
    }
  }
  return out;
}

/// Where two features' tessellations cross (not where they lie flat on each
/// other): segments of triangle–triangle intersections.
std::vector<std::array<Vec3, 2>> crossingSegments(const nurbs::TriangleMesh& a, const nurbs::TriangleMesh& b) {
  using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, std::uint32_t>;
  const auto boxes = [](const nurbs::TriangleMesh& m, const nurbs::Box3& clip) {
    std::vector<Box> out;
    for (std::size_t t = 0; t < m.triangles.size(); ++t) {
      Box3 bb;
      for (const int v : m.triangles[t])
        bb.extend(m.vertices[static_cast<std::size_t>(v)]);
      if (!bb.lo.allFinite() || !bb.hi.allFinite() || !bb.meets(clip))
        continue;
      double lo[3] = {bb.lo.x(), bb.lo.y(), bb.lo.z()}, hi[3] = {bb.hi.x(), bb.hi.y(), bb.hi.z()};
      out.emplace_back(lo, hi, static_cast<std::uint32_t>(t));
    }
    return out;
  };
  Box3 ba, bbx;
  for (const Vec3& v : a.vertices)
    ba.extend(v);
  for (const Vec3& v : b.vertices)
    bbx.extend(v);
  std::vector<Box> xa = boxes(a, bbx), xb = boxes(b, ba);
  std::vector<std::uint64_t> pairs;
  CGAL::box_intersection_d(
      xa.begin(), xa.end(), xb.begin(), xb.end(),
      [&](const Box& x, const Box& y) { pairs.push_back(static_cast<std::uint64_t>(x.info()) << 32 | y.info()); },
      std::ptrdiff_t{200});
  std::sort(pairs.begin(), pairs.end());
  const auto tri = [](const nurbs::TriangleMesh& m, std::uint32_t t) {
    const auto& i = m.triangles[t];
    return K::Triangle_3(toPoint(m.vertices[static_cast<std::size_t>(i[0])]),
                         toPoint(m.vertices[static_cast<std::size_t>(i[1])]),
                         toPoint(m.vertices[static_cast<std::size_t>(i[2])]));
  };
  const double cosFlat = std::cos(20 * std::numbers::pi / 180);
  std::vector<std::array<Vec3, 2>> out;
  for (const std::uint64_t pr : pairs) {
    const K::Triangle_3 ta = tri(a, static_cast<std::uint32_t>(pr >> 32)), tb = tri(b, static_cast<std::uint32_t>(pr));
    if (ta.is_degenerate() || tb.is_degenerate())
      continue;
    const Vec3 na = toVec(CGAL::ORIGIN + CGAL::normal(ta[0], ta[1], ta[2])).normalized();
    const Vec3 nb = toVec(CGAL::ORIGIN + CGAL::normal(tb[0], tb[1], tb[2])).normalized();
    if (std::abs(na.dot(nb)) > cosFlat)
      continue; // nearly flat on each other: a contact, not a crease
    // Exact constructions: the inexact kernel's intersection of two
    // nearly touching triangles made points that were not numbers.
    const auto x = CGAL::intersection(toExact(ta), toExact(tb));
    if (!x)
      continue;
    if (const auto* seg = boost::get<KE::Segment_3>(&*x))
      out.push_back({toVec(fromExact(seg->source())), toVec(fromExact(seg->target()))});
  }
  return out;
}

/// The cell of a uniform grid of spacing `cell` holding p (the spatial
/// hashes of the curve passes below).
using GridCell = std::array<long long, 3>;
GridCell gridCell(const Vec3& p, double cell) {
  return {static_cast<long long>(std::floor(p.x() / cell)), static_cast<long long>(std::floor(p.y() / cell)),
          static_cast<long long>(std::floor(p.z() / cell))};
}

/// Chains segments into polylines through shared end points (equal within
/// `tol`).
std::vector<Polyline> chain(const std::vector<std::array<Vec3, 2>>& segments, double tol) {
  // End points merged on a grid of cell `tol` (neighbours checked).
  std::map<GridCell, std::vector<int>> grid;
  std::vector<Vec3> nodes;
  const auto key = [&](const Vec3& p) { return gridCell(p, tol); };
  const auto node = [&](const Vec3& p) {
    const auto k = key(p);
    for (long long dx = -1; dx <= 1; ++dx)
      for (long long dy = -1; dy <= 1; ++dy)
        for (long long dz = -1; dz <= 1; ++dz) {
          const auto it = grid.find({k[0] + dx, k[1] + dy, k[2] + dz});
          if (it != grid.end())
            for (const int n : it->second)
              if ((nodes[static_cast<std::size_t>(n)] - p).norm() <= tol)
                return n;
        }
    nodes.push_back(p);
    grid[k].push_back(static_cast<int>(nodes.size() - 1));
    return static_cast<int>(nodes.size() - 1);
  };
  std::vector<std::array<int, 2>> edges;
  std::set<std::array<int, 2>> seen;
  for (const auto& s : segments) {
    int a = node(s[0]), b = node(s[1]);
    if (a == b)
      continue;
    if (a > b)
      std::swap(a, b);
    if (seen.insert({a, b}).second)
      edges.push_back({a, b});
  }
  std::vector<std::vector<int>> incident(nodes.size());
  for (std::size_t e = 0; e < edges.size(); ++e)
    for (const int n : edges[e])
      incident[static_cast<std::size_t>(n)].push_back(static_cast<int>(e));
  std::vector<bool> used(edges.size());
  std::vector<Polyline> out;
  // Walks from an end (a node not of degree 2) first, then around loops.
  for (const bool loops : {false, true})
    for (std::size_t start = 0; start < nodes.size(); ++start) {
      if (!loops && incident[start].size() == 2)
        continue;
      for (const int e0 : incident[start]) {
        if (used[static_cast<std::size_t>(e0)])
          continue;
        Polyline pl{nodes[start]};
        int at = static_cast<int>(start), e = e0;
        while (e >= 0 && !used[static_cast<std::size_t>(e)]) {
          used[static_cast<std::size_t>(e)] = true;
          const auto& ed = edges[static_cast<std::size_t>(e)];
          at = ed[0] == at ? ed[1] : ed[0];
          pl.push_back(nodes[static_cast<std::size_t>(at)]);
          e = -1;
          if (incident[static_cast<std::size_t>(at)].size() == 2)
            for (const int next : incident[static_cast<std::size_t>(at)])
              if (!used[static_cast<std::size_t>(next)])
                e = next;
        }
        out.push_back(pl);
      }
    }
  return out;
}

double pointToSegment(const Vec3& q, const Vec3& a, const Vec3& b) {
  return nurbs::closestPointsOnSegments(q, q, a, b).distance();
}

/// Mesh_3 protects polylines that meet only at their end points: each
/// polyline is cut where another comes within `tol` of it (a rod's crease
/// with the block crossing the block's edge), the cut points and the end
/// points within `tol` of each other merged into one corner, and pieces
/// shorter than `tol` dropped.
std::vector<Polyline> splitAtMeetings(std::vector<Polyline> lines, double tol, double cellSize) {
  struct Mark {
    std::size_t line, seg;
    double s;
    int corner;
  };
  struct Seg {
    std::size_t line, seg;
  };
  std::vector<Seg> segs;
  std::map<GridCell, std::vector<std::size_t>> grid;
  const double cell = std::max(tol, cellSize);
  const auto key = [&](const Vec3& p) { return gridCell(p, cell); };
  for (std::size_t l = 0; l < lines.size(); ++l)
    for (std::size_t i = 0; i + 1 < lines[l].size(); ++i) {
      Box3 b;
      b.extend(lines[l][i]);
      b.extend(lines[l][i + 1]);
      const auto lo = key(b.lo - Vec3::Constant(tol)), hi = key(b.hi + Vec3::Constant(tol));
      for (long long x = lo[0]; x <= hi[0]; ++x)
        for (long long y = lo[1]; y <= hi[1]; ++y)
          for (long long z = lo[2]; z <= hi[2]; ++z)
            grid[{x, y, z}].push_back(segs.size());
      segs.push_back({l, i});
    }
  std::vector<Mark> marks;
  std::vector<Vec3> points; // per mark: where it is
  std::set<std::pair<std::size_t, std::size_t>> tested;
  for (const auto& [k, ids] : grid)
    for (std::size_t x = 0; x < ids.size(); ++x)
      for (std::size_t y = x + 1; y < ids.size(); ++y) {
        const Seg &A = segs[ids[x]], &B = segs[ids[y]];
        if (A.line == B.line && (A.seg + 1 >= B.seg && B.seg + 1 >= A.seg))
          continue; // neighbours along one line
        if (!tested.insert({ids[x], ids[y]}).second)
          continue;
        const auto c = nurbs::closestPointsOnSegments(lines[A.line][A.seg], lines[A.line][A.seg + 1],
                                                      lines[B.line][B.seg], lines[B.line][B.seg + 1]);
        if (c.distance() > tol)
          continue;
        const Vec3 at = 0.5 * (c.onFirst + c.onSecond);
        marks.push_back({A.line, A.seg, c.s, -1});
        points.push_back(at);
        marks.push_back({B.line, B.seg, c.t, -1});
        points.push_back(at);
      }
  // Ends are corners too.
  for (std::size_t l = 0; l < lines.size(); ++l)
    if (lines[l].size() >= 2 && (lines[l].front() - lines[l].back()).norm() > 0) {
      marks.push_back({l, 0, 0, -1});
      points.push_back(lines[l].front());
      marks.push_back({l, lines[l].size() - 2, 1, -1});
      points.push_back(lines[l].back());
    }
  // Marks within tol of each other: one corner, at their mean.
  UnionFind uf(marks.size()); // marks are far fewer than 2^32
  {
    std::map<GridCell, std::vector<std::size_t>> at;
    for (std::size_t m = 0; m < marks.size(); ++m)
      at[key(points[m])].push_back(m);
    for (std::size_t m = 0; m < marks.size(); ++m) {
      const auto k = key(points[m]);
      for (long long dx = -1; dx <= 1; ++dx)
        for (long long dy = -1; dy <= 1; ++dy)
          for (long long dz = -1; dz <= 1; ++dz) {
            const auto it = at.find({k[0] + dx, k[1] + dy, k[2] + dz});
            if (it != at.end())
              for (const std::size_t o : it->second)
                if (o > m && (points[o] - points[m]).norm() <= tol)
                  uf.unite(static_cast<std::uint32_t>(m), static_cast<std::uint32_t>(o));
          }
    }
  }
  std::map<std::size_t, std::pair<Vec3, int>> sum;
  for (std::size_t m = 0; m < marks.size(); ++m) {
    auto& [p, n] = sum.try_emplace(uf.find(static_cast<std::uint32_t>(m)), Vec3::Zero(), 0).first->second;
    p += points[m];
    ++n;
  }
  std::vector<Vec3> corners;
  std::map<std::size_t, int> cornerOf;
  for (const auto& [root, pn] : sum) {
    cornerOf[root] = static_cast<int>(corners.size());
    corners.push_back(pn.first / pn.second);
  }
  for (std::size_t m = 0; m < marks.size(); ++m)
    marks[m].corner = cornerOf[uf.find(static_cast<std::uint32_t>(m))];
  // Cut each line at its marks, walking its points and marks in order.
  std::vector<std::vector<const Mark*>> byLine(lines.size());
  for (const Mark& m : marks)
    byLine[m.line].push_back(&m);
  std::vector<Polyline> out;
  for (std::size_t l = 0; l < lines.size(); ++l) {
    const Polyline& pl = lines[l];
    // Events: (position along the line, mark index or -1 - point index).
    std::vector<std::pair<double, long>> events;
    for (std::size_t i = 0; i < pl.size(); ++i)
      events.push_back({static_cast<double>(i), -1 - static_cast<long>(i)});
    for (const Mark* m : byLine[l])
      events.push_back({static_cast<double>(m->seg) + m->s, static_cast<long>(m->corner)});
    std::sort(events.begin(), events.end(), [](const auto& a, const auto& b) {
      return a.first != b.first ? a.first < b.first : a.second > b.second; // marks first at a tie
    });
    Polyline piece;
    int last = -1;
    const auto flush = [&] {
      double len = 0;
      for (std::size_t i = 0; i + 1 < piece.size(); ++i)
        len += (piece[i + 1] - piece[i]).norm();
      if (piece.size() >= 2 && len > tol)
        out.push_back(piece);
    };
    for (const auto& [pos, what] : events) {
      if (what >= 0) {
        const int c = static_cast<int>(what);
        if (c == last)
          continue;
        const Vec3& q = corners[static_cast<std::size_t>(c)];
        while (!piece.empty() && (piece.back() - q).norm() <= tol)
          piece.pop_back();
        piece.push_back(q);
        flush();
        piece = {q};
        last = c;
      } else {
        const Vec3& q = pl[static_cast<std::size_t>(-1 - what)];
        if (last >= 0 && (q - corners[static_cast<std::size_t>(last)]).norm() <= tol)
          continue;
        piece.push_back(q);
        last = -1;
      }
    }
    flush();
  }
  return out;
}

/// The smallest circumradius of three points `scale` apart along the
/// polyline (infinity on a line): a crease chained from two tessellations'
/// crossings zigzags at the tessellations' error, which is not its curvature.
double smallestRadius(const Polyline& pl, double scale) {
  Polyline q{pl.front()};
  double since = 0;
  for (std::size_t i = 1; i < pl.size(); ++i) {
    since += (pl[i] - pl[i - 1]).norm();
    if (since >= scale || i + 1 == pl.size()) {
      q.push_back(pl[i]);
      since = 0;
    }
  }
  double r = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i + 1 < q.size(); ++i) {
    const Vec3 a = q[i - 1] - q[i], b = q[i + 1] - q[i];
    const double cross = a.cross(b).norm();
    if (cross > 0)
      r = std::min(r, a.norm() * b.norm() * (a - b).norm() / (2 * cross));
  }
  return r;
}

double polylineLength(const Polyline& pl) {
  double length = 0;
  for (std::size_t i = 0; i + 1 < pl.size(); ++i)
    length += (pl[i + 1] - pl[i]).norm();
  return length;
}

/// Mesh_3 (CGAL 5.5, which has no smallest protecting ball) refines the
/// balls of two protected curves until they part, so curves that pass
/// within a sliver of each other without meeting at a corner stall it:
/// pieces are kept longest first, and a later piece loses its points within
/// `guard` of a kept one (except near a corner they share), a piece that
/// runs between the same corners along a kept one is dropped, and runs
/// shorter than `shortest` are not kept.
std::vector<Polyline> keepApart(std::vector<Polyline> pieces, double guard, double shortest) {
  std::stable_sort(pieces.begin(), pieces.end(),
                   [](const Polyline& a, const Polyline& b) { return polylineLength(a) > polylineLength(b); });
  std::map<GridCell, std::vector<std::pair<std::size_t, std::size_t>>> grid; // kept segments
  const auto key = [&](const Vec3& p) { return gridCell(p, guard); };
  std::vector<Polyline> kept;
  const auto nearKept = [&](const Vec3& q, std::size_t line) {
    const Polyline& o = kept[line];
    for (std::size_t j = 0; j + 1 < o.size(); ++j) {
      if (pointToSegment(q, o[j], o[j + 1]) < guard)
        return true;
    }
    return false;
  };
  for (Polyline& pl : pieces) {
    // A piece between the same two corners as a kept one, and along it, is
    // that one again (a crease traced twice).
    bool again = false;
    for (std::size_t line = 0; line < kept.size() && !again; ++line) {
      const Polyline& o = kept[line];
      const bool same =
          (o.front() == pl.front() && o.back() == pl.back()) || (o.front() == pl.back() && o.back() == pl.front());
      again = same && nearKept(pl[pl.size() / 2], line) && nearKept(0.5 * (pl.front() + pl[1]), line);
    }
    if (again)
      continue;
    std::vector<bool> keep(pl.size(), true);
    for (std::size_t i = 0; i < pl.size(); ++i) {
      const auto k = key(pl[i]);
      for (long long dx = -1; dx <= 1 && keep[i]; ++dx)
        for (long long dy = -1; dy <= 1 && keep[i]; ++dy)
          for (long long dz = -1; dz <= 1 && keep[i]; ++dz) {
            const auto it = grid.find({k[0] + dx, k[1] + dy, k[2] + dz});
            if (it == grid.end())
              continue;
            for (const auto& [line, seg] : it->second) {
              const Polyline& o = kept[line];
              if (pointToSegment(pl[i], o[seg], o[seg + 1]) >= guard)
                continue;
              // Near a corner both pieces end at, the two may be close.
              bool atCorner = false;
              for (const Vec3& c : {o.front(), o.back()})
                if (((c - pl.front()).norm() == 0 || (c - pl.back()).norm() == 0) && (pl[i] - c).norm() < 2 * guard)
                  atCorner = true;
              if (!atCorner) {
                keep[i] = false;
                break;
              }
            }
          }
    }
    std::vector<Polyline> runs;
    keepRuns(pl, keep, runs);
    for (Polyline& r : runs) {
      if (polylineLength(r) < shortest)
        continue;
      const std::size_t line = kept.size();
      kept.push_back(std::move(r));
      const Polyline& q = kept.back();
      for (std::size_t j = 0; j + 1 < q.size(); ++j) {
        Box3 b;
        b.extend(q[j]);
        b.extend(q[j + 1]);
        const auto lo = key(b.lo), hi = key(b.hi);
        for (long long x = lo[0]; x <= hi[0]; ++x)
          for (long long y = lo[1]; y <= hi[1]; ++y)
            for (long long z = lo[2]; z <= hi[2]; ++z)
              grid[{x, y, z}].push_back({line, j});
      }
    }
  }
  return kept;
}

/// The polylines Mesh_3 protects: every feature's sharp edges and every
/// crease where two features' surfaces cross, where they lie on a cell face.
std::vector<Polyline> featureLines(const std::vector<FeatureInput>& features, const Labeller& labeller, double size,
                                   double tol) {
  std::vector<Polyline> raw;
  const double probe = std::max(4 * tol, size / 10);
  for (std::size_t f = 0; f < features.size(); ++f) {
    const auto& occ = labeller.occupancy(f);
    if (!occ.brep)
      continue;
    for (const Polyline& pl : sharpEdges(*occ.brep, size / 4))
      clipToCellFaces(labeller, pl, probe, raw);
  }
  const std::size_t own = raw.size();
  for (std::size_t a = 0; a < features.size(); ++a)
    for (std::size_t b = a + 1; b < features.size(); ++b) {
      const auto &oa = labeller.occupancy(a), &ob = labeller.occupancy(b);
      if (!oa.bounds.meets(ob.bounds, tol))
        continue;
      for (const Polyline& pl : chain(crossingSegments(oa.mesh, ob.mesh), tol))
        clipToCellFaces(labeller, pl, probe, raw);
    }
  // A crease that runs along a feature's own sharp edge (a hole's rim in the
  // face it opens in) is that edge: its points within tol of one are dropped.
  if (own < raw.size()) {
    std::vector<Polyline> owned(raw.begin(), raw.begin() + static_cast<std::ptrdiff_t>(own)), kept = owned;
    for (std::size_t l = own; l < raw.size(); ++l) {
      std::vector<bool> keep(raw[l].size(), true);
      for (std::size_t i = 0; i < raw[l].size(); ++i)
        for (const Polyline& o : owned) {
          for (std::size_t j = 0; j + 1 < o.size() && keep[i]; ++j) {
            if (pointToSegment(raw[l][i], o[j], o[j + 1]) <= 2 * tol)
              keep[i] = false;
          }
          if (!keep[i])
            break;
        }
      keepRuns(raw[l], keep, kept);
    }
    raw = std::move(kept);
  }
  // A piece past a corner (the sample each run was grown by) is kept only
  // where it lies on a cell face; a piece shorter than half the edge length
  // is not kept (the mesh cannot follow it).
  std::vector<Polyline> pieces;
  for (Polyline& pl : splitAtMeetings(std::move(raw), tol, size / 4)) {
    const double length = polylineLength(pl);
    if (length < size / 2)
      continue;
    double run = 0;
    std::size_t i = 0;
    for (; i + 1 < pl.size() && run + (pl[i + 1] - pl[i]).norm() < length / 2; ++i)
      run += (pl[i + 1] - pl[i]).norm();
    const Vec3 along = pl[i + 1] - pl[i];
    const Vec3 mid = pl[i] + (length / 2 - run) / along.norm() * along;
    if (onCellFace(labeller, mid, along, probe))
      pieces.push_back(std::move(pl));
  }
  return keepApart(std::move(pieces), size / 4, size);
}

/// The smallest radius of curvature of a B-rep's faces, sampled at 8 × 8
/// points per knot span (infinity for planar faces; radii below `floor` are
/// taken as degenerate points of a parameterisation, not as curvature).
double smallestCurvatureRadius(const nurbs::Brep& brep, double floor) {
  double r = std::numeric_limits<double>::infinity();
  for (const auto& f : brep.faces()) {
    const auto& sf = f.surface;
    const auto us = sf.knotsU().distinctInDomain(), vs = sf.knotsV().distinctInDomain();
    for (std::size_t i = 0; i + 1 < us.size(); ++i)
      for (std::size_t j = 0; j + 1 < vs.size(); ++j)
        for (int a = 0; a < 8; ++a)
          for (int b = 0; b < 8; ++b) {
            const double u = us[i] + (us[i + 1] - us[i]) * (a + 0.5) / 8,
                         v = vs[j] + (vs[j + 1] - vs[j]) * (b + 0.5) / 8;
            const auto c = sf.curvature(u, v);
            const double k = std::max(std::abs(c.k1), std::abs(c.k2));
            if (std::isfinite(k) && k > 0 && 1 / k >= floor)
              r = std::min(r, 1 / k);
          }
  }
  return r;
}

/// Of the facet distance: a cylinder of radius r loses up to about 4d / (3r)
/// of its volume to inscribed facets a distance d deep (measured: 70 % of
/// that on rods, all of it on a Steinmetz solid), so d = r / 200 keeps
/// curved cells within 1 % (0.67 % at most).
constexpr double kDistancePerRadius = 0.005;

} // namespace

void validateMeshOptions(const VolumeMeshOptions& o) {
  if (!(std::isfinite(o.size) && o.size >= 0))
    throw InputError("size", "must be a positive length in model units (0: twice the voxel size)");
  if (!(std::isfinite(o.minAngle) && o.minAngle > 0 && o.minAngle <= 30))
    throw InputError("min_angle", "must lie in (0, 30] degrees (CGAL's surface mesher ends only up to 30)");
  if (!(std::isfinite(o.distance) && o.distance >= 0))
    throw InputError("distance", "must be a positive length in model units (0: from the features' curvature)");
}

VolumeMesh meshCells(const std::vector<FeatureInput>& features, const CellularModel& model,
                     const VolumeMeshOptions& options) {
  validateMeshOptions(options);
  const double h = model.voxelSize();
  VolumeMesh out;
  out.size = options.size > 0 ? options.size : 2 * h;
  out.distance = options.distance > 0 ? options.distance : out.size; // lowered below to the smallest asked
  Box3 material;
  for (const Cell& c : model.cells())
    if (c.material) {
      material.extend(c.bounds.lo);
      material.extend(c.bounds.hi);
    }
  if (material.empty())
    throw InputError("features", "the model has no material to mesh");
  for (const auto& f : features)
    out.surfaceError = std::max(out.surfaceError, f.levelSet.occupancy()->mesh.errorBound);
  Box3 box = material;
  box.lo -= Vec3::Constant(2 * h);
  box.hi += Vec3::Constant(2 * h);
  const Labeller labeller(features, model, box, std::max(4 * h, out.size));

  CGAL::Random rng(0);
  const double diagonal = (box.hi - box.lo).norm();
  // Bisection of the cell faces down to a hundredth of the tessellation's
  // own error (relative to the box, as Mesh_3 takes it).
  const double locate = std::max(1e-12, std::min(out.surfaceError, h / 1000) / 100 / diagonal);
  namespace p = CGAL::parameters;
  Domain domain(p::function =
                    std::function<int(const Point&)>([&](const Point& q) { return labeller.label(toVec(q)); }),
                p::bounding_object = K::Iso_cuboid_3(toPoint(box.lo), toPoint(box.hi)),
                p::relative_error_bound = locate, p::p_rng = &rng);
  // The facet distance where it is not given: a fraction of the smallest
  // radius of curvature of the features near the point (planar ones ask
  // nothing beyond the size); reported as the smallest asked.
  std::vector<double> radius(features.size(), std::numeric_limits<double>::infinity());
  for (std::size_t f = 0; f < features.size(); ++f)
    if (const auto& b = labeller.occupancy(f).brep)
      radius[f] = smallestCurvatureRadius(*b, h);
  // Never below the tessellations' own error (the surfaces are located on
  // them) nor a hundredth of the size.
  const double finest = std::max(out.surfaceError, out.size / 100);
  const auto distanceFor = [&](double r) {
    return options.distance > 0 ? options.distance : std::clamp(kDistancePerRadius * r, finest, out.size);
  };
  for (const double r : radius)
    out.distance = std::min(out.distance, distanceFor(r));
  // Feature edges: their polylines, sampled at a quarter of the edge length.
  const double tol = std::max(2 * out.surfaceError, 1e-6 * diagonal);
  out.edgeTolerance = tol;
  const std::vector<Polyline> lines = featureLines(features, labeller, out.size, tol);
  // Along a curved edge the protecting balls are spaced so that the chord
  // stays within the facet distance of the curve: 8 r d ≥ spacing².
  std::map<int, double> curveSize;
  std::map<std::array<double, 3>, double> cornerSize; // at each curve end: the smallest of its curves' sizes
  {
    std::vector<std::vector<Point>> polylines;
    for (const Polyline& pl : lines) {
      polylines.emplace_back();
      for (const Vec3& q : pl)
        polylines.back().push_back(toPoint(q));
    }
    std::vector<int> indices;
    domain.add_features(polylines.begin(), polylines.end(), std::back_inserter(indices));
    for (std::size_t l = 0; l < lines.size(); ++l) {
      // The chord's sagitta within the facet distance the curve's own radius asks.
      const double r = smallestRadius(lines[l], out.size / 2);
      const double spacing = std::clamp(std::sqrt(8 * r * distanceFor(r)), out.size / 8, out.size);
      curveSize[indices[l]] = spacing;
      for (const Vec3& end : {lines[l].front(), lines[l].back()}) {
        const auto [it, added] = cornerSize.try_emplace({end.x(), end.y(), end.z()}, spacing);
        if (!added)
          it->second = std::min(it->second, spacing);
      }
    }
  }
  const auto edgeSize = [&](const Point& q, const int dim, const Tr::Vertex::Index& index) {
    if (dim == 1) {
      const auto it = curveSize.find(domain.curve_index(index));
      if (it != curveSize.end())
        return it->second;
    }
    if (dim == 0) {
      const auto it = cornerSize.find({q.x(), q.y(), q.z()});
      if (it != cornerSize.end())
        return it->second;
    }
    return out.size;
  };
  const auto facetDistance = [&](const Point& q, const int, const Tr::Vertex::Index&) {
    double d = distanceFor(std::numeric_limits<double>::infinity());
    if (const auto* near = labeller.binAt(toVec(q)))
      for (const int f : *near)
        d = std::min(d, distanceFor(radius[static_cast<std::size_t>(f)]));
    return d;
  };
  const Criteria criteria(p::edge_size = edgeSize, p::facet_angle = options.minAngle, p::facet_size = out.size,
                          p::facet_distance = facetDistance, p::cell_radius_edge_ratio = 3, p::cell_size = out.size);
  // Slivers: perturbed, then exuded, until no dihedral angle is below
  // kSliverBound or none can be raised; without a time limit (a limit would
  // make the mesh depend on the machine's speed). Exuding towards the best
  // angle it can reach (no bound) took minutes on 100 rods.
  constexpr double kSliverBound = 12; // degrees
  const C3t3 c3t3 =
      CGAL::make_mesh_3<C3t3>(domain, criteria, p::perturb(p::time_limit = 0, p::sliver_bound = kSliverBound),
                              p::exude(p::time_limit = 0, p::sliver_bound = kSliverBound));

  // Out of the complex: vertices in the order they are first used.
  const Tr& tr = c3t3.triangulation();
  const auto point = tr.geom_traits().construct_point_3_object();
  std::unordered_map<const void*, int> index;
  const auto vertexIndex = [&](Tr::Vertex_handle v) {
    const auto [it, added] = index.emplace(&*v, static_cast<int>(out.vertices.size()));
    if (added)
      out.vertices.push_back(toVec(point(tr.point(v))));
    return it->second;
  };
  for (auto c = c3t3.cells_in_complex_begin(); c != c3t3.cells_in_complex_end(); ++c) {
    VolumeMesh::Tetrahedron t;
    for (int k = 0; k < 4; ++k)
      t.v[static_cast<std::size_t>(k)] = vertexIndex(c->vertex(k));
    t.cell = c3t3.subdomain_index(c) - 1;
    out.tetrahedra.push_back(t);
  }
  // The triangles in the complex's order, wound outward from their cell:
  // away from the fourth vertex of that cell's tetrahedron (the other
  // side's may be an infinite cell, whose fourth vertex has no point).
  for (auto f = c3t3.facets_in_complex_begin(); f != c3t3.facets_in_complex_end(); ++f) {
    const Tr::Cell_handle c = f->first;
    const int i = f->second;
    const int sa = c3t3.is_in_complex(c) ? c3t3.subdomain_index(c) : 0;
    const Tr::Cell_handle m = c->neighbor(i);
    const int sb = c3t3.is_in_complex(m) ? c3t3.subdomain_index(m) : 0;
    VolumeMesh::Triangle t;
    const bool fromC = sa > 0 && (sb == 0 || sa < sb); // it bounds the lower material cell
    t.cell = (fromC ? sa : sb) - 1;
    t.other = (fromC ? sb : sa) - 1;
    const Tr::Cell_handle inside = fromC ? c : m;
    const int k0 = fromC ? i : tr.mirror_index(c, i);
    for (int k = 0; k < 3; ++k)
      t.v[static_cast<std::size_t>(k)] = vertexIndex(inside->vertex((k0 + 1 + k) & 3));
    const Vec3& a = out.vertices[static_cast<std::size_t>(t.v[0])];
    const Vec3 apex = toVec(point(tr.point(inside->vertex(k0))));
    const Vec3 normal =
        (out.vertices[static_cast<std::size_t>(t.v[1])] - a).cross(out.vertices[static_cast<std::size_t>(t.v[2])] - a);
    if (normal.dot(apex - a) > 0)
      std::swap(t.v[1], t.v[2]);
    out.triangles.push_back(t);
  }
  // The feature face each lies on, in parallel (each triangle alone): the
  // nearest surface among the features whose membership changes across it.
  std::vector<std::unique_ptr<FaceTree>> trees(features.size());
  tbb::parallel_for(std::size_t{0}, features.size(),
                    [&](std::size_t f) { trees[f] = std::make_unique<FaceTree>(labeller.occupancy(f).mesh); });
  const auto& cells = model.cells();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, out.triangles.size(), 1024), [&](const auto& range) {
    std::vector<int> outer, changed;
    for (std::size_t k = range.begin(); k != range.end(); ++k) {
      VolumeMesh::Triangle& t = out.triangles[k];
      const Vec3 &a = out.vertices[static_cast<std::size_t>(t.v[0])],
                 &b = out.vertices[static_cast<std::size_t>(t.v[1])],
                 &d = out.vertices[static_cast<std::size_t>(t.v[2])];
      const Vec3 normal = (b - a).cross(d - a);
      const Vec3 centre = (a + b + d) / 3;
      const double len = normal.norm();
      const Vec3 n = len > 0 ? Vec3(normal / len) : Vec3::UnitZ();
      const std::vector<int>& inner = cells[static_cast<std::size_t>(t.cell)].owners;
      if (t.other >= 0)
        outer = cells[static_cast<std::size_t>(t.other)].owners;
      else
        labeller.owners(centre + 2 * (out.distance + out.surfaceError) * n, outer);
      changed.clear();
      std::set_symmetric_difference(inner.begin(), inner.end(), outer.begin(), outer.end(),
                                    std::back_inserter(changed));
      if (changed.empty())
        if (const auto* near = labeller.binAt(centre))
          changed = *near;
      FaceTree::Nearest best;
      for (const int feature : changed) {
        const auto nr = trees[static_cast<std::size_t>(feature)]->nearest(centre);
        if (nr.distance < best.distance) {
          best = nr;
          t.feature = feature;
        }
      }
      t.face = best.face;
      if (t.feature >= 0) {
        const FaceTree& ft = *trees[static_cast<std::size_t>(t.feature)];
        t.deviation = best.distance;
        for (const Vec3& q : {Vec3((a + b) / 2), Vec3((b + d) / 2), Vec3((d + a) / 2)})
          t.deviation = std::max(t.deviation, ft.nearest(q).distance);
        // Plus the certified error of that tessellation against the B-rep.
        t.deviation += labeller.occupancy(static_cast<std::size_t>(t.feature)).mesh.errorBound;
        t.tilt = std::acos(std::clamp(std::abs(best.normal.dot(n)), 0.0, 1.0));
      }
    }
  });
  std::sort(out.triangles.begin(), out.triangles.end(), [](const auto& x, const auto& y) {
    return std::tie(x.cell, x.other, x.feature, x.face) < std::tie(y.cell, y.other, y.feature, y.face);
  });
  return out;
}

} // namespace semform::cells
