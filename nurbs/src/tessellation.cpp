#include "semform/nurbs/tessellation.h"

#include "fit_internal.h"
#include "semform/nurbs/error.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <numeric>
#include <optional>
#include <string>

namespace semform::nurbs {

namespace {

constexpr double kDedupe = 1e-12; // normalised parameters closer than this are one grid line

struct CellBound {
  double bound = 0;
  double eu = 0, ev = 0; // second differences along u and v (for choosing the split)
  bool fine = true;      // the cell's control box meets a fine region (or none are given)
};

/// One face's tensor grid in normalised parameters (t in [0, 1]) and its
/// Bézier patches (one per knot-span cell, homogeneous, row-major (p+1)x(q+1)).
struct FaceGrid {
  const NurbsSurface* S = nullptr;
  int p = 0, q = 0;
  std::vector<double> nku, nkv;       // normalised distinct knots
  std::vector<double> U, V;           // normalised grid lines (contain the knots)
  std::vector<std::vector<Vec4>> bez; // [a * (nkv.size()-1) + b]
  std::vector<char> planar;           // per patch: its control points lie in one plane
  /// Degree elevation p → p + 1: C(p, k) / C(p + 1, i) at [i * (p + 1) + k].
  std::vector<double> elevU, elevV;
  /// The bound of every cell of the grid (bU, bV), row-major by u cell:
  /// refinement revisits every cell on each pass, and most are unchanged, so
  /// syncBounds carries a cell's bound over to the new grid when both its
  /// intervals are still there (grid lines are only ever added) and computes
  /// the rest — array lookups where a memo by the cell's values hashed four
  /// doubles per visit.
  std::vector<double> bU, bV;
  std::vector<CellBound> bounds;
  /// TessellationOptions::fineRegions (none: every cell is fine).
  const std::vector<Box3>* regions = nullptr;
  double rawU(double t) const { return S->uStart() + t * (S->uEnd() - S->uStart()); }
  double rawV(double t) const { return S->vStart() + t * (S->vEnd() - S->vStart()); }
};

std::vector<double> normalisedKnots(const KnotVector& kv) {
  std::vector<double> out;
  const double a = kv.domainStart(), b = kv.domainEnd();
  for (double k : kv.distinctInDomain())
    out.push_back(k == b ? 1.0 : (k - a) / (b - a));
  out.front() = 0.0;
  return out;
}

/// Merges the values `add` (any order) into the sorted list, skipping those
/// within kDedupe of a value already there or added: one pass, where
/// inserting them one by one shifted the list for each (refinement doubles
/// a fine grid's lines nine times over).
bool mergeParams(std::vector<double>& L, std::vector<double> add) {
  for (double& t : add)
    t = std::clamp(t, 0.0, 1.0);
  std::sort(add.begin(), add.end());
  std::vector<double> out;
  out.reserve(L.size() + add.size());
  bool added = false;
  std::size_t i = 0, j = 0;
  while (i < L.size() || j < add.size()) {
    if (j == add.size() || (i < L.size() && L[i] <= add[j])) {
      out.push_back(L[i++]); // the list's own values are kept as they are
      continue;
    }
    const double t = add[j++];
    if ((!out.empty() && t - out.back() <= kDedupe) || (i < L.size() && L[i] - t <= kDedupe))
      continue;
    out.push_back(t);
    added = true;
  }
  if (added)
    L.swap(out);
  return added;
}

bool isPlanar(const std::vector<Vec4>& P);

void buildBezier(FaceGrid& g) {
  const NurbsSurface& S = *g.S;
  // Raise every distinct knot in the domain to multiplicity p (q): each span
  // becomes a Bézier patch.
  const auto fill = [](const KnotVector& kv) {
    std::vector<double> X;
    for (double k : kv.distinctInDomain())
      for (int m = kv.multiplicity(k); m < kv.degree(); ++m)
        X.push_back(k);
    return X;
  };
  const NurbsSurface R = S.refinedU(fill(S.knotsU())).refinedV(fill(S.knotsV()));
  const auto ku = R.knotsU().distinctInDomain(), kv = R.knotsV().distinctInDomain();
  const std::size_t nb = kv.size() - 1;
  g.bez.assign((ku.size() - 1) * nb, {});
  for (std::size_t a = 0; a + 1 < ku.size(); ++a)
    for (std::size_t b = 0; b < nb; ++b) {
      const int su = R.knotsU().findSpan(0.5 * (ku[a] + ku[a + 1]));
      const int sv = R.knotsV().findSpan(0.5 * (kv[b] + kv[b + 1]));
      auto& P = g.bez[a * nb + b];
      P.resize(static_cast<std::size_t>((g.p + 1) * (g.q + 1)));
      for (int i = 0; i <= g.p; ++i)
        for (int j = 0; j <= g.q; ++j)
          P[static_cast<std::size_t>(i * (g.q + 1) + j)] =
              R.homogeneous(static_cast<std::size_t>(su - g.p + i), static_cast<std::size_t>(sv - g.q + j));
    }
  g.planar.resize(g.bez.size());
  for (std::size_t k = 0; k < g.bez.size(); ++k)
    g.planar[k] = isPlanar(g.bez[k]);
}

/// n elements of scratch space, on the stack up to N (a thread_local
/// vector was a TLS lookup and a resize per use, and a tessellation makes
/// hundreds of thousands of cell bounds), on the heap beyond.
template <class T, std::size_t N> class Scratch {
public:
  explicit Scratch(std::size_t n) : data_(n <= N ? stack_.data() : (heap_.resize(n), heap_.data())) {}
  T* data() { return data_; }
  T& operator[](std::size_t i) { return data_[i]; }

private:
  std::array<T, N> stack_;
  std::vector<T> heap_;
  T* data_;
};

/// De Casteljau: the sub-segment [s0, s1] of a Bézier row given with stride.
/// Works in place on a copy of the row: one pass of de Casteljau at s1 keeps
/// the left part, a second at s0 / s1 keeps its right part.
void subSegment(Vec4* P, int n, int stride, double s0, double s1) {
  if (s0 == 0 && s1 == 1)
    return; // the whole segment
  Scratch<Vec4, 16> tmpS(static_cast<std::size_t>(n + 1)), leftS(static_cast<std::size_t>(n + 1));
  Vec4* tmp = tmpS.data();
  Vec4* left = leftS.data();
  for (int i = 0; i <= n; ++i)
    tmp[i] = P[i * stride];
  if (s1 < 1) // split at s1, keep the left part
    for (int r = 0; r <= n; ++r) {
      left[r] = tmp[0];
      for (int i = 0; i < n - r; ++i)
        tmp[i] = (1 - s1) * tmp[i] + s1 * tmp[i + 1];
    }
  else
    std::copy(tmp, tmp + n + 1, left);
  // Split the left part at s0 / s1, keep the right part (written straight back).
  const double s = s1 > 0 ? s0 / s1 : 0.0;
  if (s > 0) {
    for (int r = 0; r <= n; ++r) {
      P[(n - r) * stride] = left[n - r];
      for (int i = 0; i < n - r; ++i)
        left[i] = (1 - s) * left[i] + s * left[i + 1];
    }
  } else {
    for (int i = 0; i <= n; ++i)
      P[i * stride] = left[i];
  }
}

/// Whether control points (homogeneous, row-major (p+1)×(q+1)) lie in one
/// plane: the smallest principal axis of their spread is round-off.
bool isPlanar(const std::vector<Vec4>& P) {
  Vec3 c = Vec3::Zero();
  for (const auto& h : P)
    c += h.head<3>() / h.w();
  c /= static_cast<double>(P.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  double size = 0;
  for (const auto& h : P) {
    const Vec3 d = h.head<3>() / h.w() - c;
    cov += d * d.transpose();
    size = std::max(size, d.norm());
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  const Vec3 n = es.eigenvectors().col(0);
  double off = 0;
  for (const auto& h : P)
    off = std::max(off, std::abs((h.head<3>() / h.w() - c).dot(n)));
  return size > 0 && off <= 1e-12 * size;
}

std::size_t spanOf(const std::vector<double>& knots, double t) {
  auto it = std::upper_bound(knots.begin(), knots.end(), t);
  std::size_t a = static_cast<std::size_t>(it - knots.begin());
  a = a == 0 ? 0 : a - 1;
  return std::min(a, knots.size() - 2);
}

CellBound computeCellBound(const FaceGrid& g, double t0, double t1, double r0, double r1) {
  const std::size_t a = spanOf(g.nku, t0), b = spanOf(g.nkv, r0);
  const std::size_t patch = a * (g.nkv.size() - 1) + b;
  // The patch's control net, copied to be cut down to the cell.
  const std::vector<Vec4>& net = g.bez[patch];
  const std::size_t netSize = net.size();
  Scratch<Vec4, 64> netS(netSize);
  Vec4* P = netS.data();
  std::copy(net.begin(), net.end(), P);
  const int p = g.p, q = g.q, Q1 = q + 1;
  const double ka = g.nku[a], kb = g.nku[a + 1], la = g.nkv[b], lb = g.nkv[b + 1];
  const double s0 = (t0 - ka) / (kb - ka), s1 = (t1 - ka) / (kb - ka);
  const double w0 = (r0 - la) / (lb - la), w1 = (r1 - la) / (lb - la);
  for (int j = 0; j <= q; ++j)
    subSegment(&P[static_cast<std::size_t>(j)], p, Q1, s0, s1);
  for (int i = 0; i <= p; ++i)
    subSegment(&P[static_cast<std::size_t>(i * Q1)], q, 1, w0, w1);
  const auto at = [&](int i, int j) -> const Vec4& { return P[static_cast<std::size_t>(i * Q1 + j)]; };
  // The cell's control points projected (X / w), once each: every bound
  // below reads them, several times over.
  Scratch<Vec3, 64> E(netSize);
  for (std::size_t k = 0; k < netSize; ++k)
    E[k] = P[k].head<3>() / P[k].w();
  const auto pt = [&](int i, int j) -> const Vec3& { return E[static_cast<std::size_t>(i * Q1 + j)]; };
  Vec3 corner[2][2];
  for (int k = 0; k < 2; ++k)
    for (int l = 0; l < 2; ++l)
      corner[k][l] = pt(k * p, l * q);
  double minW = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < netSize; ++k)
    minW = std::min(minW, P[k].w());
  CellBound cb;
  // The cell lies in its control points' convex hull (positive weights), so
  // in their box: a cell whose box meets no fine region lies outside them.
  if (g.regions && !g.regions->empty()) {
    Box3 box;
    for (std::size_t k = 0; k < netSize; ++k)
      box.extend(E[k]);
    cb.fine = false;
    for (const Box3& r : *g.regions)
      if (box.meets(r)) {
        cb.fine = true;
        break;
      }
  }
  // A planar cell (every control point in one plane; weights positive)
  // lies in that plane, inside the region its boundary curves enclose: its
  // distance to the two triangles is at most its boundary curves' distance
  // from their chords (convex hull property), however different the
  // parametrisations are. Planar caps then need no refinement towards
  // their collapsed or straight sides.
  {
    // A sub-patch of a planar patch is planar; a curved polynomial patch has no planar part.
    if (g.planar[patch] && minW > 0) {
      // A boundary curve's distance from its chord is at most |C(t) − L(t)|,
      // L the chord traversed linearly: |X − W·L| / W, with X − W·L in the
      // degree n + 1 Bernstein basis (its end coefficients vanish) bounded
      // by its largest coefficient and W by its smallest weight. The control
      // polygon's distance from the chord, the bound before, is about twice
      // a circle arc's sagitta: a fan cap then needed more chords than the
      // side it closes.
      const auto chordDev = [&](bool alongU, int fixed) {
        const int n1 = alongU ? p : q;
        if (n1 < 2)
          return 0.0; // a straight edge is its chord
        const auto H = [&](int k) -> const Vec4& { return alongU ? at(k, fixed) : at(fixed, k); };
        const Vec3 A = H(0).head<3>() / H(0).w(), B = H(n1).head<3>() / H(n1).w();
        double dev = 0, rowMinW = std::numeric_limits<double>::infinity();
        for (int i = 1; i <= n1; ++i) { // e_0 = e_{n+1} = 0
          const double al = static_cast<double>(i) / (n1 + 1);
          const Vec3 e = (1 - al) * (H(i).head<3>() - H(i).w() * A) + al * (H(i - 1).head<3>() - H(i - 1).w() * B);
          dev = std::max(dev, e.norm());
        }
        for (int i = 0; i <= n1; ++i)
          rowMinW = std::min(rowMinW, H(i).w());
        return dev / rowMinW;
      };
      cb.eu = std::max(chordDev(true, 0), chordDev(true, q));
      cb.ev = std::max(chordDev(false, 0), chordDev(false, p));
      cb.bound = std::max(cb.eu, cb.ev);
      return cb;
    }
  }
  // Coefficients of X - W·B in the degree (p+1, q+1) Bernstein basis.
  double maxC = 0;
  for (int i = 0; i <= p + 1; ++i)
    for (int j = 0; j <= q + 1; ++j) {
      Vec3 c = Vec3::Zero();
      for (int k = 0; k < 2; ++k)
        for (int l = 0; l < 2; ++l) {
          const int ii = i - k, jj = j - l;
          if (ii < 0 || ii > p || jj < 0 || jj > q)
            continue;
          const double al = g.elevU[static_cast<std::size_t>(i * (p + 1) + ii)];
          const double be = g.elevV[static_cast<std::size_t>(j * (q + 1) + jj)];
          const Vec4& X = at(ii, jj);
          c += al * be * (X.head<3>() - X.w() * corner[k][l]);
        }
      maxC = std::max(maxC, c.norm());
    }
  const Vec3 twist = corner[0][0] - corner[1][0] + corner[1][1] - corner[0][1];
  cb.bound = maxC / minW + 0.25 * twist.norm();
  for (int i = 1; i < p; ++i)
    for (int j = 0; j <= q; ++j)
      cb.eu = std::max(cb.eu, (pt(i + 1, j) - 2 * pt(i, j) + pt(i - 1, j)).norm());
  for (int i = 0; i <= p; ++i)
    for (int j = 1; j < q; ++j)
      cb.ev = std::max(cb.ev, (pt(i, j + 1) - 2 * pt(i, j) + pt(i, j - 1)).norm());
  // Weights that vary along a direction: the patch deviates from its
  // bilinear interpolant by about |Δw|·|ΔP| / w along it (a ruling whose end
  // weights differ is a straight line, not an affinely parametrised one), and
  // that part of the bound shrinks only when that direction is split. Without
  // it a ruled rational side was split across its rulings only: 1 757 columns
  // on a boss whose circle needs 65 (docs/benchmarks.md, the crowned slab).
  for (int i = 0; i <= p; ++i)
    for (int j = 0; j <= q; ++j) {
      if (i < p)
        cb.eu = std::max(cb.eu, std::abs(at(i + 1, j).w() - at(i, j).w()) * (pt(i + 1, j) - pt(i, j)).norm() / minW);
      if (j < q)
        cb.ev = std::max(cb.ev, std::abs(at(i, j + 1).w() - at(i, j).w()) * (pt(i, j + 1) - pt(i, j)).norm() / minW);
    }
  // Linear directions still split when the twist dominates.
  cb.eu += 0.5 * twist.norm();
  cb.ev += 0.5 * twist.norm();
  return cb;
}

/// For each interval of `now`, the index of the same interval in `before`
/// (both sorted; `now` holds every value of `before`), or -1 for a new one.
std::vector<std::ptrdiff_t> sameIntervals(const std::vector<double>& before, const std::vector<double>& now) {
  std::vector<std::ptrdiff_t> out(now.size() > 0 ? now.size() - 1 : 0, -1);
  std::size_t j = 0;
  for (std::size_t i = 0; i + 1 < now.size(); ++i) {
    while (j < before.size() && before[j] < now[i])
      ++j;
    if (j + 1 < before.size() && before[j] == now[i] && before[j + 1] == now[i + 1])
      out[i] = static_cast<std::ptrdiff_t>(j);
  }
  return out;
}

/// Brings g.bounds to the grid (U, V) (see FaceGrid::bounds).
void syncBounds(FaceGrid& g) {
  if (g.bU == g.U && g.bV == g.V)
    return;
  const auto mu = sameIntervals(g.bU, g.U), mv = sameIntervals(g.bV, g.V);
  const std::size_t nv = g.V.size() - 1, onv = g.bV.empty() ? 0 : g.bV.size() - 1;
  std::vector<CellBound> b(mu.size() * nv);
  for (std::size_t i = 0; i < mu.size(); ++i)
    for (std::size_t j = 0; j < nv; ++j)
      b[i * nv + j] = mu[i] >= 0 && mv[j] >= 0
                          ? g.bounds[static_cast<std::size_t>(mu[i]) * onv + static_cast<std::size_t>(mv[j])]
                          : computeCellBound(g, g.U[i], g.U[i + 1], g.V[j], g.V[j + 1]);
  g.bounds.swap(b);
  g.bU = g.U;
  g.bV = g.V;
}

/// Refines one face's grid until every cell's bound is <= tol (or the cap).
/// Returns true when anything was added.
bool refineFace(FaceGrid& g, double fineTol, double coarseTol, int maxCells) {
  bool changed = false;
  const auto tolOf = [&](const CellBound& cb) { return cb.fine ? fineTol : coarseTol; };
  // A cell over the tolerance is split into k equal parts along the
  // direction its bound says, k predicted from the bound: a cell's
  // deviation from its two triangles shrinks with the square of its size,
  // so k = ⌈1.02·√(bound / tol)⌉ (at least 2), then checked on the first,
  // middle and last of its parts and raised while one is still over (a
  // twist shrinks only with the size, not its square): a column whose parts
  // just miss would be halved on the next pass, doubling it. Halving
  // overshot by up to twice the parts needed: a circle that needs 222
  // chords got 512 when its bound sat just above the tolerance at 256.
  const auto parts = [&](const CellBound& cb) {
    return static_cast<int>(std::clamp(std::ceil(1.02 * std::sqrt(cb.bound / tolOf(cb))), 2.0, 256.0));
  };
  const auto checked = [&](int k, bool alongU, std::size_t i, std::size_t j) {
    const std::vector<double>& L = alongU ? g.U : g.V;
    const std::size_t c = alongU ? i : j;
    for (int tries = 0; tries < 4 && k < 256; ++tries) {
      bool over = false;
      for (const int part : {0, k / 2, k - 1}) {
        const double a = L[c] + (L[c + 1] - L[c]) * part / k, b = L[c] + (L[c + 1] - L[c]) * (part + 1) / k;
        const CellBound cb =
            alongU ? computeCellBound(g, a, b, g.V[j], g.V[j + 1]) : computeCellBound(g, g.U[i], g.U[i + 1], a, b);
        over = over || cb.bound > tolOf(cb);
      }
      if (!over)
        break;
      k += std::max(1, k / 8);
    }
    return k;
  };
  for (int iter = 0; iter < 64; ++iter) {
    std::vector<int> splitU(g.U.size() - 1, 0), splitV(g.V.size() - 1, 0);
    // Per column (row): the cell that asked for its largest split along u (v).
    std::vector<std::size_t> worstU(splitU.size(), SIZE_MAX), worstV(splitV.size(), SIZE_MAX);
    bool any = false;
    syncBounds(g);
    for (std::size_t iu = 0; iu + 1 < g.U.size(); ++iu)
      for (std::size_t iv = 0; iv + 1 < g.V.size(); ++iv) {
        const CellBound& cb = g.bounds[iu * (g.V.size() - 1) + iv];
        if (cb.bound <= tolOf(cb))
          continue;
        any = true;
        const int k = parts(cb);
        if (cb.eu > 2 * cb.ev) {
          if (k > splitU[iu])
            splitU[iu] = k, worstU[iu] = iv;
        } else if (cb.ev > 2 * cb.eu) {
          if (k > splitV[iv])
            splitV[iv] = k, worstV[iv] = iu;
        } else {
          // Both directions count: which share of the bound each carries is
          // not known, so they are halved (a k-part split of both over-refines
          // the one that needed less).
          splitU[iu] = std::max(splitU[iu], 2);
          splitV[iv] = std::max(splitV[iv], 2);
        }
      }
    if (!any)
      break;
    for (std::size_t iu = 0; iu < splitU.size(); ++iu)
      if (worstU[iu] != SIZE_MAX)
        splitU[iu] = std::max(splitU[iu], checked(splitU[iu], true, iu, worstU[iu]));
    for (std::size_t iv = 0; iv < splitV.size(); ++iv)
      if (worstV[iv] != SIZE_MAX)
        splitV[iv] = std::max(splitV[iv], checked(splitV[iv], false, worstV[iv], iv));
    bool added = false;
    std::vector<double> U2, V2;
    const auto split = [&](const std::vector<double>& L, const std::vector<int>& k, std::vector<double>& out) {
      if (static_cast<int>(L.size()) >= maxCells + 1)
        return;
      // Near the cap on grid lines the cells are halved, as many as are
      // over the tolerance (at most doubling the lines, as before the
      // k-part splits): the cap stays a guard against a runaway bound.
      std::size_t want = 0;
      for (int x : k)
        want += x > 0 ? static_cast<std::size_t>(x - 1) : 0;
      const bool halve = L.size() + want > static_cast<std::size_t>(maxCells) + 1;
      for (std::size_t i = 0; i + 1 < L.size(); ++i) {
        const int n = halve && k[i] ? 2 : k[i];
        for (int j = 1; j < n; ++j)
          out.push_back(L[i] + (L[i + 1] - L[i]) * j / n);
      }
    };
    split(g.U, splitU, U2);
    split(g.V, splitV, V2);
    added |= mergeParams(g.U, std::move(U2));
    added |= mergeParams(g.V, std::move(V2));
    if (!added)
      break;
    changed = true;
  }
  return changed;
}

std::vector<double>& sideList(FaceGrid& g, Side s) {
  return (s == Side::VMin || s == Side::VMax) ? g.U : g.V;
}

/// Grid lines of one side of a shared edge, as the other side's parameters.
std::vector<double> acrossEdge(std::vector<double> lines, bool sameDirection) {
  if (!sameDirection)
    for (double& t : lines)
      t = 1.0 - t;
  return lines;
}

/// Union-find welding of points within `radius`, restricted to `mask`.
/// Points are sorted by a grid key of cells much larger than the radius. In
/// its own cell a point is compared with the cell's representatives (points
/// not within radius/2 of an earlier one: collapsed rows, hundreds of copies
/// of one point, cost one comparison each); only when it lies within the
/// radius of a cell side is it compared with the points across that side.
/// The cells are at least 1/2^21 of the points' extent, so a key packs its
/// three cell indices into one 64-bit word (a sort of words where a sort of
/// three 64-bit indices was a third of a tessellation of simple solids).
void weld(const std::vector<Vec3>& pts, const std::vector<char>& mask, double radius, std::vector<int>& parent) {
  if (!(radius > 0))
    return;
  const auto find = [&](int x) {
    while (parent[static_cast<std::size_t>(x)] != x)
      x = parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
    return x;
  };
  const auto unite = [&](int i, int j) {
    const int a = find(i), b = find(j);
    if (a != b)
      parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
  };
  Box3 box;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (mask[i])
      box.extend(pts[i]);
  if (box.empty())
    return;
  constexpr int kBits = 21;
  constexpr std::int64_t kCells = std::int64_t{1} << kBits;
  const double cell = std::max(64 * radius, (box.hi - box.lo).maxCoeff() / static_cast<double>(kCells - 4));
  // Cells on a grid through the origin (counted from the box's first cell),
  // not from the box's corner: a solid symmetric about its centre with a
  // radius a multiple of the cell would put its centre — a cap's collapsed
  // row, hundreds of copies — on a cell side, each copy then compared with
  // every copy across it.
  using Idx = std::array<std::int64_t, 3>;
  Idx base;
  for (int a = 0; a < 3; ++a)
    base[static_cast<std::size_t>(a)] = static_cast<std::int64_t>(std::floor(box.lo[a] / cell));
  const auto index = [&](const Vec3& p) {
    Idx k;
    for (int a = 0; a < 3; ++a)
      k[static_cast<std::size_t>(a)] =
          std::clamp(static_cast<std::int64_t>(std::floor(p[a] / cell)) - base[static_cast<std::size_t>(a)],
                     std::int64_t{0}, kCells - 1);
    return k;
  };
  const auto pack = [](const Idx& k) {
    return (static_cast<std::uint64_t>(k[0]) << (2 * kBits)) | (static_cast<std::uint64_t>(k[1]) << kBits) |
           static_cast<std::uint64_t>(k[2]);
  };
  const auto unpack = [](std::uint64_t key) {
    constexpr std::uint64_t low = (std::uint64_t{1} << kBits) - 1;
    return Idx{static_cast<std::int64_t>(key >> (2 * kBits)), static_cast<std::int64_t>((key >> kBits) & low),
               static_cast<std::int64_t>(key & low)};
  };
  std::vector<std::pair<std::uint64_t, int>> order;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (mask[i])
      order.emplace_back(pack(index(pts[i])), static_cast<int>(i));
  std::sort(order.begin(), order.end());
  std::vector<int> reps;
  for (std::size_t s = 0; s < order.size();) {
    std::size_t e = s + 1;
    while (e < order.size() && order[e].first == order[s].first)
      ++e;
    const Idx k = unpack(order[s].first);
    reps.clear();
    for (std::size_t x = s; x < e; ++x) {
      const int i = order[x].second;
      const Vec3& p = pts[static_cast<std::size_t>(i)];
      bool placed = false;
      for (int r : reps) {
        const double d = (pts[static_cast<std::size_t>(r)] - p).norm();
        if (d <= radius)
          unite(i, r);
        placed = placed || d <= 0.5 * radius;
      }
      if (!placed)
        reps.push_back(i);
      int lo[3], hi[3];
      for (int a = 0; a < 3; ++a) {
        const double off =
            p[a] - static_cast<double>(k[static_cast<std::size_t>(a)] + base[static_cast<std::size_t>(a)]) * cell;
        lo[a] = off <= radius && k[static_cast<std::size_t>(a)] > 0 ? -1 : 0;
        hi[a] = off >= cell - radius && k[static_cast<std::size_t>(a)] < kCells - 1 ? 1 : 0;
      }
      for (int dx = lo[0]; dx <= hi[0]; ++dx)
        for (int dy = lo[1]; dy <= hi[1]; ++dy)
          for (int dz = lo[2]; dz <= hi[2]; ++dz) {
            if (dx == 0 && dy == 0 && dz == 0)
              continue;
            const std::uint64_t n = pack({k[0] + dx, k[1] + dy, k[2] + dz});
            for (auto it = std::lower_bound(order.begin(), order.end(), std::make_pair(n, -1));
                 it != order.end() && it->first == n; ++it)
              if ((pts[static_cast<std::size_t>(it->second)] - p).norm() <= radius)
                unite(i, it->second);
          }
    }
    s = e;
  }
}

} // namespace

TriangleMesh tessellate(const Brep& brep, const TessellationOptions& opt) {
  if (!(std::isfinite(opt.tolerance) && opt.tolerance > 0))
    throw InputError("tolerance", "tessellation tolerance must be a positive finite number");
  // Fine regions: cells away from them are refined to the coarse tolerance only.
  const bool regional = !opt.fineRegions.empty() && opt.coarseTolerance > opt.tolerance;
  if (regional && !std::isfinite(opt.coarseTolerance))
    throw InputError("coarse_tolerance", "the coarse tessellation tolerance must be finite");
  const double coarse = regional ? opt.coarseTolerance : opt.tolerance;
  const auto& faces = brep.faces();
  std::vector<FaceGrid> grids(faces.size());
  for (std::size_t f = 0; f < faces.size(); ++f) {
    FaceGrid& g = grids[f];
    g.S = &faces[f].surface;
    g.regions = regional ? &opt.fineRegions : nullptr;
    g.p = g.S->degreeU();
    g.q = g.S->degreeV();
    g.nku = normalisedKnots(g.S->knotsU());
    g.nkv = normalisedKnots(g.S->knotsV());
    g.U = g.nku;
    g.V = g.nkv;
    buildBezier(g);
    for (auto [deg, elev] : {std::pair{g.p, &g.elevU}, std::pair{g.q, &g.elevV}}) {
      elev->assign(static_cast<std::size_t>((deg + 2) * (deg + 1)), 0.0);
      for (int i = 0; i <= deg + 1; ++i)
        for (int k = 0; k <= deg; ++k)
          (*elev)[static_cast<std::size_t>(i * (deg + 1) + k)] = binomial(deg, k) / binomial(deg + 1, i);
    }
    // The grid lines an earlier face put on a shared edge first: subdivisions
    // into unequal numbers of parts do not nest, so a face refined on its
    // own and then merged with its neighbour's lines could carry both sets.
    for (const auto& e : brep.edges()) {
      const bool here0 = static_cast<std::size_t>(e.face0) == f && static_cast<std::size_t>(e.face1) < f;
      const bool here1 = static_cast<std::size_t>(e.face1) == f && static_cast<std::size_t>(e.face0) < f;
      if (!here0 && !here1)
        continue;
      mergeParams(here0 ? sideList(g, e.side0) : sideList(g, e.side1),
                  acrossEdge(here0 ? sideList(grids[static_cast<std::size_t>(e.face1)], e.side1)
                                   : sideList(grids[static_cast<std::size_t>(e.face0)], e.side0),
                             e.sameDirection));
    }
    refineFace(g, opt.tolerance, coarse, opt.maxCellsPerDirection);
  }
  // Make grids agree along shared edges, then re-refine, until stable.
  for (int round = 0; round < 16; ++round) {
    bool changed = false;
    for (const auto& e : brep.edges()) {
      auto& L0 = sideList(grids[static_cast<std::size_t>(e.face0)], e.side0);
      auto& L1 = sideList(grids[static_cast<std::size_t>(e.face1)], e.side1);
      const std::vector<double> a = acrossEdge(L0, e.sameDirection), b = acrossEdge(L1, e.sameDirection);
      changed |= mergeParams(L1, a);
      changed |= mergeParams(L0, b);
    }
    if (!changed)
      break;
    for (auto& g : grids)
      refineFace(g, opt.tolerance, coarse, opt.maxCellsPerDirection);
  }
  // Vertices and triangles.
  TriangleMesh mesh;
  std::vector<char> onBoundary;
  {
    std::size_t points = 0, cells = 0;
    for (const auto& g : grids) {
      points += g.U.size() * g.V.size();
      cells += (g.U.size() - 1) * (g.V.size() - 1);
    }
    mesh.vertices.reserve(points);
    onBoundary.reserve(points);
    mesh.triangles.reserve(2 * cells);
    mesh.faceIds.reserve(2 * cells);
    mesh.triangleBounds.reserve(2 * cells);
    if (opt.cornerUV)
      mesh.cornerUV.reserve(2 * cells);
  }
  std::vector<std::size_t> base(faces.size());
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const FaceGrid& g = grids[f];
    base[f] = mesh.vertices.size();
    for (std::size_t i = 0; i < g.U.size(); ++i)
      for (std::size_t j = 0; j < g.V.size(); ++j) {
        mesh.vertices.push_back(g.S->point(g.rawU(g.U[i]), g.rawV(g.V[j])));
        onBoundary.push_back(i == 0 || j == 0 || i + 1 == g.U.size() || j + 1 == g.V.size());
      }
  }
  const Box3 bb = brep.controlBounds();
  std::vector<int> parent(mesh.vertices.size());
  std::iota(parent.begin(), parent.end(), 0);
  // Face boundaries weld within the B-rep tolerance; anything else only when
  // it coincides to round-off (collapsed rows of degenerate patches).
  const double boundaryRadius = std::max(brep.tolerance(), 1e-12 * bb.diagonal()),
               roundOff = 1e-12 * std::max(1.0, bb.diagonal());
  weld(mesh.vertices, onBoundary, boundaryRadius, parent);
  // The round-off weld over every point finds nothing new among boundary
  // points (the first weld joined those within twice the radius and more):
  // without interior points it is skipped.
  if (std::find(onBoundary.begin(), onBoundary.end(), 0) != onBoundary.end() || boundaryRadius < 2 * roundOff)
    weld(mesh.vertices, std::vector<char>(mesh.vertices.size(), 1), roundOff, parent);
  const auto root = [&](int x) {
    while (parent[static_cast<std::size_t>(x)] != x)
      x = parent[static_cast<std::size_t>(x)];
    return x;
  };
  std::vector<int> remap(mesh.vertices.size(), -1);
  std::vector<Vec3> verts;
  verts.reserve(mesh.vertices.size());
  const auto vid = [&](std::size_t raw) {
    const int r = root(static_cast<int>(raw));
    int& m = remap[static_cast<std::size_t>(r)];
    if (m < 0) {
      m = static_cast<int>(verts.size());
      verts.push_back(mesh.vertices[static_cast<std::size_t>(r)]);
    }
    return m;
  };
  double bound = 0, fineBound = 0;
  for (std::size_t f = 0; f < faces.size(); ++f) {
    FaceGrid& g = grids[f];
    syncBounds(g);
    const std::size_t nv = g.V.size();
    mesh.faceRoles.push_back(faces[f].role);
    for (std::size_t i = 0; i + 1 < g.U.size(); ++i)
      for (std::size_t j = 0; j + 1 < nv; ++j) {
        const CellBound& cb = g.bounds[i * (nv - 1) + j];
        bound = std::max(bound, cb.bound);
        if (cb.fine)
          fineBound = std::max(fineBound, cb.bound);
        const std::size_t ia = base[f] + i * nv + j, ib = base[f] + (i + 1) * nv + j,
                          ic = base[f] + (i + 1) * nv + j + 1, id = base[f] + i * nv + j + 1;
        const Vec2 ua(g.rawU(g.U[i]), g.rawV(g.V[j])), ub(g.rawU(g.U[i + 1]), g.rawV(g.V[j])),
            uc(g.rawU(g.U[i + 1]), g.rawV(g.V[j + 1])), ud(g.rawU(g.U[i]), g.rawV(g.V[j + 1]));
        const std::array<std::pair<std::array<std::size_t, 3>, std::array<Vec2, 3>>, 2> tris{
            {{{ia, ib, ic}, {ua, ub, uc}}, {{ia, ic, id}, {ua, uc, ud}}}};
        for (auto [t, uv] : tris) {
          if (faces[f].reversed) {
            std::swap(t[1], t[2]);
            std::swap(uv[1], uv[2]);
          }
          // Indices are resolved per corner; a welded (collapsed) triangle is dropped.
          const int r0 = root(static_cast<int>(t[0])), r1 = root(static_cast<int>(t[1])),
                    r2 = root(static_cast<int>(t[2]));
          if (r0 == r1 || r1 == r2 || r0 == r2)
            continue;
          mesh.triangles.push_back({vid(t[0]), vid(t[1]), vid(t[2])});
          mesh.faceIds.push_back(static_cast<int>(f));
          mesh.triangleBounds.push_back(cb.bound > 0 ? std::nextafter(static_cast<float>(cb.bound), HUGE_VALF) : 0.0f);
          if (opt.cornerUV)
            mesh.cornerUV.push_back(uv);
        }
      }
  }
  mesh.vertices = std::move(verts);
  mesh.errorBound = bound;
  mesh.regionErrorBound = regional ? fineBound : bound;
  return mesh;
}

bool isPlanar(const NurbsSurface& surface) {
  return isPlanar(surface.homogeneous());
}

bool isClosedManifold(const TriangleMesh& m, std::string* why) {
  // Directed edges as sorted (a, b, triangle) keys: a sort instead of a
  // tree map (600 000 edges of a finely tessellated freeform: 100 ms in a
  // std::map). Messages name the same edge and triangle the map did.
  struct Directed {
    std::uint64_t key; ///< a << 32 | b, ordered as the pair (a, b)
    std::uint32_t triangle;
  };
  std::vector<Directed> edges;
  edges.reserve(3 * m.triangles.size());
  const auto keyOf = [](int a, int b) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) | static_cast<std::uint32_t>(b);
  };
  for (std::size_t t = 0; t < m.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k)
      edges.push_back(
          {keyOf(m.triangles[t][static_cast<std::size_t>(k)], m.triangles[t][static_cast<std::size_t>((k + 1) % 3)]),
           static_cast<std::uint32_t>(t)});
  std::sort(edges.begin(), edges.end(), [](const Directed& x, const Directed& y) {
    return x.key != y.key ? x.key < y.key : x.triangle < y.triangle;
  });
  // An edge used twice in one direction: reported at the first triangle
  // (in mesh order) that reuses an edge, as a scan in that order would.
  std::optional<Directed> twice;
  for (std::size_t i = 1; i < edges.size(); ++i)
    if (edges[i].key == edges[i - 1].key && (!twice || edges[i].triangle < twice->triangle))
      twice = edges[i];
  const auto edgeName = [](std::uint64_t key) {
    return std::to_string(static_cast<int>(key >> 32)) + "-" + std::to_string(static_cast<int>(key & 0xffffffffU));
  };
  if (twice) {
    if (why)
      *why = "edge " + edgeName(twice->key) + " is used twice in the same direction (triangle " +
             std::to_string(twice->triangle) + ")";
    return false;
  }
  for (const auto& e : edges) {
    const std::uint64_t reverse = (e.key << 32) | (e.key >> 32);
    const auto it = std::lower_bound(edges.begin(), edges.end(), reverse,
                                     [](const Directed& x, std::uint64_t k) { return x.key < k; });
    if (it == edges.end() || it->key != reverse) {
      if (why)
        *why = "edge " + edgeName(e.key) + " has no opposite triangle (the mesh is open there)";
      return false;
    }
  }
  return !m.triangles.empty();
}

