#include "semform/nurbs/surface.h"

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
std::string ij(const char* item, std::size_t i, std::size_t j) {
  return std::string(item) + "[" + std::to_string(i) + "][" + std::to_string(j) + "]";
}
std::string uvItem(const char* item, const std::string& sub) {
  return std::string(item) + sub;
}
} // namespace

NurbsSurface::NurbsSurface(int degreeU, int degreeV, std::vector<double> knotsU, std::vector<double> knotsV,
                           const std::vector<std::vector<Vec3>>& pts, const std::vector<std::vector<double>>& w) {
  try {
    ku_ = KnotVector(std::move(knotsU), degreeU);
  } catch (const InputError& e) {
    throw InputError(e.item() == "degree" ? "degree_u"
                                          : "knots_u" + e.item().substr(std::min<std::size_t>(5, e.item().size())),
                     e.message());
  }
  try {
    kv_ = KnotVector(std::move(knotsV), degreeV);
  } catch (const InputError& e) {
    throw InputError(e.item() == "degree" ? "degree_v"
                                          : "knots_v" + e.item().substr(std::min<std::size_t>(5, e.item().size())),
                     e.message());
  }
  const std::size_t nu = ku_.basisCount(), nv = kv_.basisCount();
  if (pts.size() != nu)
    throw InputError("control_points", "expected " + std::to_string(nu) +
                                           " rows along u (knots_u - degree_u - 1), got " + std::to_string(pts.size()));
  if (!w.empty() && w.size() != nu)
    throw InputError("weights", "expected " + std::to_string(nu) + " rows of weights, got " + std::to_string(w.size()));
  cw_.resize(nu * nv);
  for (std::size_t i = 0; i < nu; ++i) {
    if (pts[i].size() != nv)
      throw InputError(uvItem("control_points", "[" + std::to_string(i) + "]"),
                       "expected " + std::to_string(nv) + " points along v (knots_v - degree_v - 1), got " +
                           std::to_string(pts[i].size()));
    if (!w.empty() && w[i].size() != nv)
      throw InputError(uvItem("weights", "[" + std::to_string(i) + "]"),
                       "expected " + std::to_string(nv) + " weights, got " + std::to_string(w[i].size()));
    for (std::size_t j = 0; j < nv; ++j) {
      const double wt = w.empty() ? 1.0 : w[i][j];
      detail::checkControlPoint(
          pts[i][j], wt, [&] { return ij("control_points", i, j); }, [&] { return ij("weights", i, j); });
      cw_[i * nv + j] << wt * pts[i][j], wt;
    }
  }
  if (nu <= static_cast<std::size_t>(degreeU) || nv <= static_cast<std::size_t>(degreeV))
    throw InputError("control_points", "each direction needs more control points than its degree");
  validate();
}

NurbsSurface::NurbsSurface(KnotVector knotsU, KnotVector knotsV, std::vector<Vec4> cw)
    : ku_(std::move(knotsU)), kv_(std::move(knotsV)), cw_(std::move(cw)) {
  if (cw_.size() != ku_.basisCount() * kv_.basisCount())
    throw InputError("control_points", "expected " + std::to_string(ku_.basisCount()) + " x " +
                                           std::to_string(kv_.basisCount()) + " control points, got " +
                                           std::to_string(cw_.size()));
  for (std::size_t k = 0; k < cw_.size(); ++k) {
    if (!cw_[k].allFinite())
      throw InputError(ij("control_points", k / countV(), k % countV()), "coordinate is not a finite number");
    if (!(cw_[k].w() > 0))
      throw InputError(ij("weights", k / countV(), k % countV()), "weight must be positive");
  }
  validate();
}

void NurbsSurface::validate() {
  rational_ = false;
  for (const auto& c : cw_)
    if (c.w() != cw_[0].w())
      rational_ = true;
  const Vec3 p0 = controlPoint(0, 0);
  double spread = 0;
  for (std::size_t i = 0; i < countU(); ++i)
    for (std::size_t j = 0; j < countV(); ++j)
      spread = std::max(spread, (controlPoint(i, j) - p0).norm());
  if (spread <= 1e-14 * std::max(1.0, p0.cwiseAbs().maxCoeff()))
    throw InputError("control_points", "all control points coincide: the surface degenerates to a single point");
}

