#pragma once

// Internal: the volume two closed, outward-wound triangle meshes share,
// computed on the meshes themselves (no sampling). No OpenVDB here.

#include "occupancy.h"

namespace semform::cells::detail {

struct SharedVolume {
  double volume = 0;
  /// Sum of |contribution| of the triangles whose clipping met a degenerate
  /// configuration and was settled by a point test (normally 0): an error
  /// bound on top of the meshes' own.
  double unresolved = 0;
  /// Whether the two meshes' surfaces cross anywhere in the box.
  bool crossed = false;
  /// Area of each mesh's triangles whose boxes meet the box (where its
  /// tessellation error can move the shared volume).
  double nearAreaA = 0, nearAreaB = 0;
  /// Area of the intersection's boundary (the parts of both meshes inside
  /// the other): 2·volume / area is its mean thickness.
  double area = 0;
};

/// Volume of A ∩ B for two closed meshes (the features' certified
/// tessellations, with their occupancies for point tests), looked for
/// inside the box [lo, hi] (where both meshes' boxes meet).
///
/// By the divergence theorem with the field (0, 0, z − z0):
///   vol(A ∩ B) = ∫_{∂A ∩ B} (z − z0) n_z dS + ∫_{∂B ∩ A} (z − z0) n_z dS.
/// Each triangle of one mesh is clipped to the other solid: the pieces of
/// its boundary inside the other solid plus the segments where the other
/// mesh cuts it (oriented so that the inside lies on their left) bound the
/// part inside, and the integral of the linear z over that planar region is
/// a sum over those edges. Vertical triangles contribute nothing.
///
/// Faces of the two meshes that coincide (within a small fraction of the
/// tessellation error) are decided as if B were lifted by an infinitesimal
/// amount along +z: a rod standing on a block shares nothing with it, and
/// two flush faces are counted once.
/// With onlyIfCrossing, nothing is integrated (volume 0) unless the
/// surfaces cross: one solid inside the other is then not looked for.
SharedVolume sharedVolume(const implicit::Occupancy& a, const implicit::Occupancy& b, const double lo[3],
                          const double hi[3], bool onlyIfCrossing = false);

} // namespace semform::cells::detail