double meshArea(const TriangleMesh& m) {
  double a = 0;
  for (const auto& t : m.triangles)
    a += 0.5 * (m.vertices[static_cast<std::size_t>(t[1])] - m.vertices[static_cast<std::size_t>(t[0])])
                   .cross(m.vertices[static_cast<std::size_t>(t[2])] - m.vertices[static_cast<std::size_t>(t[0])])
                   .norm();
  return a;
}

double meshVolume(const TriangleMesh& m) {
  Vec3 c = Vec3::Zero();
  for (const auto& v : m.vertices)
    c += v;
  if (!m.vertices.empty())
    c /= static_cast<double>(m.vertices.size());
  double v = 0;
  for (const auto& t : m.triangles)
    v +=
        (m.vertices[static_cast<std::size_t>(t[0])] - c)
            .dot(
                (m.vertices[static_cast<std::size_t>(t[1])] - c).cross(m.vertices[static_cast<std::size_t>(t[2])] - c));
  return v / 6.0;
}

double windingNumber(const TriangleMesh& m, const Vec3& p) {
  // Sum of signed solid angles (Van Oosterom & Strackee 1983) over 4π.
  double total = 0;
  for (const auto& t : m.triangles) {
    const Vec3 a = m.vertices[static_cast<std::size_t>(t[0])] - p, b = m.vertices[static_cast<std::size_t>(t[1])] - p,
               c = m.vertices[static_cast<std::size_t>(t[2])] - p;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double num = a.dot(b.cross(c));
    const double den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    total += 2.0 * std::atan2(num, den);
  }
  return total / (4.0 * 3.14159265358979323846);
}

