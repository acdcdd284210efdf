#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>
#include <vector>

namespace semform::nurbs {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
/// Homogeneous control point (w·x, w·y, w·z, w).
using Vec4 = Eigen::Vector4d;

/// Largest degree the evaluators support (fixed-size scratch arrays).
inline constexpr int kMaxDegree = 15;
/// Input limits that keep evaluation finite in double precision: control
/// point coordinates up to 1e100 in magnitude, weights from 1e-100 to 1e100
/// (products and rational sums then stay far from overflow; a light-year in
/// millimetres is 1e19). Larger values are refused naming the item.
inline constexpr double kMaxCoordinate = 1e100;
inline constexpr double kMinWeight = 1e-100, kMaxWeight = 1e100;

/// Axis-aligned box in world space.
struct Box3 {
  Vec3 lo{Vec3::Constant(std::numeric_limits<double>::infinity())};
  Vec3 hi{Vec3::Constant(-std::numeric_limits<double>::infinity())};
  void extend(const Vec3& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  bool empty() const { return !(lo.x() <= hi.x()); }
  /// The one box-overlap test: both boxes non-empty and closed, each grown
  /// by `grow` (boxes that only touch meet).
  bool meets(const Box3& o, double grow = 0) const {
    return !empty() && !o.empty() && (lo.array() <= o.hi.array() + grow).all() &&
           (o.lo.array() <= hi.array() + grow).all();
  }
  /// p inside the closed box grown by `grow`.
  bool contains(const Vec3& p, double grow = 0) const {
    return !empty() && (p.array() >= lo.array() - grow).all() && (p.array() <= hi.array() + grow).all();
  }
  double diagonal() const { return empty() ? 0.0 : (hi - lo).norm(); }
};

} // namespace semform::nurbs
