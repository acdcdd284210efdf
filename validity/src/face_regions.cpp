// Where the checks look on a face: a fixed grid of parameter cells, or
// regions — cells refined where another feature's surface crosses the face.
//
// Why by hand: no library we use subdivides a NURBS face against other
// solids' surfaces. CGAL's corefinement would give the exact intersection
// curves of the certified tessellations, but at the cost of two mesh
// booleans per face pair, where a quadtree that certifies each cell as
// uncrossed (an AABB box query and a sign test per triangle) only spends
// work along the curves.

#include "check_run.h"

namespace semform::validity::detail {

/// n x n samples at the parameter cells' centres, with their areas and regions.
std::vector<Sample> faceSamples(const nurbs::BrepFace& bf, int n) {
  std::vector<Sample> out;
  const auto& s = bf.surface;
  const double du = (s.uEnd() - s.uStart()) / n, dv = (s.vEnd() - s.vStart()) / n;
  // The grid's corners, shared by neighbouring cells.
  std::vector<double> us, vs;
  for (int k = 0; k <= n; ++k) {
    us.push_back(k == n ? s.uEnd() : s.uStart() + k * du);
    vs.push_back(k == n ? s.vEnd() : s.vStart() + k * dv);
  }
  std::vector<Vec3> corner(us.size() * vs.size());
  s.evaluateGrid(us, vs, corner.data());
  const auto at = [&](int i, int j) {
    return corner[static_cast<std::size_t>(i) * vs.size() + static_cast<std::size_t>(j)];
  };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double u = s.uStart() + (i + 0.5) / n * (s.uEnd() - s.uStart());
      const double v = s.vStart() + (j + 0.5) / n * (s.vEnd() - s.vStart());
      const Vec3 nn = bf.outwardNormal(u, v);
      if (!nn.allFinite() || nn.squaredNorm() < 0.25)
        continue; // a degenerate point (pole, collapsed side)
      // The point as S(u, v) itself (not the derivatives' d[0], which differs in the last bits).
      Sample smp{s.point(u, v), nn, 0, {}};
      Vec3 d[4];
      s.derivatives(u, v, 1, d);
      smp.area = d[2].cross(d[1]).norm() * du * dv; // d[1] = Sv, d[2] = Su
      for (const auto& [a, b] : {std::pair{i, j}, std::pair{i + 1, j}, std::pair{i, j + 1}, std::pair{i + 1, j + 1}})
        smp.region.extend(at(a, b));
      out.push_back(smp);
    }
  return out;
}

