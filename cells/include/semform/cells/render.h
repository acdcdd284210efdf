#pragma once

#include "semform/cells/cellular_model.h"

#include <array>
#include <string>
#include <vector>

namespace semform::cells {

struct RenderOptions {
  int width = 800, height = 600;
  /// Camera: "iso" (default), "top", "bottom", "front", "back", "left",
  /// "right", or "AZ,EL" in degrees (azimuth about +z from +x, elevation).
  std::string view = "iso";
  /// Cells to highlight (e.g. where violations are), drawn in red.
  std::vector<int> highlightCells;
  /// Violated features (index into the features, what broke): their faces
  /// are hatched red and the legend names them.
  std::vector<std::pair<int, std::string>> violated;
};

/// What was drawn: the colour of every owner list seen, for a legend.
struct RenderSummary {
  std::vector<std::pair<std::vector<int>, std::array<unsigned char, 3>>> legend; ///< owner list -> RGB
  /// The font the legend's names were drawn with; "" when no font was found
  /// (the legend is then colour swatches only, its names in the text chunk).
  std::string font;
};

/// The colour of an owner list, from the ids of its features: the same
/// features keep their colour across edits, whatever number their list has
/// in CellularModel::ownerLists(). Hue, lightness and saturation come from a
/// hash of the ids (neighbouring lists rarely share a hue), the hue always
/// at least 40 degrees from red, the violation colour; grey for the empty
/// list. The picture and the browser scene use the same colours.
std::array<unsigned char, 3> ownerListColour(const std::vector<std::string>& ownerIds);

/// Ray-casts the model boundary (OpenVDB's level-set ray intersector on the
/// model level set), shades it, colours each hit by the owner list of the
/// material cell behind it, hatches the faces of violated features red,
/// draws a legend under the picture (a swatch and the feature names of
/// every owner list drawn, in table order, and a line naming the violated
/// features) and writes a PNG (libpng) atomically. Throws InputError
/// for a bad view, size or path.
RenderSummary renderModel(const std::string& pngPath, const std::vector<FeatureInput>& features,
                          const CellularModel& model, const RenderOptions& options = {});

} // namespace semform::cells
