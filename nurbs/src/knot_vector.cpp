#include "semform/nurbs/knot_vector.h"

#include "semform/nurbs/error.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace semform::nurbs {

namespace {
std::string knotItem(std::size_t i) {
  return "knots[" + std::to_string(i) + "]";
}
} // namespace

KnotVector::KnotVector(std::vector<double> knots, int degree) : knots_(std::move(knots)), degree_(degree) {
  if (degree_ < 1)
    throw InputError("degree", "degree must be at least 1 (got " + std::to_string(degree_) + ")");
  if (degree_ > 15)
    throw InputError("degree", "degree must be at most 15 (got " + std::to_string(degree_) + ")");
  const std::size_t p = static_cast<std::size_t>(degree_);
  if (knots_.size() < 2 * p + 2)
    throw InputError("knots", "a degree-" + std::to_string(degree_) + " knot vector needs at least " +
                                  std::to_string(2 * p + 2) + " knots (got " + std::to_string(knots_.size()) + ")");
  for (std::size_t i = 0; i < knots_.size(); ++i)
    if (!std::isfinite(knots_[i]))
      throw InputError(knotItem(i), "knot is not a finite number");
  for (std::size_t i = 1; i < knots_.size(); ++i)
    if (knots_[i] < knots_[i - 1])
      throw InputError(knotItem(i), "knots must be non-decreasing (" + formatNumber(knots_[i]) + " < " +
                                        formatNumber(knots_[i - 1]) + " at the index before)");
  // Interior multiplicity: a run of equal knots strictly inside the domain
  // may be at most p long (more would disconnect the curve).
  const double a = domainStart(), b = domainEnd();
  if (!(b > a))
    throw InputError("knots", "the domain [u_p, u_{m-p}] is empty (both are " + formatNumber(a) + ")");
  std::size_t runStart = 0;
  for (std::size_t i = 1; i <= knots_.size(); ++i) {
    if (i == knots_.size() || knots_[i] != knots_[runStart]) {
      const std::size_t mult = i - runStart;
      const double v = knots_[runStart];
      if (v > a && v < b && mult > p)
        throw InputError(knotItem(runStart), "interior knot " + formatNumber(v) + " has multiplicity " +
                                                 std::to_string(mult) + ", more than the degree " +
                                                 std::to_string(degree_));
      if (mult > p + 1)
        throw InputError(knotItem(runStart), "knot " + formatNumber(v) + " has multiplicity " + std::to_string(mult) +
                                                 ", more than degree + 1");
      runStart = i;
    }
  }
  const int tri = degree_ * (degree_ + 1) / 2;
  const int n = static_cast<int>(basisCount()) - 1;
  inv_.assign(static_cast<std::size_t>((n - degree_ + 1) * tri), 0.0);
  for (int i = degree_; i <= n; ++i) {
    if (!(knots_[static_cast<std::size_t>(i + 1)] > knots_[static_cast<std::size_t>(i)]))
      continue;
    double* d = inv_.data() + static_cast<std::size_t>((i - degree_) * tri);
    for (int j = 1; j <= degree_; ++j)
      for (int r = 0; r < j; ++r)
        d[j * (j - 1) / 2 + r] =
            1.0 / (knots_[static_cast<std::size_t>(i + r + 1)] - knots_[static_cast<std::size_t>(i + 1 - j + r)]);
  }
}

void KnotVector::checkControlPointCount(std::size_t count, const char* item) const {
  if (count != basisCount())
    throw InputError(item, "expected " + std::to_string(basisCount()) + " control points for " +
                               std::to_string(knots_.size()) + " knots of degree " + std::to_string(degree_) +
                               " (knots = control points + degree + 1), got " + std::to_string(count));
  if (count <= static_cast<std::size_t>(degree_))
    throw InputError(item, "degree " + std::to_string(degree_) + " needs more than " + std::to_string(degree_) +
                               " control points (got " + std::to_string(count) + ")");
}

bool KnotVector::isClamped() const {
  const std::size_t p = static_cast<std::size_t>(degree_);
  for (std::size_t i = 1; i <= p; ++i)
    if (knots_[i] != knots_[0] || knots_[knots_.size() - 1 - i] != knots_.back())
      return false;
  return true;
}

int KnotVector::findSpan(double u) const {
  // The NURBS Book A2.1 (binary search), with n = basisCount() - 1.
  const int n = static_cast<int>(basisCount()) - 1;
  const int p = degree_;
  if (u >= knots_[static_cast<std::size_t>(n + 1)]) {
    // Last non-empty span at the right end of the domain.
    int i = n;
    while (i > p && knots_[static_cast<std::size_t>(i)] == knots_[static_cast<std::size_t>(i + 1)])
      --i;
    return i;
  }
  if (u <= knots_[static_cast<std::size_t>(p)]) {
    int i = p;
    while (i < n && knots_[static_cast<std::size_t>(i + 1)] <= u)
      ++i;
    return i;
  }
  int low = p, high = n + 1;
  int mid = (low + high) / 2;
  while (u < knots_[static_cast<std::size_t>(mid)] || u >= knots_[static_cast<std::size_t>(mid + 1)]) {
    if (u < knots_[static_cast<std::size_t>(mid)])
      high = mid;
    else
      low = mid;
    mid = (low + high) / 2;
  }
  return mid;
}

int KnotVector::multiplicity(double u) const {
  return static_cast<int>(std::count(knots_.begin(), knots_.end(), u));
}

std::vector<double> KnotVector::distinctInDomain() const {
  std::vector<double> out;
  const double a = domainStart(), b = domainEnd();
  for (double k : knots_)
    if (k >= a && k <= b && (out.empty() || k != out.back()))
      out.push_back(k);
  return out;
}

std::vector<double> KnotVector::greville() const {
  std::vector<double> g(basisCount());
  for (std::size_t i = 0; i < g.size(); ++i) {
    double s = 0;
    for (int j = 1; j <= degree_; ++j)
      s += knots_[i + static_cast<std::size_t>(j)];
    g[i] = s / degree_;
  }
  return g;
}

KnotVector KnotVector::reparameterised(double a, double b) const {
  const double s = domainStart(), e = domainEnd();
  std::vector<double> k(knots_.size());
  for (std::size_t i = 0; i < k.size(); ++i)
    k[i] = a + (knots_[i] - s) * (b - a) / (e - s);
  // Keep the domain ends exact despite rounding.
  for (std::size_t i = 0; i < k.size(); ++i) {
    if (knots_[i] == s)
      k[i] = a;
    if (knots_[i] == e)
      k[i] = b;
  }
  return KnotVector(std::move(k), degree_);
}

} // namespace semform::nurbs