void NurbsSurface::checkParameters(double u, double v) const {
  if (!std::isfinite(u))
    throw InputError("u", "parameter is not a finite number");
  if (!std::isfinite(v))
    throw InputError("v", "parameter is not a finite number");
  if (!ku_.inDomain(u))
    throw InputError("u", "parameter " + formatNumber(u) + " is outside the knot domain [" + formatNumber(uStart()) +
                              ", " + formatNumber(uEnd()) + "]");
  if (!kv_.inDomain(v))
    throw InputError("v", "parameter " + formatNumber(v) + " is outside the knot domain [" + formatNumber(vStart()) +
                              ", " + formatNumber(vEnd()) + "]");
}

namespace {
/// Tensor-product evaluation with compile-time degrees (unrolled loops).
template <int P, int Q>
Vec4 evalFixed(const KnotVector& ku, const KnotVector& kv, const Vec4* cw, std::size_t nv, double u, double v) {
  const int su = ku.findSpan(u), sv = kv.findSpan(v);
  double Nu[P + 1], Nv[Q + 1];
  detail::basisFixed<P>(ku.knots().data(), ku.inverseDifferences(su), su, u, Nu);
  detail::basisFixed<Q>(kv.knots().data(), kv.inverseDifferences(sv), sv, v, Nv);
  Vec4 s = Vec4::Zero();
  for (int k = 0; k <= P; ++k) {
    const Vec4* row = cw + static_cast<std::size_t>(su - P + k) * nv + static_cast<std::size_t>(sv - Q);
    Vec4 t = Nv[0] * row[0];
    for (int l = 1; l <= Q; ++l)
      t += Nv[l] * row[l];
    s += Nu[k] * t;
  }
  return s;
}
} // namespace

Vec4 NurbsSurface::homogeneousPoint(double u, double v) const {
  SEMFORM_ASSERT(ku_.inDomain(u) && kv_.inDomain(v));
  const int p = degreeU(), q = degreeV();
  // Fast paths for the common equal degrees; the general loop otherwise.
  if (p == q && p <= 5) {
    Vec4 out;
    detail::withFixedDegree(p, [&]<int P>() { out = evalFixed<P, P>(ku_, kv_, cw_.data(), countV(), u, v); });
    return out;
  }
  const int su = ku_.findSpan(u), sv = kv_.findSpan(v);
  double Nu[kMaxDegree + 1], Nv[kMaxDegree + 1];
  basisFunctions(ku_, su, u, Nu);
  basisFunctions(kv_, sv, v, Nv);
  const std::size_t nv = countV();
  Vec4 s = Vec4::Zero();
  // The NURBS Book A4.3 (A3.5 on homogeneous points).
  for (int k = 0; k <= p; ++k) {
    const Vec4* row = &cw_[static_cast<std::size_t>(su - p + k) * nv + static_cast<std::size_t>(sv - q)];
    Vec4 t = Vec4::Zero();
    for (int l = 0; l <= q; ++l)
      t += Nv[l] * row[l];
    s += Nu[k] * t;
  }
  return s;
}

void NurbsSurface::evaluateGrid(const std::vector<double>& us, const std::vector<double>& vs, Vec3* out) const {
  for (std::size_t i = 0; i < us.size(); ++i)
    if (!std::isfinite(us[i]) || !ku_.inDomain(us[i]))
      throw InputError("us[" + std::to_string(i) + "]",
                       "parameter " + formatNumber(us[i]) + " is outside the knot domain");
  for (std::size_t j = 0; j < vs.size(); ++j)
    if (!std::isfinite(vs[j]) || !kv_.inDomain(vs[j]))
      throw InputError("vs[" + std::to_string(j) + "]",
                       "parameter " + formatNumber(vs[j]) + " is outside the knot domain");
  const int p = degreeU(), q = degreeV();
  const std::size_t nv = countV(), Q1 = static_cast<std::size_t>(q + 1);
  // v basis once per column.
  std::vector<int> spanV(vs.size());
  std::vector<double> basisV(vs.size() * Q1);
  for (std::size_t j = 0; j < vs.size(); ++j) {
    spanV[j] = kv_.findSpan(vs[j]);
    basisFunctions(kv_, spanV[j], vs[j], &basisV[j * Q1]);
  }
  std::vector<Vec4> iso(nv);
  double Nu[kMaxDegree + 1];
  for (std::size_t i = 0; i < us.size(); ++i) {
    const int su = ku_.findSpan(us[i]);
    basisFunctions(ku_, su, us[i], Nu);
    // The iso-curve at u = us[i]: control points Q_j = sum_k N_k(u) P_{su-p+k, j}.
    for (std::size_t j = 0; j < nv; ++j) {
      Vec4 c = Nu[0] * cw_[static_cast<std::size_t>(su - p) * nv + j];
      for (int k = 1; k <= p; ++k)
        c += Nu[k] * cw_[static_cast<std::size_t>(su - p + k) * nv + j];
      iso[j] = c;
    }
    Vec3* row = out + i * vs.size();
    for (std::size_t j = 0; j < vs.size(); ++j) {
      const double* N = &basisV[j * Q1];
      const Vec4* P = &iso[static_cast<std::size_t>(spanV[j] - q)];
      Vec4 c = N[0] * P[0];
      for (int l = 1; l <= q; ++l)
        c += N[l] * P[l];
      row[j] = c.head<3>() / c.w();
    }
  }
}

