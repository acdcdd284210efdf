#pragma once

#include "semform/nurbs/surface.h"

#include <string>
#include <vector>

namespace semform::nurbs {

/// The four boundary sides of a face's parameter rectangle, counter-clockwise.
enum class Side { VMin = 0, UMax = 1, VMax = 2, UMin = 3 };
const char* sideName(Side s);

/// A face of a closed B-rep: an untrimmed NURBS surface, an orientation and
/// its generic role name (`start`, `end`, `lateral`, ...).
struct BrepFace {
  NurbsSurface surface;
  std::string role;
  /// Outward normal is -(Su x Sv) when true, +(Su x Sv) otherwise.
  bool reversed = false;
  /// Outward unit normal at (u, v).
  Vec3 outwardNormal(double u, double v) const {
    const Vec3 n = surface.normal(u, v);
    return reversed ? Vec3(-n) : n;
  }
};

/// Two face sides that coincide. `sameDirection`: the sides' natural
/// parameters (increasing u or v) run the same way along the edge.
struct BrepEdge {
  int face0 = 0;
  Side side0 = Side::VMin;
  int face1 = 0;
  Side side1 = Side::VMin;
  bool sameDirection = true;
  double gap = 0; ///< largest sampled distance between the two sides
};

/// What a watertightness check found.
struct WatertightReport {
  bool watertight = false;
  double maxGap = 0;                            ///< over all matched edges
  std::vector<BrepEdge> edges;                  ///< matched side pairs
  std::vector<std::pair<int, Side>> degenerate; ///< sides collapsed to a point (poles, fan centres)
  std::vector<std::string> problems;            ///< one line per unmatched side or orientation conflict
};

/// A closed B-rep: faces whose boundary sides are pairwise shared (or
/// degenerate), consistently oriented with outward normals.
///
/// Faces are untrimmed; every side of every face must coincide, over its whole
/// length and with the same parameterisation (possibly reversed), with one
/// other side (of another face or, for a seam, of the same face), or
/// collapse to a point. Constructions produce B-reps of this kind.
class Brep {
public:
  Brep() = default;
  /// Matches sides within `tol` (model units), orients all faces outward
  /// (positive enclosed volume). Throws InputError naming the first
  /// unmatched `faces[i]` side, or an orientation conflict.
  static Brep fromFaces(std::vector<BrepFace> faces, double tol);
  /// The check fromFaces runs, without throwing.
  static WatertightReport checkWatertight(const std::vector<BrepFace>& faces, double tol);

  const std::vector<BrepFace>& faces() const { return faces_; }
  const std::vector<BrepEdge>& edges() const { return edges_; }
  /// Index of the first face with this role, or -1.
  int findFace(const std::string& role) const;
  double tolerance() const { return tol_; }

  /// Surface area by Gauss-Legendre quadrature of |Su x Sv| per knot span
  /// (refined until the relative change is below 1e-13). Exact to ~1e-12.
  double area() const;
  /// Area of one face.
  double faceArea(std::size_t face) const;
  /// Enclosed volume by the divergence theorem, (1/3) ∮ (x - c)·n dA, same quadrature.
  double volume() const;
  /// Area and volume together (one quadrature pass per face for both; the
  /// same values as area() and volume()).
  struct Measures {
    double area = 0, volume = 0;
  };
  Measures measures() const;
  /// Bounding box of the control nets (contains the solid).
  Box3 controlBounds() const;

  Brep transformed(const Eigen::Affine3d& T) const;
  /// The same B-rep with its faces' roles replaced (one per face, in order).
  Brep withRoles(const std::vector<std::string>& roles) const;

private:
  double signedVolume(bool refine) const;

  std::vector<BrepFace> faces_;
  std::vector<BrepEdge> edges_;
  double tol_ = 0;
};

} // namespace semform::nurbs
