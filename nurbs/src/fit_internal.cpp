#include "fit_internal.h"

#include "semform/nurbs/basis.h"
#include "semform/nurbs/error.h"

#include <Eigen/Dense>
#include <cmath>
#include <string>

namespace semform::nurbs::detail {

std::vector<Vec4> solveCollocation(const KnotVector& kv, const std::vector<double>& params,
                                   const std::vector<Vec4>& values, const char* item) {
  const int n = static_cast<int>(kv.basisCount());
  SEMFORM_ASSERT(static_cast<int>(params.size()) == n && values.size() == params.size());
  const int p = kv.degree();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  Eigen::MatrixXd B(n, 4);
  double N[kMaxDegree + 1];
  for (int i = 0; i < n; ++i) {
    const double u = params[static_cast<std::size_t>(i)];
    const int span = kv.findSpan(u);
    basisFunctions(kv, span, u, N);
    for (int j = 0; j <= p; ++j)
      A(i, span - p + j) = N[j];
    B.row(i) = values[static_cast<std::size_t>(i)].transpose();
  }
  // Dense LU is ample for the sizes features use (tens to a few hundred
  // points); FullPivLU gives a reliable singularity test.
  Eigen::FullPivLU<Eigen::MatrixXd> lu(A);
  if (lu.rank() < n)
    throw InputError(item, "the interpolation system is singular (parameters and knots do not fit: " +
                               std::to_string(n - lu.rank()) + " dependent equation(s))");
  Eigen::MatrixXd X = lu.solve(B);
  if (!X.allFinite())
    throw InputError(item, "the interpolation system has no finite solution");
  std::vector<Vec4> out(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i)
    out[static_cast<std::size_t>(i)] = X.row(i).transpose();
  return out;
}

namespace {
// Nodes by Newton iteration on P_16 (full double precision, computed once).
struct GLTable {
  double x[16], w[16];
  GLTable() {
    const int n = 16;
    const double pi = 3.14159265358979323846;
    for (int i = 0; i < n; ++i) {
      double z = std::cos(pi * (i + 0.75) / (n + 0.5)), dp = 0;
      for (int it = 0; it < 100; ++it) {
        double p0 = 1, p1 = 0;
        for (int k = 1; k <= n; ++k) {
          const double p2 = p1;
          p1 = p0;
          p0 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p2) / k;
        }
        dp = n * (z * p0 - p1) / (z * z - 1.0);
        const double dz = p0 / dp;
        z -= dz;
        if (std::abs(dz) < 1e-17)
          break;
      }
      x[n - 1 - i] = z;
      w[n - 1 - i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
  }
};
const GLTable& glTable() {
  static const GLTable t;
  return t;
}
} // namespace

const double* GaussLegendre16::nodes() {
  return glTable().x;
}
const double* GaussLegendre16::weights() {
  return glTable().w;
}

} // namespace semform::nurbs::detail

namespace semform::nurbs::detail {

void refineKnots(const std::vector<double>& U, int p, const std::vector<Vec4>& Pw, const std::vector<double>& X,
                 std::vector<double>& Ubar, std::vector<Vec4>& Q) {
  // The NURBS Book A5.4.
  const KnotVector kv(U, p);
  const int n = static_cast<int>(Pw.size()) - 1;
  const int m = n + p + 1;
  const int r = static_cast<int>(X.size()) - 1;
  if (r < 0) {
    Ubar = U;
    Q = Pw;
    return;
  }
  const int a = kv.findSpan(X.front());
  const int b = kv.findSpan(X.back()) + 1;
  const auto Ui = [&](int i) { return U[static_cast<std::size_t>(i)]; };
  const auto at = [](auto& v, int i) -> auto& {
    return v[static_cast<std::size_t>(i)];
  };
  Q.assign(static_cast<std::size_t>(n + r + 2), Vec4::Zero());
  Ubar.assign(static_cast<std::size_t>(m + r + 2), 0.0);
  for (int j = 0; j <= a - p; ++j)
    at(Q, j) = at(Pw, j);
  for (int j = b - 1; j <= n; ++j)
    at(Q, j + r + 1) = at(Pw, j);
  for (int j = 0; j <= a; ++j)
    at(Ubar, j) = Ui(j);
  for (int j = b + p; j <= m; ++j)
    at(Ubar, j + r + 1) = Ui(j);
  int i = b + p - 1, k = b + p + r;
  for (int j = r; j >= 0; --j) {
    while (at(X, j) <= Ui(i) && i > a) {
      at(Q, k - p - 1) = at(Pw, i - p - 1);
      at(Ubar, k) = Ui(i);
      --k;
      --i;
    }
    at(Q, k - p - 1) = at(Q, k - p);
    for (int l = 1; l <= p; ++l) {
      const int ind = k - p + l;
      double alfa = at(Ubar, k + l) - at(X, j);
      if (alfa == 0.0)
        at(Q, ind - 1) = at(Q, ind);
      else {
        alfa = alfa / (at(Ubar, k + l) - Ui(i - p + l));
        at(Q, ind - 1) = alfa * at(Q, ind - 1) + (1.0 - alfa) * at(Q, ind);
      }
    }
    at(Ubar, k) = at(X, j);
    --k;
  }
}

} // namespace semform::nurbs::detail
