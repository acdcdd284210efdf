#include "semform/implicit/memory.h"

#include "semform/nurbs/error.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <tbb/global_control.h>
#include <unistd.h>

namespace semform::implicit {

namespace {

// Bytes per boundary voxel (control-net area / h²) at the peak of each
// stage, at the default narrow band of 3 voxels. Sampling at h / 20 (the
// sessions' and the checks' own), measured peaks less the process were
// 75–100 per voxel of the control nets' area on the benchmark families
// (docs/benchmarks.md "Memory estimate"), so these leave a margin of about
// 1.3 or more (tests/faults/test_memory_budget.py holds every accepted run
// to the budget and to the estimate).
constexpr double kCellsBytes = 110;
constexpr double kBandBytesRender = 50; ///< per narrow-band layer (2·band + 1 of them)
constexpr double kBandBytesExport = 95;
constexpr double kBlockBytes = 32;          ///< per block of 8³ voxels in the box (tiles, keys, labels)
constexpr double kFeatureBytes = 384 << 10; ///< per feature (solids, records, its pairs' results)
/// Per estimated triangle of the certified tessellation the occupancy is
/// made from (the mesh, its scan conversion's projections, adjacency and
/// buckets, the refinement's temporaries). The count estimated from the
/// net is close on faces curved one way (cylinders, extrusions, ruled
/// faces) and runs low by up to 4 on polynomial faces curved both ways
/// (lofts, sweeps), whose certified bounds refine further: a larger figure
/// there; on rational faces curved both ways (revolves: their nets turn
/// through the circle's weighted corners) it runs high by up to 10.
struct TriangleBytes {
  double singly, doubly, rationalDoubly;
  double twisted; ///< straight one way, its rulings not parallel (a cone): the twist splits that way too
};
constexpr TriangleBytes kSampledTriangle{270, 3400, 450, 270};
/// The same for a whole B-rep tessellated again at the finest tolerance
/// (the distance grids of a picture or an export are made from it).
constexpr TriangleBytes kContactTriangle{6000, 1500, 1100, 600};
/// The exact overlap tier's refined meshes, per triangle the part of a B-rep
/// inside the other's box would have at the finest tolerance (the mesh, its
/// corner parameters, projections, buckets and adjacency, the shared
/// volume's triangle records); a pair holds two such meshes. Fitted on the
/// benchmark families: a pair refines only as far as a bound of 1 % of the
/// shared volume needs (h/50 to h/200 on most pairs), so the figures are a
/// quarter to a fifth of kContactTriangle's. A seam (a blend on its parent's
/// faces) is refined to h/1000 along all of it: kContactTriangle's figures,
/// the whole B-reps (the `lofted_and_swept` example).
constexpr TriangleBytes kPairTriangle{1500, 400, 220, 120};
/// The process itself (libraries, thread stacks): `semform --version` holds
/// 40 MiB (Open CASCADE's libraries load only with STEP export, a plugin);
/// `cells` of the bracket example (11 features) peaks at 50 MiB.
constexpr double kProcessBytes = 50 << 20;

const char* stageName(MemoryStage s) {
  switch (s) {
  case MemoryStage::Cells: return "sampling, cells and checks";
  case MemoryStage::Render: return "sampling, cells and the distance grids of the picture";
  case MemoryStage::Export: return "sampling, cells, level sets, labels and the boundary mesh of the export";
  }
  return "";
}

/// Whether every control point lies in one plane.
bool planar(const nurbs::NurbsSurface& s) {
  const std::size_t n = s.countU() * s.countV();
  const auto at = [&](std::size_t k) { return s.controlPoint(k / s.countV(), k % s.countV()); };
  const nurbs::Vec3 o = at(0);
  double scale = 0;
  for (std::size_t k = 1; k < n; ++k)
    scale = std::max(scale, (at(k) - o).norm());
  nurbs::Vec3 normal = nurbs::Vec3::Zero();
  for (std::size_t a = 1; a < n && normal.norm() <= 1e-9 * scale * scale; ++a)
    for (std::size_t b = a + 1; b < n && normal.norm() <= 1e-9 * scale * scale; ++b)
      normal = (at(a) - o).cross(at(b) - o);
  if (normal.norm() <= 1e-9 * scale * scale)
    return true; // all on a line (or a point)
  normal.normalize();
  for (std::size_t k = 1; k < n; ++k)
    if (std::abs(normal.dot(at(k) - o)) > 1e-9 * scale)
      return false;
  return true;
}

/// The bytes of the triangles the certified tessellation at `tol` makes of the face, from its
/// control net: along each direction, a chord error of tol over a polygon
/// corner turning θ between edges of mean length ℓ takes about
/// sqrt(θ·ℓ / (8·tol)) segments; the face gets the largest count of its
/// rows times that of its columns, twice (two triangles a cell).
double tessellationBytes(const nurbs::NurbsSurface& s, double tol, const TriangleBytes& bytes) {
  const auto segments = [&](bool alongU) {
    const std::size_t n = alongU ? s.countU() : s.countV(), m = alongU ? s.countV() : s.countU();
    double best = 1;
    // Degree 1: straight spans, whose corners are knots (grid lines the
    // tessellation starts from): one segment per span, nothing to refine
    // (a revolved polyline's profile direction).
    if ((alongU ? s.degreeU() : s.degreeV()) == 1)
      return std::max(best, static_cast<double>(n) - 1); // see `twisted` below
    for (std::size_t j = 0; j < m; ++j) {
      double count = 1;
      for (std::size_t i = 1; i + 1 < n; ++i) {
        const auto at = [&](std::size_t k) { return alongU ? s.controlPoint(k, j) : s.controlPoint(j, k); };
        const nurbs::Vec3 e1 = at(i) - at(i - 1), e2 = at(i + 1) - at(i);
        const double l1 = e1.norm(), l2 = e2.norm();
        if (!(l1 > 0 && l2 > 0))
          continue;
        const double theta = std::acos(std::clamp(e1.dot(e2) / (l1 * l2), -1.0, 1.0));
        count += std::sqrt(theta * 0.5 * (l1 + l2) / (8 * tol));
      }
      best = std::max(best, count);
    }
    return best;
  };
  // A planar face (a cap, a block's side) is refined along its boundary only.
  if (planar(s))
    return 2 * (segments(true) + segments(false)) * bytes.singly;
  const double nu = segments(true), nv = segments(false);
  // Straight one way (degree 1): an extrusion (parallel rulings) splits at
  // its knots only; a cone's twist splits it about as often as the curved
  // way (a revolved polyline's knob: 111 000 triangles at h/1000 where the
  // curved way alone counts 264 segments; fitted at 0.8).
  for (const bool alongU : {true, false}) {
    if ((alongU ? s.degreeU() : s.degreeV()) != 1 || (alongU ? nv : nu) <= 1.5)
      continue;
    const std::size_t n = alongU ? s.countU() : s.countV(), m = alongU ? s.countV() : s.countU();
    bool parallel = true;
    for (std::size_t i = 0; i + 1 < n && parallel; ++i) {
      const auto at = [&](std::size_t a, std::size_t b) {
        return alongU ? s.controlPoint(a, b) : s.controlPoint(b, a);
      };
      const nurbs::Vec3 r0 = at(i + 1, 0) - at(i, 0);
      for (std::size_t j = 1; j < m && parallel; ++j)
        parallel = (at(i + 1, j) - at(i, j) - r0).norm() <= 1e-9 * (1 + r0.norm());
    }
    if (!parallel) {
      const double curved = alongU ? nv : nu;
      return 2 * curved * std::max(alongU ? nu : nv, 0.8 * curved) * bytes.twisted;
    }
  }
  // Curved both ways.
  if (!(nu > 1.5 && nv > 1.5 && s.degreeU() > 1 && s.degreeV() > 1))
    return 2 * nu * nv * bytes.singly;
  bool rational = false;
  for (std::size_t i = 0; i < s.countU() && !rational; ++i)
    for (std::size_t j = 0; j < s.countV() && !rational; ++j)
      rational = s.weight(i, j) != s.weight(0, 0);
  return 2 * nu * nv * (rational ? bytes.rationalDoubly : bytes.doubly);
}

double estimate(const nurbs::Brep& brep, double h, MemoryStage stage, int band, double tol) {
  double area = 0, triangles = 0; // triangles: their bytes
  for (const auto& f : brep.faces()) {
    triangles += tessellationBytes(f.surface, tol > 0 ? tol : h / 20, kSampledTriangle);
    const auto& s = f.surface;
    for (std::size_t i = 0; i + 1 < s.countU(); ++i)
      for (std::size_t j = 0; j + 1 < s.countV(); ++j) {
        const nurbs::Vec3 a = s.controlPoint(i, j), b = s.controlPoint(i + 1, j), c = s.controlPoint(i + 1, j + 1),
                          d = s.controlPoint(i, j + 1);
        area += 0.5 * ((c - a).cross(d - b)).norm();
      }
  }
  const nurbs::Box3 box = brep.controlBounds();
  const nurbs::Vec3 ext = (box.hi - box.lo).cwiseMax(h);
  const double layers = 2.0 * band + 1.0;
  double perVoxel = kCellsBytes;
  if (stage == MemoryStage::Render)
    perVoxel += kBandBytesRender * layers;
  if (stage == MemoryStage::Export)
    perVoxel += kBandBytesExport * layers;
  // A picture's and an export's distance grids come from the B-rep
  // tessellated again at the finest tolerance (sessions' level sets).
  if (stage != MemoryStage::Cells)
    for (const auto& f : brep.faces())
      triangles += tessellationBytes(f.surface, h * kFinestTolerance, kContactTriangle);
  const double blocks = (ext.x() / (8 * h) + 1) * (ext.y() / (8 * h) + 1) * (ext.z() / (8 * h) + 1);
  return kFeatureBytes + perVoxel * area / (h * h) + kBlockBytes * blocks + triangles;
}

std::string mib(double bytes) {
  return bytes >= 1e15 * 1048576.0 ? "more than 10^15" : formatNumber(std::ceil(bytes / 1048576.0));
}

} // namespace

std::size_t physicalMemoryBytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), size = ::sysconf(_SC_PAGE_SIZE);
  return pages > 0 && size > 0 ? static_cast<std::size_t>(pages) * static_cast<std::size_t>(size) : 0;
}

