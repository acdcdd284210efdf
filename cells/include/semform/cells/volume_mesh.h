#pragma once

#include "semform/cells/cellular_model.h"

#include <array>
#include <string>
#include <vector>

namespace semform::cells {

/// How the volume mesh is made. Lengths in model units.
struct VolumeMeshOptions {
  /// Target edge length of tetrahedra and surface triangles; 0: 2·h.
  double size = 0;
  /// Lower bound on the surface triangles' angles, degrees (CGAL's
  /// facet_angle: refinement is guaranteed to end only up to 30°).
  double minAngle = 25;
  /// Largest distance from a surface triangle's circumcentre to the surface
  /// it stands for (CGAL's facet_distance). It decides how finely curved
  /// faces are followed: a cylinder of radius r loses up to about
  /// (4/3)·distance/r of its volume to the inscribed facets. 0: r / 200 near
  /// a feature whose smallest radius of curvature is r (at least the
  /// tessellations' error and size / 100, at most size).
  double distance = 0;
  /// The most vertices the mesh may have (0: no limit): beyond it meshing
  /// stops and InputError names `size` (the session sets it from the
  /// memory budget: about 2.6 kB a vertex while Mesh_3 refines).
  std::size_t maxVertices = 0;
};

/// A tetrahedral mesh of the model's material cells.
struct VolumeMesh {
  struct Tetrahedron {
    std::array<int, 4> v{}; ///< positively oriented
    int cell = 0;           ///< the material cell it fills
  };
  /// A triangle on a cell face: between a material cell and no material
  /// (`other` = -1: the model boundary) or between two material cells.
  struct Triangle {
    std::array<int, 3> v{}; ///< wound outward from `cell`
    int cell = 0;           ///< the material cell it bounds (the lower id on an interface)
    int other = -1;         ///< the material cell across, or -1
    int feature = -1;       ///< the feature whose face lies there (its index), or -1 when none was found
    int face = -1;          ///< that feature's B-rep face index
    /// Its largest distance from that feature's tessellation, at its centre
    /// and edge midpoints (its corners lie on it), plus that tessellation's
    /// certified error, and its angle to the tessellation there (radians):
    /// the measures' error estimates.
    double deviation = 0, tilt = 0;
  };
  std::vector<Vec3> vertices;
  std::vector<Tetrahedron> tetrahedra;
  std::vector<Triangle> triangles;
  double size = 0;     ///< the edge length asked
  double distance = 0; ///< the facet distance asked
  /// Certified error of the tessellations the surfaces were located on
  /// (the features' occupancy meshes): the mesh's surfaces approximate
  /// those, and through them the exact B-reps.
  double surfaceError = 0;
  /// How far the protected feature curves may lie from the exact edges:
  /// they are merged into corners within it (twice the surfaceError).
  double edgeTolerance = 0;
};

/// Throws InputError naming `size`, `min_angle` or `distance` for a value
/// out of range (meshCells checks the same first).
void validateMeshOptions(const VolumeMeshOptions& options);

/// Meshes every material cell of `model` with tetrahedra (CGAL's Mesh_3 on a
/// labelled domain: the label of a point is the cell whose owner list is
/// the set of features whose certified tessellation contains it, so cell
/// faces are located on the features' surfaces, not on voxel faces), each
/// tetrahedron tagged with its cell; the triangles of every cell face, each
/// labelled with the feature face it lies on; feature edges — where two
/// faces of a feature meet, and where two features' surfaces cross on a
/// cell face — protected, so the mesh keeps them sharp. Sequential and
/// seeded: the same mesh for any thread count. Throws InputError naming
/// `size`, `min_angle` or `distance` for a value out of range, and when the
/// model has no material.
VolumeMesh meshCells(const std::vector<FeatureInput>& features, const CellularModel& model,
                     const VolumeMeshOptions& options = {});

/// The mesh's measures, per subdomain (cell) and per patch.
struct VolumeMeshMeasures {
  struct Subdomain {
    int cell = 0;
    std::size_t tetrahedra = 0;
    double volume = 0; ///< of its tetrahedra
    /// An estimate of |volume − exact cell volume|: over the cell's
    /// triangles, each one's area times its deviation from the surface it
    /// stands for (measured at its centre and edge midpoints on the
    /// features' tessellations) plus their certified error.
    double volumeError = 0;
  };
  struct Patch {
    int feature = -1, face = -1; ///< the feature face (-1: none found)
    std::size_t triangles = 0;
    double area = 0; ///< of its triangles
    /// Estimate: each triangle's area times 1/cos of its angle to the
    /// surface − 1, plus its deviation's share, plus the patch's boundary
    /// length times the feature curves' tolerance (edgeTolerance).
    double areaError = 0;
  };
  struct Interface {
    int cellA = 0, cellB = 0; ///< material cells, cellA < cellB
    std::size_t triangles = 0;
    double area = 0;
  };
  std::vector<Subdomain> subdomains; ///< by cell id
  std::vector<Patch> patches;        ///< by (feature, face)
  std::vector<Interface> interfaces; ///< by (cellA, cellB)
  double minDihedralDegrees = 0;     ///< smallest dihedral angle of any tetrahedron
  double maxRadiusEdgeRatio = 0;     ///< largest circumradius / shortest edge
  double minSurfaceAngleDegrees = 0; ///< smallest angle of any cell-face triangle
};

VolumeMeshMeasures measureMesh(const VolumeMesh& mesh);

/// Names for the files: physical groups `cell:<owners joined by +>`,
/// `<feature>.<face>` and `interface:<owners>|<owners>`.
struct VolumeMeshNames {
  std::vector<std::string> featureIds;
  std::vector<std::vector<std::string>> faceNames; ///< per feature, per B-rep face
  /// A patch's name, `<feature>.<face>`, or `unnamed` (feature or face -1).
  std::string patch(int feature, int face) const;
};

/// The two files `mesh` writes, chosen by the path's extension.
enum class VolumeMeshFormat { Gmsh41, Vtu };
/// `.msh`: Gmsh41, `.vtu`: Vtu; InputError naming the path otherwise.
VolumeMeshFormat volumeMeshFormat(const std::string& path);

/// Writes the mesh as Gmsh 4.1 (.msh, ASCII) or VTK XML unstructured grid
/// (.vtu), chosen by the extension, atomically. .msh: one volume entity per
/// cell (physical group `cell:<owners>`), one surface entity per (cell, cell
/// or none, feature face) with the physical groups of its feature face and,
/// between two cells, of their interface. .vtu: tetrahedra and triangles
/// with cell data `cell`, `owners` (the owner-list id), `other` (the cell
/// across a triangle, -1) and `face` (an index into the patch names, -1 on
/// tetrahedra), the names as field data `face_names` and `owner_lists`.
/// Throws InputError naming the path for another extension or on I/O failure.
void writeVolumeMesh(const std::string& path, const VolumeMesh& mesh, const CellularModel& model,
                     const VolumeMeshNames& names);

} // namespace semform::cells
