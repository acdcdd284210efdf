#pragma once

#include "semform/cells/cellular_model.h"

#include <string>
#include <vector>

namespace semform::cells {

struct ExportOptions {
  std::string units = "mm";
};

/// What an export wrote.
struct ExportSummary {
  std::string vdbPath, plyPath;
  std::size_t boundaryTriangles = 0;
  std::vector<std::string> grids; ///< names in the .vdb, in order
};

/// Writes `dir/model.vdb` — one FloatGrid level set per feature (named by
/// feature id) with its Int32 closest-face grid (`<id>.face`), the model's
/// level set `model` (additive features united, subtractive ones removed, in
/// precedence order) and the Int32 label grid `cells` (owner-list ids),
/// with file metadata: units, voxel size, the owner-list table (JSON) and
/// the feature ids — and `dir/model.ply`: the model boundary mesh, each
/// triangle labelled with the cell it bounds and the feature face lying
/// there (`<feature>.<face>`, listed in the header). Both files are written
/// atomically; the folder is created if missing. Throws InputError naming
/// the path on I/O failure.
ExportSummary exportModel(const std::string& dir, const std::vector<FeatureInput>& features, const CellularModel& model,
                          const std::vector<std::vector<std::string>>& faceNames, const ExportOptions& options = {});

} // namespace semform::cells
