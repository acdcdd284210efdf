#pragma once

#include <cstddef>
#include <utility>
#include <vector>

namespace semform::nurbs {

/// A validated knot vector with its degree.
///
/// Construction checks (each failure is an InputError naming `knots[i]` or
/// `degree`): degree >= 1, at least degree + 2 knots, finite values,
/// non-decreasing, interior multiplicity <= degree, a non-empty domain
/// [u_p, u_{m-p}]. Clamped and unclamped (periodic) vectors are both valid;
/// evaluation is defined on the domain only.
class KnotVector {
public:
  KnotVector() = default;
  /// Throws InputError on invalid input (see class comment).
  KnotVector(std::vector<double> knots, int degree);

  /// Validates that this knot vector fits `controlPointCount` control points
  /// (count == knots - degree - 1, count > degree); throws InputError naming
  /// `item` otherwise.
  void checkControlPointCount(std::size_t controlPointCount, const char* item = "control_points") const;

  int degree() const { return degree_; }
  const std::vector<double>& knots() const { return knots_; }
  std::size_t size() const { return knots_.size(); }
  double operator[](std::size_t i) const { return knots_[i]; }
  /// Number of basis functions (= control points).
  std::size_t basisCount() const { return knots_.size() - static_cast<std::size_t>(degree_) - 1; }

  /// Parametric domain [u_p, u_{m-p}].
  double domainStart() const { return knots_[static_cast<std::size_t>(degree_)]; }
  double domainEnd() const { return knots_[knots_.size() - 1 - static_cast<std::size_t>(degree_)]; }
  bool inDomain(double u) const { return u >= domainStart() && u <= domainEnd(); }
  /// First and last p+1 knots equal.
  bool isClamped() const;

  /// Knot span index i with u in [u_i, u_{i+1}), u_p <= i <= n; the last span
  /// for u == domainEnd() (The NURBS Book A2.1). Precondition: inDomain(u).
  int findSpan(double u) const;
  /// Multiplicity of the value u among the knots (0 when u is not a knot).
  int multiplicity(double u) const;
  /// Distinct knot values inside the closed domain, in order.
  std::vector<double> distinctInDomain() const;
  /// Greville abscissae (averages of p consecutive knots), one per basis function.
  std::vector<double> greville() const;

  /// The same knots mapped affinely so the domain becomes [a, b].
  KnotVector reparameterised(double a, double b) const;

  /// Reciprocals of the knot differences The NURBS Book A2.2 divides by, for
  /// span i: entry [j(j-1)/2 + r] = 1 / (u_{i+r+1} - u_{i+1-j+r}), j = 1..p,
  /// r < j (zero for empty spans). Lets evaluators avoid divisions.
  const double* inverseDifferences(int span) const {
    return inv_.data() +
           static_cast<std::size_t>(span - degree_) * static_cast<std::size_t>(degree_ * (degree_ + 1) / 2);
  }

private:
  std::vector<double> knots_;
  std::vector<double> inv_;
  int degree_ = 0;
};

} // namespace semform::nurbs