std::size_t estimatePeakBytes(const nurbs::Brep& brep, double voxelSize, MemoryStage stage, int narrowBand,
                              double tessellationTolerance) {
  const double b = estimate(brep, voxelSize, stage, narrowBand, tessellationTolerance);
  return b < 1.8e19 ? static_cast<std::size_t>(b) : std::numeric_limits<std::size_t>::max();
}

std::size_t memoryBudget(std::size_t requested) {
  if (requested)
    return requested;
  if (const char* env = std::getenv("SEMFORM_MEMORY_MIB"); env && *env) {
    char* end = nullptr;
    const double v = std::strtod(env, &end);
    if (*end != '\0' || !(v >= 1) || v > 1e9 || v != std::floor(v))
      throw InputError("SEMFORM_MEMORY_MIB",
                       "expects a whole number of MiB from 1 (got '" + std::string(env).substr(0, 40) + "')");
    return static_cast<std::size_t>(v) << 20;
  }
  return physicalMemoryBytes() / 4;
}

namespace {} // namespace

ContactFigure contactFigure(const nurbs::Brep& brep, double h) {
  ContactFigure c;
  c.box = brep.controlBounds();
  for (const auto& f : brep.faces()) {
    ContactFigure::Face cf;
    cf.bytes = tessellationBytes(f.surface, h * kFinestTolerance, kPairTriangle);
    cf.seamBytes = tessellationBytes(f.surface, h * kFinestTolerance, kContactTriangle);
    const auto& s = f.surface;
    for (std::size_t i = 0; i + 1 < s.countU(); ++i)
      for (std::size_t j = 0; j + 1 < s.countV(); ++j) {
        const nurbs::Vec3 a = s.controlPoint(i, j), b = s.controlPoint(i + 1, j), d = s.controlPoint(i + 1, j + 1),
                          e = s.controlPoint(i, j + 1);
        const double area = 0.5 * ((d - a).cross(e - b)).norm();
        cf.quads.emplace_back(0.25 * (a + b + d + e), area);
        cf.area += area;
      }
    c.faces.push_back(std::move(cf));
  }
  return c;
}