bool containsPoint(const TriangleMesh& m, const Vec3& p) {
  return windingNumber(m, p) > 0.5;
}

std::optional<RayHit> intersectRay(const Brep& brep, const TriangleMesh& m, const Vec3& origin, const Vec3& dirIn) {
  if (!dirIn.allFinite() || dirIn.norm() == 0)
    throw InputError("direction", "ray direction must be a finite non-zero vector");
  if (!origin.allFinite())
    throw InputError("origin", "ray origin must be finite");
  const Vec3 d = dirIn.normalized();
  double bestT = std::numeric_limits<double>::infinity();
  std::size_t best = 0;
  double bu = 0, bv = 0;
  for (std::size_t i = 0; i < m.triangles.size(); ++i) {
    // Möller-Trumbore.
    const Vec3& A = m.vertices[static_cast<std::size_t>(m.triangles[i][0])];
    const Vec3& B = m.vertices[static_cast<std::size_t>(m.triangles[i][1])];
    const Vec3& C = m.vertices[static_cast<std::size_t>(m.triangles[i][2])];
    const Vec3 e1 = B - A, e2 = C - A, pv = d.cross(e2);
    const double det = e1.dot(pv);
    if (std::abs(det) < 1e-300)
      continue;
    const Vec3 tv = origin - A;
    const double u = tv.dot(pv) / det;
    if (u < -1e-12 || u > 1 + 1e-12)
      continue;
    const Vec3 qv = tv.cross(e1);
    const double v = d.dot(qv) / det;
    if (v < -1e-12 || u + v > 1 + 1e-12)
      continue;
    const double t = e2.dot(qv) / det;
    if (t >= 0 && t < bestT) {
      bestT = t;
      best = i;
      bu = u;
      bv = v;
    }
  }
  if (!std::isfinite(bestT))
    return std::nullopt;
  RayHit hit;
  hit.face = m.faceIds[best];
  const auto& uv = m.cornerUV[best];
  Vec2 st = (1 - bu - bv) * uv[0] + bu * uv[1] + bv * uv[2];
  hit.t = bestT;
  hit.point = origin + bestT * d;
  hit.u = st.x();
  hit.v = st.y();
  // Newton on S(u, v) - (o + t d) = 0 from the mesh hit.
  const NurbsSurface& S = brep.faces()[static_cast<std::size_t>(hit.face)].surface;
  double u = st.x(), v = st.y(), t = bestT;
  const double scale = std::max(1.0, brep.controlBounds().diagonal());
  hit.refined = detail::lineSurfaceNewton(S, origin, d, u, v, t, 30, scale) && t >= 0;
  if (hit.refined && std::abs(t - bestT) <= 10 * m.errorBound + 1e-9 * scale) {
    hit.t = t;
    hit.u = u;
    hit.v = v;
    hit.point = S.point(u, v);
  } else {
    hit.refined = false;
  }
  return hit;
}

SegmentsClosest closestPointsOnSegments(const Vec3& p1, const Vec3& q1, const Vec3& p2, const Vec3& q2) {
  const Vec3 d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  SegmentsClosest out;
  double& s = out.s;
  double& t = out.t;
  if (a <= 0 && e <= 0) {
    out.onFirst = p1;
    out.onSecond = p2;
    return out;
  }
  if (a <= 0) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= 0) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 0 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  out.onFirst = p1 + d1 * s;
  out.onSecond = p2 + d2 * t;
  return out;
}

Vec3 closestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0)
    return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3)
    return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0)
    return a + (d1 / (d1 - d3)) * ab;
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6)
    return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0)
    return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double den = 1.0 / (va + vb + vc);
  return a + ab * (vb * den) + ac * (vc * den);
}

double distanceToMesh(const TriangleMesh& m, const Vec3& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& t : m.triangles) {
    const Vec3 q =
        closestPointOnTriangle(p, m.vertices[static_cast<std::size_t>(t[0])],
                               m.vertices[static_cast<std::size_t>(t[1])], m.vertices[static_cast<std::size_t>(t[2])]);
    best = std::min(best, (q - p).norm());
  }
  return best;
}

} // namespace semform::nurbs
