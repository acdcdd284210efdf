#pragma once

// The model as a binary glTF 2.0 scene (SERVE.md `GET /api/scene.glb`), for
// the browser's view and any glTF viewer.

#include "semform/nurbs/tessellation.h"
#include "semform/session/session.h"

#include <cstdint>
#include <map>
#include <string>

namespace semform::session {

struct SceneOptions {
  /// Display tessellation tolerance (model units); 0: max(h / 2, 1e-3 of the
  /// model's diagonal).
  double tolerance = 0;
};

/// Display meshes kept between scenes, per feature id, while its B-rep
/// (its fingerprint) and the display tolerance stay the same: after an
/// edit only the changed features are tessellated again. A server keeps one
/// beside its session, under the same lock.
struct SceneCache {
  struct Entry {
    std::uint64_t fingerprint = 0;
    double tolerance = 0;
    nurbs::TriangleMesh mesh;
  };
  std::map<std::string, Entry> meshes;
};

/// One node and mesh per feature (node named by the feature id; extras:
/// `feature`, `class`, `additive`, `index`), in model coordinates (z up,
/// model units), flat-shaded triangles coloured by owner list (the colours
/// of `semform render`). Its first primitive (material "part", opaque) is
/// the feature's share of the part as made: the pieces of its triangles
/// with material on one side and none on the other, split in four down to a
/// voxel near other features, normals out of the material (a hole's walls
/// face into the hole; the face a hole opens in is open there), coloured by
/// the material cell there. A subtractive feature's whole surface follows
/// (material "void", translucent), coloured by the cells just inside it.
/// The scene's extras carry the owner-list table and its colours
/// (`owner_lists`: [{owners: [ids], colour: "#rrggbb", on_part: bool}],
/// on_part false for a list seen only on a void's volume).
/// Throws what the session throws when the model does not solve.
std::string sceneGlb(Session& session, const SceneOptions& options = {}, SceneCache* cache = nullptr);

} // namespace semform::session
