#pragma once

// Internal: exact point membership for one feature's solid (CGAL inside,
// kept out of this header).

#include "semform/nurbs/brep.h"
#include "semform/nurbs/tessellation.h"

#include <memory>
#include <optional>
#include <vector>

namespace semform::validity {

using nurbs::Vec3;

struct CsgStep;
struct CsgPieces;

/// A feature's exact B-rep with a certified tessellation and CGAL's AABB
/// tree over it. Membership is decided by CGAL's exact-predicate
/// `Side_of_triangle_mesh` where the point is farther from the mesh than
/// twice the tessellation's certified error bound (the mesh and the NURBS
/// solid then agree), and on the NURBS faces themselves closer in (closest
/// point on the exact face, side of its outward normal). Thread-safe.
class ExactSolid {
public:
  /// Tessellates `brep` with error bound `tolerance` (model units).
  ExactSolid(const nurbs::Brep& brep, double tolerance);
  ~ExactSolid();

  /// Whether p lies inside the solid.
  bool contains(const Vec3& p) const;
  /// Distance from p to the solid's surface (through the tessellation, so
  /// within errorBound() of the exact distance).
  double distance(const Vec3& p) const;
  /// Whether the tessellation passes within the cube of half-side r
  /// around p (so within r·√3 of p; every point within r is caught):
  /// cheaper than distance() when only nearness matters.
  bool near(const Vec3& p, double r) const;
  /// Whether the B-rep intersects itself: decided coarse to fine (a
  /// coarse certified tessellation whose distant parts stay apart by more
  /// than twice its error bound settles it; else CGAL's exact
  /// self-intersection test over the non-adjacent triangles of this
  /// solid's own tessellation). `where` gets a point of the first
  /// intersecting pair. Computed once per solid (solids are cached per
  /// feature shape, so an edit re-tests only the features it changed).
  bool selfIntersects(Vec3* where = nullptr) const;
  /// Whether the solid's surface may cross one of the two sheets parallel
  /// to the plane through `p` with unit normal `n` at signed offsets
  /// ±`offset`, inside `box`: some triangle of the tessellation meets the
  /// box and has vertices on both sides of a sheet, or within `slack` of
  /// it (the caller's allowance for the sheet's curvature; the
  /// tessellation's own error bound is added here). A surface parallel to
  /// the plane and farther than slack from both sheets — a face lying on
  /// the plane, coincident with the examined one — does not cross; nor
  /// does a triangle within `alongside` of the plane and within 10° of
  /// parallel to it (a face that lies along the examined one within the
  /// model tolerance: a contact, the same on the whole cell).
  bool crossesSheets(const nurbs::Box3& box, const Vec3& p, const Vec3& n, double offset, double slack,
                     double alongside) const;
  double errorBound() const;
  /// 2 · volume / area of the tessellation: how thick the solid is on
  /// average (a slot of width w: about w).
  double meanThickness() const;
  const nurbs::Brep& brep() const;
  const nurbs::TriangleMesh& mesh() const;
  /// Bounding box of the tessellation, grown by its error bound.
  const nurbs::Box3& bounds() const;

  struct Impl;

private:
  friend std::optional<CsgPieces> piecesAfter(const ExactSolid&, const std::vector<CsgStep>&);
  std::optional<Vec3> findSelfIntersection() const;
  std::unique_ptr<Impl> impl_;
};

/// One step of a CSG in precedence order: the solid removed (subtractive)
/// or, additive, its part inside the base added back.
struct CsgStep {
  const ExactSolid* solid = nullptr;
  bool additive = false;
};

/// The pieces the material of `base` falls into after `steps`: closed
/// components of positive volume of the result of CGAL's corefinement
/// booleans on the certified tessellations (exact predicates; every mesh
/// within its error bound e of its NURBS solid). A piece is `significant`
/// when its mean thickness 2V/A exceeds twice the largest e involved;
/// thinner, it may be an artefact of the tessellations, and `ambiguous`
/// counts it. Null when CGAL cannot decide: a mesh not closed or
/// self-intersecting, or a boolean whose result is not a closed manifold.
struct CsgPieces {
  int significant = 0;
  int ambiguous = 0;
};
std::optional<CsgPieces> piecesAfter(const ExactSolid& base, const std::vector<CsgStep>& steps);

} // namespace semform::validity