Vec3 NurbsSurface::point(double u, double v) const {
  const Vec4 s = homogeneousPoint(u, v);
  return s.head<3>() / s.w();
}

void NurbsSurface::derivatives(double u, double v, int d, Vec3* SKL) const {
  SEMFORM_ASSERT(ku_.inDomain(u) && kv_.inDomain(v) && d >= 0);
  // The NURBS Book A3.6 on homogeneous points, then A4.4.
  const int p = degreeU(), q = degreeV();
  const int su = ku_.findSpan(u), sv = kv_.findSpan(v);
  const int D = d + 1;
  std::vector<double> Nu(static_cast<std::size_t>(D * (p + 1))), Nv(static_cast<std::size_t>(D * (q + 1)));
  basisFunctionDerivatives(ku_, su, u, d, Nu.data());
  basisFunctionDerivatives(kv_, sv, v, d, Nv.data());
  const std::size_t nv = countV();
  std::vector<Vec4> A(static_cast<std::size_t>(D * D), Vec4::Zero());
  std::vector<Vec4> temp(static_cast<std::size_t>(q + 1));
  for (int k = 0; k <= d; ++k) {
    for (int s = 0; s <= q; ++s) {
      temp[static_cast<std::size_t>(s)] = Vec4::Zero();
      for (int r = 0; r <= p; ++r)
        temp[static_cast<std::size_t>(s)] +=
            Nu[static_cast<std::size_t>(k * (p + 1) + r)] *
            cw_[static_cast<std::size_t>(su - p + r) * nv + static_cast<std::size_t>(sv - q + s)];
    }
    for (int l = 0; l <= d - k; ++l) {
      Vec4 a = Vec4::Zero();
      for (int s = 0; s <= q; ++s)
        a += Nv[static_cast<std::size_t>(l * (q + 1) + s)] * temp[static_cast<std::size_t>(s)];
      A[static_cast<std::size_t>(k * D + l)] = a;
    }
  }
  for (int i = 0; i < D * D; ++i)
    SKL[i] = Vec3::Zero();
  const auto w = [&](int k, int l) { return A[static_cast<std::size_t>(k * D + l)].w(); };
  for (int k = 0; k <= d; ++k)
    for (int l = 0; l <= d - k; ++l) {
      Vec3 v2 = A[static_cast<std::size_t>(k * D + l)].head<3>();
      for (int j = 1; j <= l; ++j)
        v2 -= binomial(l, j) * w(0, j) * SKL[k * D + l - j];
      for (int i = 1; i <= k; ++i) {
        v2 -= binomial(k, i) * w(i, 0) * SKL[(k - i) * D + l];
        Vec3 v1 = Vec3::Zero();
        for (int j = 1; j <= l; ++j)
          v1 += binomial(l, j) * w(i, j) * SKL[(k - i) * D + l - j];
        v2 -= binomial(k, i) * v1;
      }
      SKL[k * D + l] = v2 / w(0, 0);
    }
}

