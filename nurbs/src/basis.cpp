#include "semform/nurbs/basis.h"

#include "basis_fixed_internal.h"
#include "semform/nurbs/types.h"

#include <algorithm>

namespace semform::nurbs {

void basisFunctions(const KnotVector& kv, int span, double u, double* N) {
  // The NURBS Book A2.2 (with precomputed reciprocal knot differences).
  const int p = kv.degree();
  const double* U = kv.knots().data();
  const double* inv = kv.inverseDifferences(span);
  if (!detail::withFixedDegree(p, [&]<int P>() { detail::basisFixed<P>(U, inv, span, u, N); }))
    detail::basisFixed<0>(U, inv, span, u, N, p);
}

void basisFunctionDerivatives(const KnotVector& kv, int span, double u, int n, double* ders) {
  // The NURBS Book A2.3.
  const int p = kv.degree();
  const double* U = kv.knots().data();
  const int P1 = p + 1;
  double ndu[kMaxDegree + 1][kMaxDegree + 1];
  double a[2][kMaxDegree + 1];
  double left[kMaxDegree + 1], right[kMaxDegree + 1];
  ndu[0][0] = 1.0;
  for (int j = 1; j <= p; ++j) {
    left[j] = u - U[span + 1 - j];
    right[j] = U[span + j] - u;
    double saved = 0.0;
    for (int r = 0; r < j; ++r) {
      ndu[j][r] = right[r + 1] + left[j - r];
      const double temp = ndu[r][j - 1] / ndu[j][r];
      ndu[r][j] = saved + right[r + 1] * temp;
      saved = left[j - r] * temp;
    }
    ndu[j][j] = saved;
  }
  for (int j = 0; j <= p; ++j)
    ders[j] = ndu[j][p];
  const int nk = std::min(n, p);
  for (int r = 0; r <= p; ++r) {
    int s1 = 0, s2 = 1;
    a[0][0] = 1.0;
    for (int k = 1; k <= nk; ++k) {
      double d = 0.0;
      const int rk = r - k, pk = p - k;
      if (r >= k) {
        a[s2][0] = a[s1][0] / ndu[pk + 1][rk];
        d = a[s2][0] * ndu[rk][pk];
      }
      const int j1 = (rk >= -1) ? 1 : -rk;
      const int j2 = (r - 1 <= pk) ? k - 1 : p - r;
      for (int j = j1; j <= j2; ++j) {
        a[s2][j] = (a[s1][j] - a[s1][j - 1]) / ndu[pk + 1][rk + j];
        d += a[s2][j] * ndu[rk + j][pk];
      }
      if (r <= pk) {
        a[s2][k] = -a[s1][k - 1] / ndu[pk + 1][r];
        d += a[s2][k] * ndu[r][pk];
      }
      ders[k * P1 + r] = d;
      std::swap(s1, s2);
    }
  }
  int r = p;
  for (int k = 1; k <= nk; ++k) {
    for (int j = 0; j <= p; ++j)
      ders[k * P1 + j] *= r;
    r *= (p - k);
  }
  for (int k = nk + 1; k <= n; ++k)
    for (int j = 0; j <= p; ++j)
      ders[k * P1 + j] = 0.0;
}

double basisFunction(const KnotVector& kv, int i, double u) {
  const int p = kv.degree();
  if (u == kv.domainEnd() || u == kv.domainStart()) {
    // Domain ends: use the local basis of the end span so that the closed
    // domain is covered (A2.4 alone uses half-open supports).
    const int span = kv.findSpan(u);
    if (i < span - p || i > span)
      return 0.0;
    double local[kMaxDegree + 1];
    basisFunctions(kv, span, u, local);
    return local[i - (span - p)];
  }
  // The NURBS Book A2.4 (triangular table, half-open supports).
  const auto& U = kv.knots();
  const auto K = [&](int k) { return U[static_cast<std::size_t>(k)]; };
  if (u < K(i) || u >= K(i + p + 1))
    return 0.0;
  double N[kMaxDegree + 2];
  for (int j = 0; j <= p; ++j)
    N[j] = (u >= K(i + j) && u < K(i + j + 1)) ? 1.0 : 0.0;
  for (int k = 1; k <= p; ++k) {
    double saved = (N[0] == 0.0) ? 0.0 : ((u - K(i)) * N[0]) / (K(i + k) - K(i));
    for (int j = 0; j < p - k + 1; ++j) {
      const double Uleft = K(i + j + 1), Uright = K(i + j + k + 1);
      if (N[j + 1] == 0.0) {
        N[j] = saved;
        saved = 0.0;
      } else {
        const double temp = N[j + 1] / (Uright - Uleft);
        N[j] = saved + (Uright - u) * temp;
        saved = (u - Uleft) * temp;
      }
    }
  }
  return N[0];
}

} // namespace semform::nurbs
