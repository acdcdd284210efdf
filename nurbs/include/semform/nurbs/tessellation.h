#pragma once

#include "semform/nurbs/brep.h"

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace semform::nurbs {

/// A triangle mesh of a B-rep: shared vertices (watertight where the B-rep
/// is), one B-rep face index per triangle, outward winding.
struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<int, 3>> triangles;
  std::vector<int> faceIds;                  ///< per triangle: index into the B-rep's faces
  std::vector<std::array<Vec2, 3>> cornerUV; ///< per triangle: surface parameters of its corners (unless not asked)
  std::vector<std::string> faceRoles;        ///< per B-rep face
  /// Per triangle: the certified bound of its parameter cell (as errorBound,
  /// over that cell alone; rounded up to a float). The exact overlap tier
  /// bounds a shared volume's error triangle by triangle.
  std::vector<float> triangleBounds;
  /// Certified bound (model units) on the distance from every surface point
  /// to the mesh and from every mesh point to the surface. On curved cells
  /// it is parametric — |S(u, v) - T(u, v)| <= errorBound, T the mesh's
  /// piecewise-linear map over the same parameter grid; on planar cells it
  /// is geometric only (the boundary curves' distance from their chords),
  /// so that planar caps are not refined towards their collapsed sides
  /// (points of collapsed parts of a face, such as a profile segment lying on
  /// a revolution axis, are not on the boundary: their triangles collapse
  /// and are dropped).
  double errorBound = 0;
  /// The same bound over the parts of the surface inside the options'
  /// fineRegions (every triangle meeting a fine region is bounded by it);
  /// errorBound when no regions were given.
  double regionErrorBound = 0;
};

struct TessellationOptions {
  TessellationOptions() = default;
  /// `tessellate(brep, {tolerance})`, as everywhere the whole B-rep is wanted at one tolerance.
  TessellationOptions(double tol) : tolerance(tol) {} // NOLINT(google-explicit-constructor)
  double tolerance = 0.01;                            ///< wanted error bound (model units)
  int maxCellsPerDirection = 4096;                    ///< per face; past it the bound achieved is reported as is
  /// Where `tolerance` is wanted: when given (with a coarseTolerance larger
  /// than tolerance), a parameter cell whose control points' box meets none
  /// of these boxes is refined to coarseTolerance only. The mesh stays
  /// closed (the grids are tensor grids that agree along shared edges); its
  /// errorBound is then the coarse one and regionErrorBound the fine one.
  /// The exact overlap tier refines a feature only where another one can
  /// meet it (cells::exactOverlaps).
  std::vector<Box3> fineRegions;
  double coarseTolerance = 0;
  /// Keep each triangle's corner parameters (TriangleMesh::cornerUV); off,
  /// that list is left empty (the exact overlap tier's refined meshes).
  bool cornerUV = true;
};

/// Adaptive tessellation with a certified error bound.
///
/// Each face is cut into its Bézier patches; each patch is refined on a
/// tensor grid until the bound of every cell is <= tolerance. A cell's bound
/// combines the Bernstein coefficients of X - W·B (X, W the homogeneous
/// numerator and weight, B the bilinear interpolant of the corners) divided
/// by the smallest weight, with the bilinear-to-triangles twist |a-b+c-d|/4.
/// Grids of faces sharing an edge are made to agree along it, so the mesh
/// has shared vertices there (no T-junctions); degenerate sides collapse.
/// Throws InputError for a non-positive tolerance.
TriangleMesh tessellate(const Brep& brep, const TessellationOptions& options = {});

/// Every edge is used by exactly two triangles with opposite orientations.
/// On failure `why` (if given) says which edge.
bool isClosedManifold(const TriangleMesh& mesh, std::string* why = nullptr);
/// Whether the surface's control points lie in one plane (the smallest
/// principal axis of their spread is round-off): with positive weights the
/// surface then lies in that plane. The test the tessellation uses for
/// planar cells.
bool isPlanar(const NurbsSurface& surface);
double meshArea(const TriangleMesh& mesh);
/// Signed volume enclosed by the (outward-wound) mesh.
double meshVolume(const TriangleMesh& mesh);

/// Generalised winding number of a closed mesh about p (1 inside, 0 outside;
/// robust, no ray degeneracies). Cost O(triangles).
double windingNumber(const TriangleMesh& mesh, const Vec3& p);
/// p inside the solid (winding number > 1/2). Points within errorBound of the
/// surface may be classified either way; ask the exact B-rep there.
bool containsPoint(const TriangleMesh& mesh, const Vec3& p);

struct RayHit {
  double t = 0; ///< ray parameter: point = origin + t · direction (direction normalised)
  Vec3 point;
  int face = -1; ///< B-rep face index
  double u = 0, v = 0;
  bool refined = false; ///< the hit was refined onto the exact surface by Newton iteration
};

/// First intersection of the ray origin + t·dir (t >= 0) with the solid:
/// found on the mesh, then refined onto the exact NURBS face. Empty when
/// the ray misses. Throws InputError on a zero or non-finite direction.
std::optional<RayHit> intersectRay(const Brep& brep, const TriangleMesh& mesh, const Vec3& origin, const Vec3& dir);

/// The point of triangle abc closest to p (Ericson, Real-Time Collision
/// Detection §5.1.5).
Vec3 closestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

/// The closest points of segments p1q1 and p2q2 (Ericson, Real-Time
/// Collision Detection §5.1.9): onFirst = p1 + s (q1 − p1), onSecond = p2 +
/// t (q2 − p2), s, t ∈ [0, 1]. A segment may be a point (p = q).
struct SegmentsClosest {
  double s = 0, t = 0;
  Vec3 onFirst, onSecond;
  double distance() const { return (onFirst - onSecond).norm(); }
};
SegmentsClosest closestPointsOnSegments(const Vec3& p1, const Vec3& q1, const Vec3& p2, const Vec3& q2);

/// Distance from p to the closest mesh triangle (brute force; for tests and tools).
double distanceToMesh(const TriangleMesh& mesh, const Vec3& p);

} // namespace semform::nurbs
