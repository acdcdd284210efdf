#include "text.h"

#include <algorithm>
#include <ft2build.h>
#include FT_FREETYPE_H
#include <filesystem>

namespace semform::cells {

namespace {
/// Where Debian puts the sans-serif fonts it ships.
const char* kFonts[] = {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
                        "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
                        "/usr/share/fonts/truetype/liberation2/LiberationSans-Regular.ttf"};

/// The code points of a UTF-8 string (a malformed byte stands for itself).
std::vector<unsigned> codePoints(const std::string& s) {
  std::vector<unsigned> out;
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    const int n = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 1;
    unsigned cp = n == 1 ? c : c & (0x7Fu >> n);
    bool good = i + static_cast<std::size_t>(n) <= s.size();
    for (int k = 1; good && k < n; ++k) {
      const auto d = static_cast<unsigned char>(s[i + static_cast<std::size_t>(k)]);
      good = (d >> 6) == 2;
      cp = (cp << 6) | (d & 0x3Fu);
    }
    out.push_back(good ? cp : c);
    i += good ? static_cast<std::size_t>(n) : 1;
  }
  return out;
}
} // namespace

struct TextPainter::Impl {
  FT_Library lib = nullptr;
  FT_Face face = nullptr;
  std::string font;
};

TextPainter::TextPainter(int pixelHeight) : impl_(std::make_unique<Impl>()) {
  if (FT_Init_FreeType(&impl_->lib) != 0) {
    impl_->lib = nullptr;
    return;
  }
  std::error_code ec;
  for (const char* f : kFonts) {
    if (!std::filesystem::exists(f, ec))
      continue;
    if (FT_New_Face(impl_->lib, f, 0, &impl_->face) == 0 &&
        FT_Set_Pixel_Sizes(impl_->face, 0, static_cast<FT_UInt>(pixelHeight)) == 0) {
      impl_->font = f;
      return;
    }
    if (impl_->face)
      FT_Done_Face(impl_->face);
    impl_->face = nullptr;
  }
}

TextPainter::~TextPainter() {
  if (impl_->face)
    FT_Done_Face(impl_->face);
  if (impl_->lib)
    FT_Done_FreeType(impl_->lib);
}

bool TextPainter::ok() const {
  return impl_->face != nullptr;
}
const std::string& TextPainter::font() const {
  return impl_->font;
}

int TextPainter::width(const std::string& text) const {
  if (!ok())
    return 0;
  long w = 0;
  for (unsigned cp : codePoints(text))
    if (FT_Load_Char(impl_->face, cp, FT_LOAD_DEFAULT) == 0)
      w += impl_->face->glyph->advance.x >> 6;
  return static_cast<int>(w);
}

void TextPainter::draw(std::vector<unsigned char>& rgb, int w, int h, int x, int baseline, const std::string& text,
                       const std::array<unsigned char, 3>& colour) const {
  if (!ok())
    return;
  int pen = x;
  for (unsigned cp : codePoints(text)) {
    if (FT_Load_Char(impl_->face, cp, FT_LOAD_RENDER) != 0)
      continue;
    const FT_GlyphSlot g = impl_->face->glyph;
    const FT_Bitmap& b = g->bitmap;
    for (unsigned row = 0; row < b.rows; ++row)
      for (unsigned col = 0; col < b.width; ++col) {
        const int px = pen + g->bitmap_left + static_cast<int>(col);
        const int py = baseline - g->bitmap_top + static_cast<int>(row);
        if (px < 0 || py < 0 || px >= w || py >= h)
          continue;
        const double a =
            b.buffer[static_cast<std::size_t>(row) * static_cast<std::size_t>(std::abs(b.pitch)) + col] / 255.0;
        unsigned char* p = &rgb[static_cast<std::size_t>((py * w + px) * 3)];
        for (int k = 0; k < 3; ++k)
          p[k] = static_cast<unsigned char>(p[k] * (1 - a) + colour[static_cast<std::size_t>(k)] * a + 0.5);
      }
    pen += static_cast<int>(g->advance.x >> 6);
  }
}

} // namespace semform::cells