namespace {

/// The refined-mesh bytes of `a`'s faces near `other`: each face's share in
/// the part of its control net within `other`'s box grown by `margin` (the
/// tier refines only where the two can meet).
double nearBytes(const ContactFigure& a, const nurbs::Box3& other, double margin) {
  double out = 0;
  for (const auto& f : a.faces) {
    if (!(f.area > 0)) {
      out += f.bytes;
      continue;
    }
    double inside = 0;
    for (const auto& [centre, area] : f.quads)
      if ((centre.array() >= other.lo.array() - margin).all() && (centre.array() <= other.hi.array() + margin).all())
        inside += area;
    out += f.bytes * inside / f.area;
  }
  return out;
}

/// A B-rep refined whole to the finest tolerance (along a seam it meets another everywhere).
double seamBytes(const ContactFigure& a) {
  double out = 0;
  for (const auto& f : a.faces)
    out += f.seamBytes;
  return out;
}

} // namespace

double exactTierTransientBytes(const std::vector<const nurbs::Brep*>& breps, double voxelSize,
                               const std::vector<char>& tangent) {
  std::vector<ContactFigure> figures;
  figures.reserve(breps.size());
  for (const nurbs::Brep* b : breps)
    figures.push_back(contactFigure(*b, voxelSize));
  std::vector<const ContactFigure*> refs;
  for (const auto& f : figures)
    refs.push_back(&f);
  return exactTierTransientBytesOf(refs, voxelSize, tangent);
}

