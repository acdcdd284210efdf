#pragma once

// Internal: The NURBS Book A2.2 with the degree as a template parameter, so
// the compiler unrolls the triangular loops for the degrees features use.

namespace semform::nurbs::detail {

/// The NURBS Book A2.2 with reciprocal knot differences: `inv` is
/// KnotVector::inverseDifferences(span), the reciprocals of
/// right[r+1] + left[j-r] = u_{span+r+1} - u_{span+1-j+r}, precomputed.
/// P > 0 fixes the degree at compile time (loops unroll); P == 0 takes the
/// run-time degree `p`. N holds p + 1 values.
template <int P> inline void basisFixed(const double* U, const double* inv, int span, double u, double* N, int p = P) {
  constexpr int kCap = P > 0 ? P + 1 : 16;
  const int deg = P > 0 ? P : p;
  double left[kCap], right[kCap];
  N[0] = 1.0;
  for (int j = 1; j <= deg; ++j) {
    left[j] = u - U[span + 1 - j];
    right[j] = U[span + j] - u;
    double saved = 0.0;
    for (int r = 0; r < j; ++r) {
      const double temp = N[r] * inv[j * (j - 1) / 2 + r];
      N[r] = saved + right[r + 1] * temp;
      saved = left[j - r] * temp;
    }
    N[j] = saved;
  }
}

/// Calls f.template operator()<P>() for P in 1..5, or returns false.
template <class F> inline bool withFixedDegree(int p, F&& f) {
  switch (p) {
  case 1: f.template operator()<1>(); return true;
  case 2: f.template operator()<2>(); return true;
  case 3: f.template operator()<3>(); return true;
  case 4: f.template operator()<4>(); return true;
  case 5: f.template operator()<5>(); return true;
  default: return false;
  }
}

} // namespace semform::nurbs::detail
