#pragma once

// Text in the pictures `semform render` writes (legend labels), drawn with
// FreeType (Debian libfreetype-dev) from a TrueType font of Debian's
// fonts-dejavu-core (or fonts-liberation). Internal to cells.

#include <array>
#include <memory>
#include <string>
#include <vector>

namespace semform::cells {

class TextPainter {
public:
  /// Loads the first font found at `pixelHeight`; ok() is false when none is.
  explicit TextPainter(int pixelHeight);
  ~TextPainter();
  TextPainter(const TextPainter&) = delete;
  TextPainter& operator=(const TextPainter&) = delete;

  bool ok() const;
  /// The font file in use ("" when none).
  const std::string& font() const;
  /// Advance width of `text` in pixels (UTF-8; characters outside the font draw as its missing glyph).
  int width(const std::string& text) const;
  /// Draws `text` with its baseline at (x, baseline) into an RGB image of
  /// `w` × `h` pixels, blending by the glyph coverage; clipped to the image.
  void draw(std::vector<unsigned char>& rgb, int w, int h, int x, int baseline, const std::string& text,
            const std::array<unsigned char, 3>& colour) const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace semform::cells