double exactTierTransientBytesOf(const std::vector<const ContactFigure*>& cs, double voxelSize,
                                 const std::vector<char>& tangent) {
  // Candidate pairs: boxes meeting (grown by a voxel), swept along x.
  const double margin = voxelSize;
  std::vector<std::size_t> order(cs.size());
  for (std::size_t i = 0; i < order.size(); ++i)
    order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return cs[a]->box.lo.x() < cs[b]->box.lo.x(); });
  double largest = 0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const ContactFigure& a = *cs[order[k]];
    for (std::size_t l = k + 1; l < order.size() && cs[order[l]]->box.lo.x() <= a.box.hi.x() + 2 * margin; ++l) {
      const ContactFigure& b = *cs[order[l]];
      if (((a.box.lo.array() - 2 * margin) > b.box.hi.array()).any() ||
          ((b.box.lo.array() - 2 * margin) > a.box.hi.array()).any())
        continue;
      // A B-rep built tangent to another (a blend on its faces) meets it
      // along a whole seam, refined there to the finest tolerance: both
      // counted whole, as the tier refines them.
      const bool seam =
          (order[k] < tangent.size() && tangent[order[k]]) || (order[l] < tangent.size() && tangent[order[l]]);
      largest = std::max(largest, seam ? seamBytes(a) + seamBytes(b)
                                       : nearBytes(a, b.box, margin) + nearBytes(b, a.box, margin));
    }
  }
  return largest * static_cast<double>(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
}

void checkMemoryBudget(const std::vector<const nurbs::Brep*>& breps, double voxelSize, MemoryStage stage,
                       std::size_t requestedBudget, int narrowBand, double tessellationTolerance, bool exactOverlaps,
                       const std::vector<char>& tangent) {
  double need = 0;
  for (const nurbs::Brep* b : breps)
    need += estimate(*b, voxelSize, stage, narrowBand, tessellationTolerance);
  checkMemoryBudget(need, breps.size(), voxelSize, stage, requestedBudget,
                    exactOverlaps ? exactTierTransientBytes(breps, voxelSize, tangent) : 0.0);
}

void checkMemoryBudget(double featureBytes, std::size_t features, double voxelSize, MemoryStage stage,
                       std::size_t requestedBudget, double transientBytes) {
  const std::size_t budget = memoryBudget(requestedBudget);
  if (!budget)
    return; // unknown machine memory and no budget given
  const double need = kProcessBytes + featureBytes + transientBytes;
  if (!(need <= static_cast<double>(budget)))
    throw InputError("memory", std::string(stageName(stage)) + " of the " + std::to_string(features) +
                                   " features at voxel size " + formatNumber(voxelSize) + " need about " + mib(need) +
                                   " MiB, more than the budget of " + std::to_string(budget >> 20) +
                                   " MiB; use a larger voxel size, or a larger budget (--memory MiB or "
                                   "SEMFORM_MEMORY_MIB)");
}

void checkDenseBudget(const std::vector<const nurbs::Brep*>& breps, double voxelSize, int narrowBand,
                      double tessellationTolerance, double denseBytes, const std::string& what,
                      std::size_t requestedBudget) {
  const std::size_t budget = memoryBudget(requestedBudget);
  if (!budget)
    return;
  double need = kProcessBytes + denseBytes;
  for (const nurbs::Brep* b : breps)
    need += estimate(*b, voxelSize, MemoryStage::Cells, narrowBand, tessellationTolerance);
  const std::size_t features = breps.size();
  if (!(need <= static_cast<double>(budget)))
    throw InputError("memory", what + " makes a dense array of " + mib(denseBytes) + " MiB at voxel size " +
                                   formatNumber(voxelSize) + "; with the " + std::to_string(features) +
                                   " features' own data that is about " + mib(need) + " MiB, more than the budget of " +
                                   std::to_string(budget >> 20) +
                                   " MiB; use a larger voxel size, the sparse results (cells(), export), or a larger "
                                   "budget (--memory MiB or SEMFORM_MEMORY_MIB)");
}

} // namespace semform::implicit
