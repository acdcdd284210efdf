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
/// `feature`, `class`, `additive`, `index`), flat-shaded triangles coloured
/// per triangle by the owner list of the cell just inside the feature's
/// face there (the colours of `semform render`), in model coordinates
/// (z up, model units). Additive features use an opaque material,
/// subtractive ones a translucent one. The scene's extras carry the owner-list
/// table and its colours (`owner_lists`: [{owners: [ids], colour: "#rrggbb"}]).
/// Throws what the session throws when the model does not solve.
std::string sceneGlb(Session& session, const SceneOptions& options = {}, SceneCache* cache = nullptr);

} // namespace semform::session
