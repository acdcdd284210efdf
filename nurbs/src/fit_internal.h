#pragma once

// Internal: linear solves shared by interpolation, degree elevation and
// offset approximation.

#include "semform/nurbs/knot_vector.h"
#include "semform/nurbs/types.h"

#include <vector>

namespace semform::nurbs::detail {

/// Solves sum_j N_j(params[i]) X_j = values[i] for the control values X
/// (one per basis function of `kv`). `params.size()` must equal the basis
/// count. Throws InputError(`item`) when the system is singular (the
/// Schoenberg-Whitney condition fails: parameters do not fit the knots).
std::vector<Vec4> solveCollocation(const KnotVector& kv, const std::vector<double>& params,
                                   const std::vector<Vec4>& values, const char* item);

/// Gauss-Legendre nodes and weights on [-1, 1] for n = 16 points.
struct GaussLegendre16 {
  static const double* nodes();
  static const double* weights();
};

} // namespace semform::nurbs::detail

namespace semform::nurbs::detail {

/// Knot refinement on raw homogeneous control points (The NURBS Book A5.4):
/// inserts the sorted knots X (repeats allowed) into (U, p, Pw). Used for
/// curves and, row by row, for surfaces (rows may be degenerate).
void refineKnots(const std::vector<double>& U, int p, const std::vector<Vec4>& Pw, const std::vector<double>& X,
                 std::vector<double>& Ubar, std::vector<Vec4>& Qw);

} // namespace semform::nurbs::detail

namespace semform::nurbs {
class NurbsSurface;
}

namespace semform::nurbs::detail {

/// Newton on S(u, v) - (p + t·d) = 0 from (u, v, t), clamped to S's domain;
/// d must be unit. Returns true when |S - (p + t d)| <= 1e-13 · scale.
bool lineSurfaceNewton(const NurbsSurface& S, const Vec3& p, const Vec3& d, double& u, double& v, double& t,
                       int maxIterations, double scale);

} // namespace semform::nurbs::detail
