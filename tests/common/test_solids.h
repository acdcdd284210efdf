#pragma once

// Shared by the cells tests: rods and boxes as exact B-reps, placed.

#include "semform/nurbs/construction.h"
#include "semform/nurbs/primitives.h"

namespace semform::test {

/// A cylinder of radius r along axis (0 x, 1 y, 2 z) from `start` over length L.
inline nurbs::Brep rodAt(const nurbs::Vec3& start, int axis, double r, double L) {
  nurbs::Vec3 a = nurbs::Vec3::Zero();
  a[axis] = 1;
  return nurbs::extrude(nurbs::makeCircle(start, a, r), a, L, 0, 1e-9);
}

/// A box of the given size with its lowest corner at lo.
inline nurbs::Brep boxAt(const nurbs::Vec3& lo, const nurbs::Vec3& size) {
  return nurbs::makeBox(size, 1e-9).transformed(Eigen::Affine3d(Eigen::Translation3d(lo)));
}

} // namespace semform::test