Vec3 NurbsSurface::normal(double u, double v) const {
  Vec3 d[4];
  derivatives(u, v, 1, d);
  Vec3 n = d[2].cross(d[1]); // Su x Sv  (d[1] = Sv, d[2] = Su)
  const double len = std::max(d[1].norm(), d[2].norm());
  if (n.norm() > 1e-8 * len * len && len > 0)
    return n.normalized();
  // Degenerate point: step into the interior and take the limit direction.
  const double eu = 1e-6 * (uEnd() - uStart()), ev = 1e-6 * (vEnd() - vStart());
  const double uu = std::clamp(u + (u > 0.5 * (uStart() + uEnd()) ? -eu : eu), uStart(), uEnd());
  const double vv = std::clamp(v + (v > 0.5 * (vStart() + vEnd()) ? -ev : ev), vStart(), vEnd());
  derivatives(uu, vv, 1, d);
  n = d[2].cross(d[1]);
  return n.norm() > 0 ? Vec3(n.normalized()) : Vec3::Zero();
}

FundamentalForms NurbsSurface::fundamentalForms(double u, double v) const {
  Vec3 d[9];
  derivatives(u, v, 2, d);
  const Vec3& Su = d[3];
  const Vec3& Sv = d[1];
  const Vec3& Suu = d[6];
  const Vec3& Suv = d[4];
  const Vec3& Svv = d[2];
  const Vec3 n = normal(u, v);
  FundamentalForms f;
  f.E = Su.dot(Su);
  f.F = Su.dot(Sv);
  f.G = Sv.dot(Sv);
  f.L = Suu.dot(n);
  f.M = Suv.dot(n);
  f.N = Svv.dot(n);
  return f;
}

SurfaceCurvature NurbsSurface::curvature(double u, double v) const {
  Vec3 d[9];
  derivatives(u, v, 2, d);
  const Vec3& Su = d[3];
  const Vec3& Sv = d[1];
  const FundamentalForms f = fundamentalForms(u, v);
  SurfaceCurvature c;
  const double det = f.E * f.G - f.F * f.F;
  if (!(det > 0))
    return c; // degenerate parameterisation: curvature undefined here
  c.gaussian = (f.L * f.N - f.M * f.M) / det;
  c.mean = (f.E * f.N - 2 * f.F * f.M + f.G * f.L) / (2 * det);
  const double disc = std::sqrt(std::max(0.0, c.mean * c.mean - c.gaussian));
  c.k1 = c.mean + disc;
  c.k2 = c.mean - disc;
  // Principal directions: eigenvectors of the shape operator I^-1 II.
  Eigen::Matrix2d I, II;
  I << f.E, f.F, f.F, f.G;
  II << f.L, f.M, f.M, f.N;
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::Matrix2d> es(II, I);
  if (es.info() == Eigen::Success) {
    const Eigen::Vector2d a = es.eigenvectors().col(1), b = es.eigenvectors().col(0);
    c.dir1 = (a.x() * Su + a.y() * Sv).normalized();
    c.dir2 = (b.x() * Su + b.y() * Sv).normalized();
  }
  return c;
}

NurbsCurve NurbsSurface::isoCurveAtU(double u) const {
  checkParameters(u, vStart());
  const int p = degreeU();
  const int su = ku_.findSpan(u);
  double N[kMaxDegree + 1];
  basisFunctions(ku_, su, u, N);
  std::vector<Vec4> P(countV(), Vec4::Zero());
  for (std::size_t j = 0; j < countV(); ++j)
    for (int k = 0; k <= p; ++k)
      P[j] += N[k] * homogeneous(static_cast<std::size_t>(su - p + k), j);
  return NurbsCurve(kv_, std::move(P));
}

NurbsCurve NurbsSurface::isoCurveAtV(double v) const {
  checkParameters(uStart(), v);
  const int q = degreeV();
  const int sv = kv_.findSpan(v);
  double N[kMaxDegree + 1];
  basisFunctions(kv_, sv, v, N);
  std::vector<Vec4> P(countU(), Vec4::Zero());
  for (std::size_t i = 0; i < countU(); ++i)
    for (int l = 0; l <= q; ++l)
      P[i] += N[l] * homogeneous(i, static_cast<std::size_t>(sv - q + l));
  return NurbsCurve(ku_, std::move(P));
}

