#include "semform/nurbs/interpolation.h"

#include "fit_internal.h"
#include "semform/nurbs/basis.h"
#include "semform/nurbs/error.h"

#include <Eigen/Dense>
#include <cmath>
#include <string>

namespace semform::nurbs {

std::optional<Parameterisation> parameterisationNamed(std::string_view name) {
  if (name == "chord")
    return Parameterisation::Chord;
  if (name == "centripetal")
    return Parameterisation::Centripetal;
  if (name == "uniform")
    return Parameterisation::Uniform;
  return std::nullopt;
}

namespace {

std::string pointItem(std::size_t i) {
  return "points[" + std::to_string(i) + "]";
}

/// Normalised parameters t_0 = 0 < ... < t_{n-1} (< t_n = 1 when closing).
std::vector<double> parameters(const std::vector<Vec3>& Q, bool closing, Parameterisation kind) {
  const std::size_t n = Q.size();
  const std::size_t segs = closing ? n : n - 1;
  std::vector<double> d(segs);
  double total = 0;
  for (std::size_t i = 0; i < segs; ++i) {
    const double c = (Q[(i + 1) % n] - Q[i]).norm();
    d[i] = kind == Parameterisation::Centripetal ? std::sqrt(c) : kind == Parameterisation::Uniform ? 1.0 : c;
    total += d[i];
  }
  std::vector<double> t(segs + 1);
  t[0] = 0;
  for (std::size_t i = 1; i <= segs; ++i)
    t[i] = t[i - 1] + d[i - 1] / total;
  t[segs] = 1.0;
  return t;
}

/// The points' parameters: the explicit ones when given (checked), else by the kind.
std::vector<double> parameters(const std::vector<Vec3>& Q, bool closing, const InterpolationOptions& o) {
  if (o.parameters.empty())
    return parameters(Q, closing, o.parameterisation);
  const std::size_t want = Q.size() + (closing ? 1 : 0);
  if (o.parameters.size() != want)
    throw InputError("parameters", "expected " + std::to_string(want) + " parameters for " + std::to_string(Q.size()) +
                                       " points, got " + std::to_string(o.parameters.size()));
  if (o.parameters.front() != 0.0 || o.parameters.back() != 1.0)
    throw InputError("parameters", "parameters must run from 0 to 1");
  for (std::size_t i = 1; i < want; ++i)
    if (!(o.parameters[i] > o.parameters[i - 1]))
      throw InputError("parameters[" + std::to_string(i) + "]", "parameters must increase strictly");
  return o.parameters;
}

NurbsCurve interpolateOpen(const std::vector<Vec3>& Q, const InterpolationOptions& o) {
  const int p = o.degree;
  const std::size_t n = Q.size();
  const bool t0 = o.startTangent.has_value(), t1 = o.endTangent.has_value();
  const std::size_t N = n + (t0 ? 1 : 0) + (t1 ? 1 : 0); // unknown control points
  if (N < static_cast<std::size_t>(p) + 1)
    throw InputError("points", "degree " + std::to_string(p) + " interpolation needs at least " +
                                   std::to_string(p + 1 - (t0 ? 1 : 0) - (t1 ? 1 : 0)) + " points (got " +
                                   std::to_string(n) + "); give more points or a lower degree");
  const auto t = parameters(Q, false, o);
  double chord = 0;
  for (std::size_t i = 1; i < n; ++i)
    chord += (Q[i] - Q[i - 1]).norm();
  // Constraint list: one entry per unknown; a derivative entry repeats its parameter.
  struct Row {
    double u;
    bool derivative;
    Vec3 value;
  };
  std::vector<Row> rows;
  rows.push_back({0.0, false, Q[0]});
  if (t0)
    rows.push_back({0.0, true, o.startTangent->normalized() * chord});
  for (std::size_t i = 1; i + 1 < n; ++i)
    rows.push_back({t[i], false, Q[i]});
  if (t1)
    rows.push_back({1.0, true, o.endTangent->normalized() * chord});
  rows.push_back({1.0, false, Q[n - 1]});
  // Knots by averaging over the constraint parameters (eq. 9.8 / 9.22).
  std::vector<double> U(static_cast<std::size_t>(p + 1), 0.0);
  for (std::size_t j = 1; j + static_cast<std::size_t>(p) < N; ++j) {
    double s = 0;
    for (std::size_t i = j; i < j + static_cast<std::size_t>(p); ++i)
      s += rows[i].u;
    U.push_back(s / p);
  }
  U.insert(U.end(), static_cast<std::size_t>(p + 1), 1.0);
  const KnotVector kv(std::move(U), p);
  const int M = static_cast<int>(N);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(M, M);
  Eigen::MatrixXd B(M, 3);
  std::vector<double> ders(static_cast<std::size_t>(2 * (p + 1)));
  for (int r = 0; r < M; ++r) {
    const Row& row = rows[static_cast<std::size_t>(r)];
    const int span = kv.findSpan(row.u);
    basisFunctionDerivatives(kv, span, row.u, 1, ders.data());
    for (int j = 0; j <= p; ++j)
      A(r, span - p + j) = ders[static_cast<std::size_t>((row.derivative ? p + 1 : 0) + j)];
    B.row(r) = row.value.transpose();
  }
  Eigen::FullPivLU<Eigen::MatrixXd> lu(A);
  if (lu.rank() < M)
    throw InputError("points", "the interpolation system is singular for these points");
  const Eigen::MatrixXd X = lu.solve(B);
  std::vector<Vec4> P(N);
  for (int i = 0; i < M; ++i)
    P[static_cast<std::size_t>(i)] << X.row(i).transpose(), 1.0;
  // Exact end points.
  P.front().head<3>() = Q.front();
  P.back().head<3>() = Q.back();
  return NurbsCurve(kv, std::move(P));
}

NurbsCurve interpolateClosed(const std::vector<Vec3>& Q, const InterpolationOptions& o) {
  const int p = o.degree;
  const std::size_t n = Q.size();
  if (n < static_cast<std::size_t>(p) + 1)
    throw InputError("points", "a closed degree-" + std::to_string(p) + " curve needs at least " +
                                   std::to_string(p + 1) + " distinct points (got " + std::to_string(n) +
                                   "); give more points or a lower degree");
  const auto t = parameters(Q, true, o); // n + 1 values, t[n] = 1
  // One period of knots tau_0..tau_{n-1}; tau_{j+n} = tau_j + 1.
  std::vector<double> tau(n);
  for (std::size_t i = 0; i < n; ++i)
    tau[i] = (p % 2 == 1) ? t[i] : 0.5 * (t[i] + t[i + 1]);
  const auto tauAt = [&](long j) {
    const long nn = static_cast<long>(n);
    long q = j / nn, r = j % nn;
    if (r < 0) {
      r += nn;
      --q;
    }
    return tau[static_cast<std::size_t>(r)] + static_cast<double>(q);
  };
  // Two periods as an unclamped NURBS: control points k = 0..2n+p-1 hold
  // P_{k mod n}; knots u_k = tau_{k-p}; domain [tau_0, tau_0 + 2].
  const std::size_t count = 2 * n + static_cast<std::size_t>(p);
  std::vector<double> U(count + static_cast<std::size_t>(p) + 1);
  for (std::size_t k = 0; k < U.size(); ++k)
    U[k] = tauAt(static_cast<long>(k) - p);
  const KnotVector kv(U, p);
  const int nn = static_cast<int>(n);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(nn, nn);
  Eigen::MatrixXd B(nn, 3);
  double N[kMaxDegree + 1];
  for (int i = 0; i < nn; ++i) {
    double u = t[static_cast<std::size_t>(i)];
    if (u < tau[0])
      u += 1.0;
    const int span = kv.findSpan(u);
    basisFunctions(kv, span, u, N);
    for (int j = 0; j <= p; ++j)
      A(i, (span - p + j) % nn) += N[j];
    B.row(i) = Q[static_cast<std::size_t>(i)].transpose();
  }
  Eigen::FullPivLU<Eigen::MatrixXd> lu(A);
  if (lu.rank() < nn)
    throw InputError("points", "the closed interpolation system is singular for these points");
  const Eigen::MatrixXd X = lu.solve(B);
  std::vector<Vec4> P(count);
  for (std::size_t k = 0; k < count; ++k)
    P[k] << X.row(static_cast<int>(k % n)).transpose(), 1.0;
  const NurbsCurve periodic(kv, std::move(P));
  // Q_0 sits at parameter 1 (and 0, 2); cut one period [1, 2] in clamped form.
  NurbsCurve c = periodic.segment(1.0, 2.0).reparameterised(0.0, 1.0);
  return c;
}

} // namespace

namespace {

/// The points interpolation works on: a closed curve's repeated last point
/// dropped; at least two. `eps` gets the coincidence tolerance.
std::vector<Vec3> interpolationPoints(const std::vector<Vec3>& input, bool closed, double& eps) {
  std::vector<Vec3> Q = input;
  double size = 0;
  for (const auto& q : Q)
    size = std::max(size, q.cwiseAbs().maxCoeff());
  eps = 1e-12 * std::max(1.0, size);
  if (closed && Q.size() >= 2 && (Q.back() - Q.front()).norm() <= eps)
    Q.pop_back();
  if (Q.size() < 2)
    throw InputError("points", "interpolation needs at least 2 points (got " + std::to_string(Q.size()) + ")");
  return Q;
}

} // namespace

std::vector<double> interpolationParameters(const std::vector<Vec3>& points, bool closed, Parameterisation kind) {
  double eps = 0;
  return parameters(interpolationPoints(points, closed, eps), closed, kind);
}

NurbsCurve interpolate(const std::vector<Vec3>& input, const InterpolationOptions& o) {
  if (o.degree < 1 || o.degree > 5)
    throw InputError("degree", "interpolation degree must be 1 to 5 (got " + std::to_string(o.degree) + ")");
  for (std::size_t i = 0; i < input.size(); ++i)
    if (!input[i].allFinite())
      throw InputError(pointItem(i), "coordinate is not a finite number");
  double eps = 0;
  const std::vector<Vec3> Q = interpolationPoints(input, o.closed, eps);
  for (std::size_t i = 1; i < Q.size(); ++i)
    if ((Q[i] - Q[i - 1]).norm() <= eps)
      throw InputError(pointItem(i), "point coincides with the previous one; consecutive points must be distinct");
  for (const auto* tan : {&o.startTangent, &o.endTangent})
    if (tan->has_value()) {
      const char* item = tan == &o.startTangent ? "start_tangent" : "end_tangent";
      if (o.closed)
        throw InputError(item, "end tangents are only allowed on open curves");
      if (!(*tan)->allFinite() || (*tan)->norm() == 0)
        throw InputError(item, "tangent must be a finite non-zero vector");
    }
  return o.closed ? interpolateClosed(Q, o) : interpolateOpen(Q, o);
}

} // namespace semform::nurbs
