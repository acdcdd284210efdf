#pragma once

#include "semform/nurbs/knot_vector.h"

namespace semform::nurbs {

/// The p+1 non-vanishing B-spline basis functions N_{span-p..span, p}(u)
/// (The NURBS Book A2.2). `out` holds degree+1 values. No allocation.
void basisFunctions(const KnotVector& kv, int span, double u, double* out);

/// Basis functions and derivatives up to order n (The NURBS Book A2.3).
/// `ders` is row-major (n+1) x (p+1): ders[k*(p+1)+j] = d^k N_{span-p+j}/du^k.
/// Derivatives above the degree are zero.
void basisFunctionDerivatives(const KnotVector& kv, int span, double u, int n, double* ders);

/// Single basis function N_{i,p}(u) (The NURBS Book A2.4); the right end of
/// the domain is included in the last function's support.
double basisFunction(const KnotVector& kv, int i, double u);

} // namespace semform::nurbs
