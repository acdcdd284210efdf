#pragma once

// Internal: a mesh in an oriented box, made once per occupancy
// (Occupancy::oriented), for the exact tier: it parts candidate pairs and
// leaves out the triangles far from the other feature (long oblique
// features' axis-aligned boxes meet far more often than the features do).
// No OpenVDB here.

#include "semform/nurbs/tessellation.h"

#include <algorithm>
#include <cmath>

namespace semform::implicit {

/// Axes from the vertices' principal directions; the half extents grown by
/// the mesh's error, so that the box holds the exact solid.
struct OrientedBox {
  nurbs::Vec3 centre;
  Eigen::Matrix3d axes; ///< columns: unit axes
  nurbs::Vec3 half;
};

/// The box of the mesh's vertices along their principal directions.
OrientedBox orientedBox(const nurbs::TriangleMesh& mesh);

/// Whether a separating axis (the 15 of two boxes) parts the two oriented
/// boxes: then the solids they hold share nothing. Conservative: near-
/// parallel cross axes, and margins within rounding, never separate.
inline bool separated(const OrientedBox& a, const OrientedBox& b) {
  const nurbs::Vec3 T = b.centre - a.centre;
  const double scale = 1 + T.norm() + a.half.sum() + b.half.sum();
  const auto parts = [&](const nurbs::Vec3& L) {
    const double n = L.squaredNorm();
    if (n < 1e-12)
      return false;
    double r = 0;
    for (int k = 0; k < 3; ++k)
      r += a.half[k] * std::abs(a.axes.col(k).dot(L)) + b.half[k] * std::abs(b.axes.col(k).dot(L));
    return std::abs(T.dot(L)) > r + 1e-9 * scale * std::sqrt(n);
  };
  for (int i = 0; i < 3; ++i)
    if (parts(a.axes.col(i)) || parts(b.axes.col(i)))
      return true;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (parts(a.axes.col(i).cross(b.axes.col(j))))
        return true;
  return false;
}

/// Whether the three points lie beyond one face of the box grown by `grow`
/// (then the triangle they span is outside the grown box).
inline bool outside(const OrientedBox& b, const nurbs::Vec3 (&p)[3], double grow) {
  for (int k = 0; k < 3; ++k) {
    const nurbs::Vec3 axis = b.axes.col(k);
    const double c = axis.dot(b.centre), h = b.half[k] + grow;
    bool above = true, below = true;
    for (const auto& q : p) {
      const double d = axis.dot(q) - c;
      above = above && d > h;
      below = below && d < -h;
    }
    if (above || below)
      return true;
  }
  return false;
}

} // namespace semform::implicit
