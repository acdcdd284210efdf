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

/// The colour an owner list has on its own, from the ids of its features:
/// hue, lightness and saturation from a hash of the ids, the hue always at
/// least 40 degrees from red, the violation colour; grey for the empty list.
std::array<unsigned char, 3> ownerListColour(const std::vector<std::string>& ownerIds);

/// The colour of each of the model's owner lists (by index in
/// cm.ownerLists(); `featureIds` by feature index): its own colour
/// (ownerListColour), its hue moved, in steps of 5 degrees, as little as
/// makes it at least 40 degrees from the lists whose material cells share a
/// face with its own and that come before it — lists of fewer features
/// first, then by the hash of their ids — where such a hue exists. The same
/// features keep their colour across edits, whatever number their list has,
/// unless a neighbour placed before them changed; a list an edit adds (a new
/// hole in the base: base + hole) moves away from its neighbours. The
/// picture and the browser scene use these colours.
std::vector<std::array<unsigned char, 3>> ownerListColours(const CellularModel& cm,
                                                           const std::vector<std::string>& featureIds);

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
