#pragma once

// Internal: the volume two closed, outward-wound triangle meshes share,
// computed on the meshes themselves (no sampling). No OpenVDB here.

#include "occupancy.h"

#include <vector>

namespace semform::cells::detail {

struct SharedVolume {
  double volume = 0;
  /// Sum of |contribution| of the triangles whose clipping met a degenerate
  /// configuration and was settled by a point test (normally 0): an error
  /// bound on top of the meshes' own.
  double unresolved = 0;
  /// Whether the two meshes' surfaces cross anywhere in the box.
  bool crossed = false;
  /// Where they do not cross (asked with orInside): one solid lies inside the other.
  bool contained = false;
  /// Some triangles of the two meshes are within their two errors of
  /// each other (no separating axis parts them by more): without that, a crossing or
  /// nesting, the exact solids are apart.
  bool near = false;
  /// Each mesh's bound on the shared volume's error: over its surface that
  /// can move the shared volume, the area times the triangle's certified
  /// error (TriangleMesh::triangleBounds). That surface is its parts inside
  /// the other mesh's solid and, of its triangles near the other surface (no
  /// separating axis parts them by more than the two meshes' errors), the
  /// parts within the two errors of the prisms of the triangles they are
  /// near; a vertical or unresolved triangle counts whole. The
  /// exact solids' shared volume lies within boundA + boundB + unresolved
  /// of `volume`: it differs from the meshes' only inside each solid's error
  /// band where that band meets the other solid, and the other solid lies
  /// within its error of its mesh.
  double boundA = 0, boundB = 0;
  /// The curvature correction (model units cubed): the part of each
  /// triangle's cap (the volume between it and the exact surface, to second
  /// order) inside the other solid, summed over both meshes where their
  /// B-reps and corner parameters are known; volume + curvature estimates
  /// the exact solids' shared volume far closer than volume does (the
  /// chordal error cancels to leading order). Not certified: a bound around
  /// volume + curvature is the meshes' bound plus |curvature|.
  double curvature = 0;
  /// Boxes holding the triangles counted in the bounds (inside the other
  /// solid or near its surface), up to 64: the meshes' intersection and
  /// every part of them that can move its volume lie inside them; none
  /// when nothing was integrated.
  std::vector<nurbs::Box3> movers;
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
/// surfaces cross (or, with orInside, unless one point of a mesh in the box
/// lies inside the other solid: surfaces that do not cross are nested or
/// apart); without orInside one solid inside the other is not looked for.
///
/// The bounds count whole the triangles near the other surface unless
/// boundA + boundB + unresolved + |curvature| would exceed
/// max(relativeTarget · |volume + curvature|, absoluteTarget); then only
/// their parts near it (clipped triangle by triangle: costly, so only where
/// it matters).
SharedVolume sharedVolume(const implicit::Occupancy& a, const implicit::Occupancy& b, const double lo[3],
                          const double hi[3], bool onlyIfCrossing = false, bool orInside = false,
                          double relativeTarget = 0, double absoluteTarget = 0);

/// Up to 64 boxes holding the given ones: gathered in 4 × 4 × 4 cells of
/// their extent by their centres (a few regions for the tessellator to
/// refine in instead of one per triangle), each grown by `grow`.
std::vector<nurbs::Box3> gatheredBoxes(const std::vector<nurbs::Box3>& boxes, double grow);

} // namespace semform::cells::detail