SurfaceClosestPoint NurbsSurface::closestPoint(const Vec3& p) const {
  const auto ksu = ku_.distinctInDomain(), ksv = kv_.distinctInDomain();
  const std::size_t spansU = ksu.size() - 1, spansV = ksv.size() - 1;
  // Samples per span, capped so huge surfaces stay affordable (~16k samples).
  const int perU =
      static_cast<int>(std::clamp<std::size_t>(128 / spansU, 4, static_cast<std::size_t>(4 * degreeU() + 8)));
  const int perV =
      static_cast<int>(std::clamp<std::size_t>(128 / spansV, 4, static_cast<std::size_t>(4 * degreeV() + 8)));
  std::vector<std::pair<double, Vec2>> samples;
  for (std::size_t a = 0; a < spansU; ++a)
    for (int s = (a == 0 ? 0 : 1); s <= perU; ++s) {
      const double u = ksu[a] + (ksu[a + 1] - ksu[a]) * s / perU;
      for (std::size_t b = 0; b < spansV; ++b)
        for (int t = (b == 0 ? 0 : 1); t <= perV; ++t) {
          const double v = ksv[b] + (ksv[b + 1] - ksv[b]) * t / perV;
          samples.emplace_back((point(u, v) - p).squaredNorm(), Vec2(u, v));
        }
    }
  std::sort(samples.begin(), samples.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  // Start from up to eight samples that are distinct in space: a collapsed
  // side (a pole) gives many samples at one point where Newton cannot move.
  const double sep = 1e-9 * std::max(1.0, controlBounds().diagonal());
  std::vector<std::pair<double, Vec2>> starts;
  std::vector<Vec3> startPts;
  for (const auto& smp : samples) {
    const Vec3 q = point(smp.second.x(), smp.second.y());
    bool distinct = true;
    for (const auto& o : startPts)
      distinct = distinct && (o - q).norm() > sep;
    if (!distinct)
      continue;
    starts.push_back(smp);
    startPts.push_back(q);
    if (starts.size() == 8)
      break;
  }
  samples = std::move(starts);
  const std::size_t nStart = samples.size();
  SurfaceClosestPoint best;
  best.distance = std::numeric_limits<double>::infinity();
  for (std::size_t c = 0; c < nStart; ++c) {
    const SurfaceClosestPoint r = descend(p, samples[c].second.x(), samples[c].second.y(), samples[c].first);
    if (r.distance < best.distance)
      best = r;
  }
  return best;
}

SurfaceClosestPoint NurbsSurface::closestPointFrom(const Vec3& p, double u, double v) const {
  u = std::clamp(u, uStart(), uEnd());
  v = std::clamp(v, vStart(), vEnd());
  return descend(p, u, v, (point(u, v) - p).squaredNorm());
}

SurfaceClosestPoint NurbsSurface::descend(const Vec3& p, double u, double v, double dist2) const {
  Vec3 d[9];
  // Damped Newton (Levenberg-Marquardt) on f = ½|S - p|², clamped to the
  // domain, accepting only steps that reduce the distance: robust near
  // collapsed sides, where plain Newton is singular.
  double lambda = 0;
  for (int it = 0; it < 200; ++it) {
    derivatives(u, v, 2, d);
    const Vec3 r = d[0] - p;
    const Vec3 &Su = d[3], &Sv = d[1], &Suu = d[6], &Suv = d[4], &Svv = d[2];
    const Eigen::Vector2d g(r.dot(Su), r.dot(Sv));
    Eigen::Matrix2d H;
    H << Su.dot(Su) + r.dot(Suu), Su.dot(Sv) + r.dot(Suv), Su.dot(Sv) + r.dot(Suv), Sv.dot(Sv) + r.dot(Svv);
    Eigen::Matrix2d GN;
    GN << Su.dot(Su), Su.dot(Sv), Su.dot(Sv), Sv.dot(Sv);
    // Full Hessian where it is positive definite, Gauss-Newton otherwise.
    const Eigen::Matrix2d M = (H.determinant() > 0 && H(0, 0) > 0) ? H : GN;
    const double scaleM = std::max(M.trace(), 1e-300);
    bool accepted = false;
    for (int tries = 0; tries < 30 && !accepted; ++tries) {
      Eigen::Matrix2d A = M + lambda * scaleM * Eigen::Matrix2d::Identity();
      const double det = A.determinant();
      if (!(std::abs(det) > 1e-300)) {
        lambda = std::max(1e-6, lambda * 10);
        continue;
      }
      const Eigen::Vector2d step = A.inverse() * g;
      const double un = std::clamp(u - step.x(), uStart(), uEnd());
      const double vn = std::clamp(v - step.y(), vStart(), vEnd());
      const double nd2 = (point(un, vn) - p).squaredNorm();
      if (nd2 <= dist2) {
        accepted = true;
        const bool tiny =
            std::abs(un - u) <= 1e-15 * (uEnd() - uStart()) && std::abs(vn - v) <= 1e-15 * (vEnd() - vStart());
        u = un;
        v = vn;
        const bool stalled = dist2 - nd2 <= 1e-30 + 1e-16 * dist2;
        dist2 = nd2;
        lambda *= 0.25;
        if (tiny || stalled)
          it = 1000; // converged
      } else {
        lambda = std::max(1e-6, lambda * 8);
      }
    }
    if (!accepted)
      break;
  }
  const Vec3 q = point(u, v);
  return {u, v, q, (q - p).norm()};
}

NurbsSurface NurbsSurface::refinedU(const std::vector<double>& X) const {
  if (X.empty())
    return *this;
  for (double x : X)
    checkParameters(x, vStart());
  if (!std::is_sorted(X.begin(), X.end()))
    throw InputError("knots_to_insert", "knots to insert must be sorted");
  const std::size_t nu = countU(), nv = countV();
  std::vector<double> Ubar;
  std::vector<Vec4> out;
  std::vector<Vec4> col(nu), Q;
  for (std::size_t j = 0; j < nv; ++j) {
    for (std::size_t i = 0; i < nu; ++i)
      col[i] = homogeneous(i, j);
    detail::refineKnots(ku_.knots(), degreeU(), col, X, Ubar, Q);
    if (out.empty())
      out.resize(Q.size() * nv);
    for (std::size_t i = 0; i < Q.size(); ++i)
      out[i * nv + j] = Q[i];
  }
  return NurbsSurface(KnotVector(Ubar, degreeU()), kv_, std::move(out));
}

NurbsSurface NurbsSurface::refinedV(const std::vector<double>& X) const {
  return transposed().refinedU(X).transposed();
}

NurbsSurface NurbsSurface::transposed() const {
  const std::size_t nu = countU(), nv = countV();
  std::vector<Vec4> out(cw_.size());
  for (std::size_t i = 0; i < nu; ++i)
    for (std::size_t j = 0; j < nv; ++j)
      out[j * nu + i] = cw_[i * nv + j];
  return NurbsSurface(kv_, ku_, std::move(out));
}

NurbsSurface NurbsSurface::reversedU() const {
  const auto& U = ku_.knots();
  const double s = uStart() + uEnd();
  std::vector<double> k(U.size());
  for (std::size_t i = 0; i < U.size(); ++i)
    k[i] = s - U[U.size() - 1 - i];
  const std::size_t nu = countU(), nv = countV();
  std::vector<Vec4> out(cw_.size());
  for (std::size_t i = 0; i < nu; ++i)
    for (std::size_t j = 0; j < nv; ++j)
      out[i * nv + j] = cw_[(nu - 1 - i) * nv + j];
  return NurbsSurface(KnotVector(std::move(k), degreeU()), kv_, std::move(out));
}

NurbsSurface NurbsSurface::reversedV() const {
  return transposed().reversedU().transposed();
}

NurbsSurface NurbsSurface::reparameterised(double u0, double u1, double v0, double v1) const {
  return NurbsSurface(ku_.reparameterised(u0, u1), kv_.reparameterised(v0, v1), cw_);
}

NurbsSurface NurbsSurface::transformed(const Eigen::Affine3d& T) const {
  std::vector<Vec4> out(cw_.size());
  for (std::size_t k = 0; k < cw_.size(); ++k) {
    const double w = cw_[k].w();
    out[k] << w * (T * Vec3(cw_[k].head<3>() / w)), w;
  }
  return NurbsSurface(ku_, kv_, std::move(out));
}

Box3 NurbsSurface::controlBounds() const {
  Box3 b;
  for (const auto& c : cw_)
    b.extend(c.head<3>() / c.w());
  return b;
}

} // namespace semform::nurbs