std::vector<Sample> Run::faceRegions(std::size_t f, const nurbs::BrepFace& bf, RegionStats* stats,
                                     const std::vector<std::size_t>* against) const {
  const std::vector<std::size_t>& others = against ? *against : near_[f];
  const auto& s = bf.surface;
  const int n = o_.samplesPerFace;
  const double us = s.uStart(), ue = s.uEnd(), vs = s.vStart(), ve = s.vEnd();
  const double rMin = std::max(o_.tolerances.regionRadiusOfTolerance * tol_, o_.tolerances.regionRadiusOfVoxel * h_);
  const double edge = o_.tolerances.regionEdgeOfTolerance * tol_;
  struct Cell {
    double u0, u1, v0, v1;
    int depth;
  };
  std::vector<Cell> pending; // cells still to examine (a stack)
  for (int i = n - 1; i >= 0; --i)
    for (int j = n - 1; j >= 0; --j)
      pending.push_back({i == 0 ? us : us + i * (ue - us) / n, i == n - 1 ? ue : us + (i + 1) * (ue - us) / n,
                         j == 0 ? vs : vs + j * (ve - vs) / n, j == n - 1 ? ve : vs + (j + 1) * (ve - vs) / n, 0});
  // A planar face (nurbs::isPlanar, the tessellation's test): its sheets
  // are planes, no curvature allowance.
  const bool planar = nurbs::isPlanar(s);
  std::vector<Sample> out;
  RegionStats local;
  while (!pending.empty()) {
    const Cell c = pending.back();
    pending.pop_back();
    ++local.cells;
    const double uc = 0.5 * (c.u0 + c.u1), vc = 0.5 * (c.v0 + c.v1);
    const Vec3 nn = bf.outwardNormal(uc, vc);
    if (!nn.allFinite() || nn.squaredNorm() < 0.25)
      continue; // a degenerate point (pole, collapsed side), as in faceSamples
    Vec3 d[4];
    s.derivatives(uc, vc, 1, d);
    Sample smp{s.point(uc, vc), nn, d[2].cross(d[1]).norm() * (c.u1 - c.u0) * (c.v1 - c.v0), {}};
    for (const double u : {c.u0, c.u1})
      for (const double v : {c.v0, c.v1})
        smp.region.extend(s.point(u, v));
    // No other feature's box near the cell (its corners' box grown by half
    // its diagonal, far more than a patch bulges between its corners, and
    // the sheets' offset): nothing can cross it.
    {
      nurbs::Box3 near = smp.region;
      const double grow = 0.5 * smp.region.diagonal() + eps_ + tol_;
      bool any = false;
      for (std::size_t g : others)
        any = any || (g != f && exact_[g] && bounds_[g].meets(near, grow));
      if (!any) {
        out.push_back(smp);
        continue;
      }
    }
    // The part of the cell the crossing test covers: the cell, less a strip
    // `edge` wide along the face's sides. A face of another feature that
    // ends on this face's edge (a rib's wall meeting the plate it stands
    // on) touches the sheets there and would be refined along the whole
    // edge; a region thinner than the strip is below the model tolerance.
    const double su = d[2].norm(), sv = d[1].norm();
    const auto inset = [&](double len, double speed) { return speed > 0 ? std::min(edge / speed, 0.25 * len) : 0.0; };
    const double a0 = c.u0 == us ? c.u0 + inset(c.u1 - c.u0, su) : c.u0;
    const double a1 = c.u1 == ue ? c.u1 - inset(c.u1 - c.u0, su) : c.u1;
    const double b0 = c.v0 == vs ? c.v0 + inset(c.v1 - c.v0, sv) : c.v0;
    const double b1 = c.v1 == ve ? c.v1 - inset(c.v1 - c.v0, sv) : c.v1;
    // 3 x 3 points of it: its size, its box, and how far its sheets stray
    // from the centre's tangent planes (the distance along the normal and,
    // from the corners' normals, the turn of the normal times the sheets'
    // offset). A planar face has neither.
    nurbs::Box3 box;
    double radius = 0, dev = 0, turn = 0;
    for (const double u : {a0, 0.5 * (a0 + a1), a1})
      for (const double v : {b0, 0.5 * (b0 + b1), b1}) {
        const Vec3 x = s.point(u, v);
        box.extend(x);
        radius = std::max(radius, (x - smp.p).norm());
        if (!planar) {
          dev = std::max(dev, std::abs((x - smp.p).dot(nn)));
          if (u != 0.5 * (a0 + a1) && v != 0.5 * (b0 + b1)) {
            const Vec3 nx = bf.outwardNormal(u, v);
            turn = std::max(turn, nx.allFinite() ? (nx - nn).norm() : 2.0);
          }
        }
      }
    bool crossed = false;
    if (radius > rMin && c.depth < kMaxRegionDepth) {
      // Between the 3 x 3 points a curved cell bulges a little beyond them.
      const double slack = 1.5 * dev + 1.5 * eps_ * turn;
      nurbs::Box3 grown = box;
      grown.lo -= Vec3::Constant(eps_ + slack);
      grown.hi += Vec3::Constant(eps_ + slack);
      for (std::size_t g : others)
        if (g != f && exact_[g] && bounds_[g].meets(grown) &&
            exact_[g]->crossesSheets(grown, smp.p, nn, eps_, slack, tol_ + slack)) {
          crossed = true;
          break;
        }
    }
    if (crossed) {
      // Split across its longer side (both when about square), so that
      // long thin start cells (a rib's 180 x 4 bottom) become square.
      const double lu = su * (c.u1 - c.u0), lv = sv * (c.v1 - c.v0);
      const bool splitU = lu >= 0.5 * lv, splitV = lv >= 0.5 * lu;
      const double um = splitU ? 0.5 * (c.u0 + c.u1) : c.u1, vm = splitV ? 0.5 * (c.v0 + c.v1) : c.v1;
      pending.push_back({c.u0, um, c.v0, vm, c.depth + 1});
      if (splitU)
        pending.push_back({um, c.u1, c.v0, vm, c.depth + 1});
      if (splitV)
        pending.push_back({c.u0, um, vm, c.v1, c.depth + 1});
      if (splitU && splitV)
        pending.push_back({um, c.u1, vm, c.v1, c.depth + 1});
      continue;
    }
    if (radius > rMin && c.depth >= kMaxRegionDepth)
      local.unresolvedArea += smp.area;
    out.push_back(smp);
  }
  if (stats) {
    stats->cells += local.cells;
    stats->unresolvedArea += local.unresolvedArea;
  }
  return out;
}

} // namespace semform::validity::detail
