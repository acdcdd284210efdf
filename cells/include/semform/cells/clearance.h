#pragma once
// Clearance and contact between features (CLI.md `cells --gap G`): the pairs
// whose solids touch without sharing volume, and the pairs apart by less
// than a gap, decided on the exact B-reps.

#include "semform/cells/overlaps.h"
#include "semform/nurbs/types.h"

#include <vector>

namespace semform::cells {

/// Two features whose solids are apart by less than the gap.
struct Clearance {
  int a = 0, b = 0;    ///< feature indices, a < b
  double distance = 0; ///< the distance between pointA and pointB: exact points of the two surfaces
  double bound = 0;    ///< the exact minimum distance lies in [distance − bound, distance]
  nurbs::Vec3 pointA{0, 0, 0}, pointB{0, 0, 0}; ///< the two closest points found, on a's and b's surfaces
  int faceA = -1, faceB = -1;                   ///< the B-rep faces they lie on
};

/// Two features whose solids touch without sharing volume.
struct Contact {
  int a = 0, b = 0;     ///< feature indices, a < b
  double area = 0;      ///< area of the faces lying on each other (0: the solids touch along a line or at points)
  double areaBound = 0; ///< the exact area lies within area ± areaBound
  /// The faces in contact, each feature's sorted: those with area, or, when
  /// the area is 0, the faces of the touching points.
  std::vector<int> facesA, facesB;
  nurbs::Vec3 point{0, 0, 0}; ///< a touching point
};

struct GapReport {
  std::vector<Contact> contacts;     ///< largest area first, then by (a, b)
  std::vector<Clearance> clearances; ///< smallest distance first, then by (a, b)
};

struct GapOptions {
  /// Pairs apart by less than this (model units, > 0) are clearances.
  double gap = 0;
  /// Solids closer than this (model units; 0: 10⁻⁹ of the pair's extent
  /// from the origin, plus 10⁻⁹) touch: the solver's rounding puts a boss's
  /// bottom 10⁻¹⁵ off its base's top.
  double contactTolerance = 0;
  /// The finest bound a clearance's distance aims at, relative to the gap:
  /// the surfaces near the closest points are tessellated to half of it at
  /// the finest (to a hundredth of the distance, or a tenth of the
  /// sampling's error, where that is coarser: the bound is about twice that).
  double relativeBound = 5e-5;
};

/// The contacts and clearances among the features, pairs listed in
/// `overlaps` (they share volume) left out.
///
/// For each pair whose boxes come within the gap: the two sampled
/// tessellations (certified: every surface point within each triangle's
/// bound of it) give every triangle pair that can hold points closer than
/// the gap; both B-reps are tessellated again, finely only around those
/// triangles; the closest triangle pairs there seed a Newton descent
/// (Levenberg–Marquardt over the two faces' parameters, clamped to their
/// domains, one knot span at a time: faces may be only C0 across a knot) on
/// the exact surfaces. `distance` is that of the exact points
/// found (so the exact minimum is no larger), `bound` the distance minus
/// the smallest the fine meshes allow (closest triangle distance less both
/// triangles' bounds). A contact's area is that of its faces lying on each
/// other with opposite normals: each triangle of one clipped to the prisms
/// of the other's facing triangles (planar faces: in one plane; curved
/// faces: where the exact surfaces coincide at the piece's centre), its
/// bound the contact region's boundary times the meshes' bounds along it.
/// In parallel over pairs; the same for any thread count. Throws
/// InputError("gap") unless gap > 0.
/// InputError("gap") unless gap is a positive, finite length.
void validateGap(double gap);

GapReport gapAnalysis(const std::vector<FeatureInput>& features, const std::vector<ExactOverlap>& overlaps,
                      const GapOptions& options);

} // namespace semform::cells
