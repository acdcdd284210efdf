#pragma once

#include "semform/cells/cellular_model.h"

#include <string>
#include <vector>

namespace semform::cells {

struct ExportOptions {
  std::string units = "mm";
  /// 'x', 'y' or 'z': also write OpenEXR slices across that axis, one per
  /// voxel layer of the model (DIR/slices/slice_<axis>_<index>.exr, channels
  /// `distance` (FLOAT, model level set) and `label` (UINT, owner-list id));
  /// 0: none.
  char slicesAxis = 0;
};

/// What an export wrote.
struct ExportSummary {
  std::string vdbPath, labelsPath, plyPath, nvdbPath;
  std::size_t boundaryTriangles = 0;
  std::vector<std::string> grids;      ///< names in model.vdb (FloatGrid level sets), in order
  std::vector<std::string> labelGrids; ///< names in labels.vdb (Int32Grid), in order
  std::size_t slices = 0;              ///< EXR slices written
};

/// Writes `dir/model.vdb` — one FloatGrid level set per feature (named by
/// feature id) and the model's level set `model` (additive features united,
/// subtractive ones removed, in precedence order): only grid types Debian's
/// pyopenvdb opens — `dir/labels.vdb` — the Int32 label grid `cells`
/// (owner-list ids) and each feature's closest-face grid (`<id>.face`) —
/// both with file metadata: units, voxel size, the owner-list table (JSON)
/// and the feature ids — `dir/model.nvdb`: model.vdb's level sets as
/// NanoVDB grids (the same values, names and transforms) — and `dir/model.ply`: the model boundary mesh wound
/// outward, each triangle labelled with the cell it bounds and the feature
/// face lying there (`<feature>.<face>`, listed in the header). EXR slices
/// carry their placement as `semform:*` header attributes (voxel size,
/// axis, index, origin index and centre of pixel (0, 0), the image axes, the
/// owner-list table). Every file is written atomically; the folder is
/// created if missing. Throws InputError naming the path on I/O failure.
ExportSummary exportModel(const std::string& dir, const std::vector<FeatureInput>& features, const CellularModel& model,
                          const std::vector<std::vector<std::string>>& faceNames, const ExportOptions& options = {});

} // namespace semform::cells
