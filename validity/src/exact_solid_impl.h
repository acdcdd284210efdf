#pragma once

// Internal: what an ExactSolid holds, CGAL types included; for the two
// translation units that work on it (exact_solid.cpp: membership,
// distances, self-intersection; exact_csg.cpp: booleans).

#include "exact_solid.h"

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>
#include <mutex>
#include <optional>
#include <vector>

namespace semform::validity {

namespace cgal {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;
using Primitive = CGAL::AABB_face_graph_triangle_primitive<Mesh>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;
using Side = CGAL::Side_of_triangle_mesh<Mesh, K, CGAL::Default, Tree>;
} // namespace cgal

struct ExactSolid::Impl {
  nurbs::Brep brep;
  nurbs::TriangleMesh tri;
  cgal::Mesh mesh;         ///< the tessellation as a CGAL mesh (whole only when `side` is set)
  std::vector<int> faceOf; ///< B-rep face per CGAL face index
  std::optional<cgal::Tree> tree;
  std::optional<cgal::Side> side; ///< null when the mesh is not a closed manifold
  nurbs::Box3 bounds;
  double tolerance = 0;     ///< the tessellation's wanted error bound
  double meanThickness = 0; ///< 2 · |volume| / area of the tessellation
  std::once_flag selfOnce;
  std::optional<Vec3> self; ///< a point of a self-intersection, once looked for
};

} // namespace semform::validity
