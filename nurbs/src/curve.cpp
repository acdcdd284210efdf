#include "semform/nurbs/curve.h"

#include "basis_fixed_internal.h"
#include "control_point_internal.h"
#include "fit_internal.h"
#include "semform/nurbs/basis.h"
#include "semform/nurbs/error.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string>

namespace semform::nurbs {

namespace {
std::string indexed(const char* item, std::size_t i) {
  return std::string(item) + "[" + std::to_string(i) + "]";
}
} // namespace

double binomial(int n, int k) {
  if (k < 0 || k > n)
    return 0.0;
  double r = 1.0;
  for (int i = 1; i <= k; ++i)
    r = r * (n - k + i) / i;
  return r;
}

NurbsCurve::NurbsCurve(int degree, std::vector<double> knots, std::vector<Vec3> pts, std::vector<double> weights) {
  knots_ = KnotVector(std::move(knots), degree);
  knots_.checkControlPointCount(pts.size());
  if (!weights.empty() && weights.size() != pts.size())
    throw InputError("weights", "expected " + std::to_string(pts.size()) + " weights (one per control point), got " +
                                    std::to_string(weights.size()));
  cw_.resize(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    detail::checkControlPoint(
        pts[i], w, [&] { return indexed("control_points", i); }, [&] { return indexed("weights", i); });
    cw_[i] << w * pts[i], w;
  }
  validate("control_points");
}

NurbsCurve::NurbsCurve(KnotVector knots, std::vector<Vec4> homogeneous)
    : knots_(std::move(knots)), cw_(std::move(homogeneous)) {
  knots_.checkControlPointCount(cw_.size());
  for (std::size_t i = 0; i < cw_.size(); ++i) {
    if (!cw_[i].allFinite())
      throw InputError(indexed("control_points", i), "coordinate is not a finite number");
    if (!(cw_[i].w() > 0))
      throw InputError(indexed("weights", i), "weight must be positive (got " + formatNumber(cw_[i].w()) + ")");
  }
  validate("control_points");
}

void NurbsCurve::validate(const char* pointsItem) {
  rational_ = false;
  for (const auto& c : cw_)
    if (c.w() != cw_[0].w())
      rational_ = true;
  const Vec3 p0 = controlPoint(0);
  double spread = 0;
  for (std::size_t i = 1; i < cw_.size(); ++i)
    spread = std::max(spread, (controlPoint(i) - p0).norm());
  const double size = std::max(1.0, p0.cwiseAbs().maxCoeff());
  if (spread <= 1e-14 * size)
    throw InputError(pointsItem, "all control points coincide: the curve degenerates to a single point");
}

std::vector<Vec3> NurbsCurve::controlPoints() const {
  std::vector<Vec3> out(cw_.size());
  for (std::size_t i = 0; i < cw_.size(); ++i)
    out[i] = controlPoint(i);
  return out;
}

std::vector<double> NurbsCurve::weights() const {
  std::vector<double> out(cw_.size());
  for (std::size_t i = 0; i < cw_.size(); ++i)
    out[i] = cw_[i].w();
  return out;
}

void NurbsCurve::checkParameter(double u, const char* item) const {
  if (!std::isfinite(u))
    throw InputError(item, "parameter is not a finite number");
  if (!knots_.inDomain(u))
    throw InputError(item, "parameter " + formatNumber(u) + " is outside the knot domain [" +
                               formatNumber(domainStart()) + ", " + formatNumber(domainEnd()) + "]");
}

Vec4 NurbsCurve::homogeneousPoint(double u) const {
  SEMFORM_ASSERT(knots_.inDomain(u));
  const int p = degree();
  const int span = knots_.findSpan(u);
  double N[kMaxDegree + 1];
  Vec4 c = Vec4::Zero();
  const bool fixed = detail::withFixedDegree(p, [&]<int P>() {
    detail::basisFixed<P>(knots_.knots().data(), knots_.inverseDifferences(span), span, u, N);
    const Vec4* q = cw_.data() + (span - P);
    for (int j = 0; j <= P; ++j)
      c += N[j] * q[j];
  });
  if (fixed)
    return c;
  basisFunctions(knots_, span, u, N);
  for (int j = 0; j <= p; ++j)
    c += N[j] * cw_[static_cast<std::size_t>(span - p + j)];
  return c;
}

Vec3 NurbsCurve::point(double u) const {
  const Vec4 c = homogeneousPoint(u);
  return c.head<3>() / c.w();
}

void NurbsCurve::derivatives(double u, int order, Vec3* out) const {
  SEMFORM_ASSERT(knots_.inDomain(u) && order >= 0);
  // The NURBS Book A3.2 on the homogeneous points, then A4.2 for the
  // rational quotient rule.
  const int p = degree();
  const int span = knots_.findSpan(u);
  std::vector<double> nd(static_cast<std::size_t>((order + 1) * (p + 1)));
  basisFunctionDerivatives(knots_, span, u, order, nd.data());
  std::vector<Vec4> A(static_cast<std::size_t>(order + 1), Vec4::Zero());
  for (int k = 0; k <= order; ++k)
    for (int j = 0; j <= p; ++j)
      A[static_cast<std::size_t>(k)] +=
          nd[static_cast<std::size_t>(k * (p + 1) + j)] * cw_[static_cast<std::size_t>(span - p + j)];
  for (int k = 0; k <= order; ++k) {
    Vec3 v = A[static_cast<std::size_t>(k)].head<3>();
    for (int i = 1; i <= k; ++i)
      v -= binomial(k, i) * A[static_cast<std::size_t>(i)].w() * out[k - i];
    out[k] = v / A[0].w();
  }
}

std::vector<Vec3> NurbsCurve::derivatives(double u, int order) const {
  std::vector<Vec3> out(static_cast<std::size_t>(order + 1));
  derivatives(u, order, out.data());
  return out;
}

Vec3 NurbsCurve::tangent(double u) const {
  Vec3 d[2];
  derivatives(u, 1, d);
  const double n = d[1].norm();
  return n > 0 ? Vec3(d[1] / n) : Vec3::Zero();
}

double NurbsCurve::curvature(double u) const {
  Vec3 d[3];
  derivatives(u, 2, d);
  const double s = d[1].norm();
  if (s == 0)
    return 0.0;
  return d[1].cross(d[2]).norm() / (s * s * s);
}

Vec3 NurbsCurve::curvatureVector(double u) const {
  Vec3 d[3];
  derivatives(u, 2, d);
  const double s2 = d[1].squaredNorm();
  if (s2 == 0)
    return Vec3::Zero();
  return d[1].cross(d[2]).cross(d[1]) / (s2 * s2);
}

double NurbsCurve::torsion(double u) const {
  Vec3 d[4];
  derivatives(u, 3, d);
  const Vec3 b = d[1].cross(d[2]);
  const double b2 = b.squaredNorm();
  if (b2 <= 1e-300)
    return 0.0;
  return b.dot(d[3]) / b2;
}

// ---------------------------------------------------------------------------
// Arc length
// ---------------------------------------------------------------------------

namespace {
double glSpeed(const NurbsCurve& c, double a, double b) {
  const double h = 0.5 * (b - a), m = 0.5 * (a + b);
  double s = 0;
  Vec3 d[2];
  const double* x = detail::GaussLegendre16::nodes();
  const double* w = detail::GaussLegendre16::weights();
  for (int i = 0; i < 16; ++i) {
    c.derivatives(m + h * x[i], 1, d);
    s += w[i] * d[1].norm();
  }
  return s * h;
}

double adaptiveLength(const NurbsCurve& c, double a, double b, double whole, double tol, int depth) {
  const double m = 0.5 * (a + b);
  const double left = glSpeed(c, a, m), right = glSpeed(c, m, b);
  if (depth >= 24 || std::abs(left + right - whole) <= tol)
    return left + right;
  return adaptiveLength(c, a, m, left, 0.5 * tol, depth + 1) + adaptiveLength(c, m, b, right, 0.5 * tol, depth + 1);
}
} // namespace

double NurbsCurve::arcLength(double a, double b, double relTol) const {
  checkParameter(a, "a");
  checkParameter(b, "b");
  if (a == b)
    return 0.0;
  if (a > b)
    std::swap(a, b);
  // Polygon length bounds the curve length from above; use it to scale the
  // absolute tolerance.
  double poly = 0;
  for (std::size_t i = 1; i < cw_.size(); ++i)
    poly += (controlPoint(i) - controlPoint(i - 1)).norm();
  const double tol = relTol * std::max(poly, 1e-300);
  double total = 0;
  const auto ks = knots_.distinctInDomain();
  for (std::size_t i = 0; i + 1 < ks.size(); ++i) {
    const double s = std::max(a, ks[i]), e = std::min(b, ks[i + 1]);
    if (e <= s)
      continue;
    total += adaptiveLength(*this, s, e, glSpeed(*this, s, e), tol, 0);
  }
  return total;
}

// ---------------------------------------------------------------------------
// Closest point
// ---------------------------------------------------------------------------

CurveClosestPoint NurbsCurve::closestPoint(const Vec3& p) const {
  const double a = domainStart(), b = domainEnd();
  const auto ks = knots_.distinctInDomain();
  const int perSpan = std::max(8, 3 * (degree() + 1));
  // Candidate starts: the best samples.
  std::vector<std::pair<double, double>> samples; // (distance^2, u)
  for (std::size_t i = 0; i + 1 < ks.size(); ++i)
    for (int s = 0; s <= perSpan; ++s) {
      const double u = ks[i] + (ks[i + 1] - ks[i]) * s / perSpan;
      samples.emplace_back((point(u) - p).squaredNorm(), u);
    }
  const std::size_t nStart = std::min<std::size_t>(4, samples.size());
  std::partial_sort(samples.begin(), samples.begin() + static_cast<std::ptrdiff_t>(nStart), samples.end());
  CurveClosestPoint best;
  best.distance = std::numeric_limits<double>::infinity();
  for (std::size_t c = 0; c < nStart; ++c) {
    double u = samples[c].second;
    for (int it = 0; it < 50; ++it) {
      Vec3 d[3];
      derivatives(u, 2, d);
      const Vec3 r = d[0] - p;
      const double f = d[1].dot(r);
      const double df = d[2].dot(r) + d[1].squaredNorm();
      if (df <= 0)
        break; // not a minimum direction; keep the sample
      double un = std::clamp(u - f / df, a, b);
      if (std::abs(un - u) <= 1e-15 * std::max(1.0, std::abs(b - a))) {
        u = un;
        break;
      }
      u = un;
    }
    const Vec3 q = point(u);
    const double dist = (q - p).norm();
    if (dist < best.distance)
      best = {u, q, dist};
    const double ds = std::sqrt(samples[c].first);
    if (ds < best.distance)
      best = {samples[c].second, point(samples[c].second), ds};
  }
  return best;
}

// ---------------------------------------------------------------------------
// Knot insertion, refinement, splitting
// ---------------------------------------------------------------------------

NurbsCurve NurbsCurve::withKnotInserted(double u, int r) const {
  checkParameter(u, "knot");
  if (r < 0)
    throw InputError("times", "cannot insert a knot a negative number of times");
  if (r == 0)
    return *this;
  const int s = knots_.multiplicity(u);
  if (s + r > degree())
    throw InputError("knot", "inserting " + formatNumber(u) + " " + std::to_string(r) +
                                 " time(s) would make its multiplicity " + std::to_string(s + r) +
                                 " exceed the degree " + std::to_string(degree()));
  return refined(std::vector<double>(static_cast<std::size_t>(r), u));
}

NurbsCurve NurbsCurve::refined(const std::vector<double>& X) const {
  if (X.empty())
    return *this;
  for (std::size_t i = 0; i < X.size(); ++i) {
    checkParameter(X[i], "knots_to_insert");
    if (i > 0 && X[i] < X[i - 1])
      throw InputError(indexed("knots_to_insert", i), "knots to insert must be sorted");
  }
  std::vector<double> Ubar;
  std::vector<Vec4> Q;
  detail::refineKnots(knots_.knots(), degree(), cw_, X, Ubar, Q);
  return NurbsCurve(KnotVector(std::move(Ubar), degree()), std::move(Q));
}

namespace {
/// Curve with knot u raised to multiplicity >= p.
NurbsCurve saturate(const NurbsCurve& c, double u) {
  const int s = c.knotVector().multiplicity(u);
  return s >= c.degree() ? c : c.withKnotInserted(u, c.degree() - s);
}

/// The piece left of u on a curve where u has multiplicity >= p.
NurbsCurve leftOf(const NurbsCurve& c, double u) {
  const int p = c.degree();
  const auto& U = c.knots();
  const auto first = static_cast<std::size_t>(std::find(U.begin(), U.end(), u) - U.begin());
  std::vector<double> k(U.begin(), U.begin() + static_cast<std::ptrdiff_t>(first + static_cast<std::size_t>(p)));
  k.push_back(u);
  std::vector<Vec4> P(c.homogeneous().begin(), c.homogeneous().begin() + static_cast<std::ptrdiff_t>(first));
  return NurbsCurve(KnotVector(std::move(k), p), std::move(P));
}

/// The piece right of u on a curve where u has multiplicity >= p.
NurbsCurve rightOf(const NurbsCurve& c, double u) {
  const int p = c.degree();
  const auto& U = c.knots();
  const auto last = static_cast<std::size_t>(std::find(U.rbegin(), U.rend(), u).base() - U.begin()) - 1;
  std::vector<double> k{u};
  k.insert(k.end(), U.begin() + static_cast<std::ptrdiff_t>(last - static_cast<std::size_t>(p) + 1), U.end());
  std::vector<Vec4> P(c.homogeneous().begin() + static_cast<std::ptrdiff_t>(last - static_cast<std::size_t>(p)),
                      c.homogeneous().end());
  return NurbsCurve(KnotVector(std::move(k), p), std::move(P));
}
} // namespace

std::pair<NurbsCurve, NurbsCurve> NurbsCurve::split(double u) const {
  checkParameter(u, "split");
  if (!(u > domainStart() && u < domainEnd()))
    throw InputError("split", "split parameter " + formatNumber(u) + " must lie strictly inside the domain");
  const NurbsCurve c = saturate(clamped(), u);
  return {leftOf(c, u), rightOf(c, u)};
}

NurbsCurve NurbsCurve::segment(double a, double b) const {
  checkParameter(a, "a");
  checkParameter(b, "b");
  if (!(a < b))
    throw InputError("segment", "segment needs a < b");
  NurbsCurve c = saturate(*this, a);
  c = rightOf(c, a);
  c = saturate(c, b);
  return leftOf(c, b);
}

NurbsCurve NurbsCurve::clamped() const {
  if (knots_.isClamped())
    return *this;
  return segment(domainStart(), domainEnd());
}

NurbsCurve NurbsCurve::reversed() const {
  const auto& U = knots_.knots();
  const double s = domainStart() + domainEnd();
  std::vector<double> k(U.size());
  for (std::size_t i = 0; i < U.size(); ++i)
    k[i] = s - U[U.size() - 1 - i];
  std::vector<Vec4> P(cw_.rbegin(), cw_.rend());
  return NurbsCurve(KnotVector(std::move(k), degree()), std::move(P));
}

NurbsCurve NurbsCurve::reparameterised(double a, double b) const {
  if (!(std::isfinite(a) && std::isfinite(b) && a < b))
    throw InputError("domain", "a reparameterisation needs a finite a < b");
  return NurbsCurve(knots_.reparameterised(a, b), cw_);
}

NurbsCurve NurbsCurve::degreeElevated(int t) const {
  if (t < 0)
    throw InputError("degree", "degree elevation needs t >= 0");
  if (t == 0)
    return *this;
  const NurbsCurve c = clamped();
  const int p = c.degree() + t;
  if (p > kMaxDegree)
    throw InputError("degree", "elevated degree exceeds the maximum " + std::to_string(kMaxDegree));
  // The elevated curve lies exactly in the spline space of degree p whose
  // knots are the old ones with every distinct value's multiplicity raised by
  // t; collocating at that space's Greville abscissae recovers it exactly
  // (up to round-off) and is simpler to get right than A5.9.
  std::vector<double> k;
  const auto& U = c.knots();
  for (std::size_t i = 0; i < U.size();) {
    std::size_t j = i;
    while (j < U.size() && U[j] == U[i])
      ++j;
    for (std::size_t r = 0; r < j - i + static_cast<std::size_t>(t); ++r)
      k.push_back(U[i]);
    i = j;
  }
  KnotVector kv(std::move(k), p);
  const auto g = kv.greville();
  std::vector<Vec4> vals(g.size());
  for (std::size_t i = 0; i < g.size(); ++i)
    vals[i] = c.homogeneousPoint(g[i]);
  auto P = detail::solveCollocation(kv, g, vals, "degree");
  // Exact ends (interpolatory at clamped ends).
  P.front() = c.homogeneous().front();
  P.back() = c.homogeneous().back();
  return NurbsCurve(std::move(kv), std::move(P));
}

NurbsCurve NurbsCurve::transformed(const Eigen::Affine3d& T) const {
  std::vector<Vec4> P(cw_.size());
  for (std::size_t i = 0; i < cw_.size(); ++i) {
    const double w = cw_[i].w();
    P[i] << w * (T * controlPoint(i)), w;
  }
  return NurbsCurve(knots_, std::move(P));
}

bool NurbsCurve::isClosed(double tol) const {
  return (point(domainStart()) - point(domainEnd())).norm() <= tol;
}

Box3 NurbsCurve::controlBounds() const {
  Box3 b;
  for (std::size_t i = 0; i < cw_.size(); ++i)
    b.extend(controlPoint(i));
  return b;
}

} // namespace semform::nurbs
