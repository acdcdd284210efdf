#include "semform/cells/render.h"

#include "cellular_model_internal.h"
#include "semform/nurbs/atomic_write.h"
#include "semform/nurbs/error.h"
#include "text.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <openvdb/tools/RayIntersector.h>
#include <png.h>
#include <sstream>

namespace semform::cells {

namespace {

Vec3 viewDirection(const std::string& view) {
  double az = -45, el = 30;
  if (view == "iso") {
  } else if (view == "top") {
    az = -90, el = 89.9;
  } else if (view == "bottom") {
    az = -90, el = -89.9;
  } else if (view == "front") {
    az = -90, el = 0;
  } else if (view == "back") {
    az = 90, el = 0;
  } else if (view == "left") {
    az = 180, el = 0;
  } else if (view == "right") {
    az = 0, el = 0;
  } else {
    const auto comma = view.find(',');
    char* end = nullptr;
    if (comma == std::string::npos)
      throw InputError("view",
                       "expected iso, top, bottom, front, back, left, right or AZ,EL (degrees), got '" + view + "'");
    az = std::strtod(view.substr(0, comma).c_str(), &end);
    if (*end)
      throw InputError("view", "azimuth is not a number in '" + view + "'");
    el = std::strtod(view.substr(comma + 1).c_str(), &end);
    if (*end || std::abs(el) > 90)
      throw InputError("view", "elevation must be a number in [-90, 90] in '" + view + "'");
  }
  const double a = az * std::numbers::pi / 180, e = el * std::numbers::pi / 180;
  // Direction from the model towards the camera.
  return Vec3(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
}

void pngWrite(png_structp png, png_bytep data, png_size_t len) {
  auto* out = static_cast<std::ostream*>(png_get_io_ptr(png));
  out->write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(len));
}
void pngFlush(png_structp) {}

} // namespace

RenderSummary renderModel(const std::string& path, const std::vector<FeatureInput>& features, const CellularModel& cm,
                          const RenderOptions& o) {
  if (o.width < 16 || o.height < 16 || o.width > 8192 || o.height > 8192)
    throw InputError("size", "the picture must be 16 to 8192 pixels a side");
  const Vec3 toCam = viewDirection(o.view);
  const auto model = modelLevelSet(features);
  const openvdb::CoordBBox ib = model->evalActiveVoxelBoundingBox();
  const auto lo = model->transform().indexToWorld(ib.min()), hi = model->transform().indexToWorld(ib.max());
  const Vec3 lo3(lo.x(), lo.y(), lo.z()), hi3(hi.x(), hi.y(), hi.z());
  const Vec3 centre = 0.5 * (lo3 + hi3);
  const double radius = 0.5 * (hi3 - lo3).norm();
  // Orthographic camera looking along -toCam.
  const Vec3 up0 = std::abs(toCam.z()) > 0.99 ? Vec3::UnitY() : Vec3::UnitZ();
  const Vec3 right = up0.cross(toCam).normalized(), up = toCam.cross(right);
  const double aspect = static_cast<double>(o.width) / o.height;
  const double halfH = 1.1 * radius, halfW = halfH * aspect;
  const int W = o.width;
  std::vector<unsigned char> img(static_cast<std::size_t>(W * o.height * 3), 255);
  std::vector<char> isViolated(features.size(), 0);
  for (const auto& [f, kind] : o.violated)
    if (f >= 0 && static_cast<std::size_t>(f) < features.size())
      isViolated[static_cast<std::size_t>(f)] = 1;
  const auto ownedByViolated = [&](int c) {
    if (c < 0 || o.violated.empty())
      return false;
    for (int f : cm.cells()[static_cast<std::size_t>(c)].owners)
      if (isViolated[static_cast<std::size_t>(f)])
        return true;
    return false;
  };
  // Each owner list's colour, from its features' ids, neighbours apart (one more, grey: a list not found).
  std::vector<std::string> featureIds;
  for (const auto& f : features)
    featureIds.push_back(f.id);
  std::vector<std::array<unsigned char, 3>> listColours = ownerListColours(cm, featureIds);
  listColours.push_back(ownerListColour({}));
  openvdb::tools::LevelSetRayIntersector<openvdb::FloatGrid> ray(*model);
  const Vec3 light = (toCam + 0.5 * up + 0.3 * right).normalized();
  std::vector<int> used;
  for (int py = 0; py < o.height; ++py)
    for (int px = 0; px < W; ++px) {
      const double sx = ((px + 0.5) / W * 2 - 1) * halfW, sy = (1 - (py + 0.5) / o.height * 2) * halfH;
      const Vec3 origin = centre + sx * right + sy * up + 2 * radius * toCam;
      const openvdb::math::Ray<double> r(openvdb::Vec3d(origin.x(), origin.y(), origin.z()),
                                         openvdb::Vec3d(-toCam.x(), -toCam.y(), -toCam.z()));
      openvdb::Vec3d hit, normal;
      unsigned char* pix = &img[static_cast<std::size_t>((py * W + px) * 3)];
      if (!ray.intersectsWS(r, hit, normal)) {
        pix[0] = pix[1] = pix[2] = 245;
        continue;
      }
      Vec3 n(normal.x(), normal.y(), normal.z());
      if (n.norm() > 0)
        n.normalize();
      if (n.dot(toCam) < 0)
        n = -n;
      const double shade = 0.35 + 0.65 * std::max(0.0, n.dot(light));
      // The material cell just behind the boundary.
      const Vec3 p(hit.x(), hit.y(), hit.z());
      const int cell = cm.cellBehind(p, n, [](const Cell& c) { return c.material; });
      int listId = 0;
      if (cell >= 0) {
        const auto& owners = cm.cells()[static_cast<std::size_t>(cell)].owners;
        const auto& lists = cm.ownerLists();
        listId = static_cast<int>(std::find(lists.begin(), lists.end(), owners) - lists.begin());
        if (std::find(used.begin(), used.end(), listId) == used.end())
          used.push_back(listId);
      }
      std::array<unsigned char, 3> col = listColours[static_cast<std::size_t>(listId)];
      if (cell >= 0 && std::find(o.highlightCells.begin(), o.highlightCells.end(), cell) != o.highlightCells.end())
        col = {230, 30, 30};
      // A violated feature's faces: the material behind them is its own
      // (additive) or the space in front of them is (subtractive).
      if (ownedByViolated(cell) || ownedByViolated(cm.cellAt(p + 0.5 * cm.voxelSize() * n))) {
        if (((px + py) / 4) % 2 == 0)
          col = {225, 25, 25};
        else // between the stripes: the owner colour, half-way to red
          col = {static_cast<unsigned char>((col[0] + 225) / 2), static_cast<unsigned char>(col[1] / 2),
                 static_cast<unsigned char>(col[2] / 2)};
      }
      for (int k = 0; k < 3; ++k)
        pix[k] = static_cast<unsigned char>(std::min(255.0, col[static_cast<std::size_t>(k)] * shade));
    }
  // The legend under the picture: a swatch and the names of every owner
  // list drawn, in table order, in columns; first a line naming the
  // violated features. Without a font, swatches only (a strip).
  std::sort(used.begin(), used.end());
  RenderSummary sum;
  for (int id : used)
    sum.legend.emplace_back(cm.ownerLists()[static_cast<std::size_t>(id)], listColours[static_cast<std::size_t>(id)]);
  const auto listName = [&](const std::vector<int>& list) {
    std::string names;
    for (int f : list)
      names += (names.empty() ? "" : " + ") + features[static_cast<std::size_t>(f)].id;
    return names.empty() ? std::string("(no owner)") : names;
  };
  std::string violatedLine;
  for (const auto& [f, kind] : o.violated)
    if (f >= 0 && static_cast<std::size_t>(f) < features.size())
      violatedLine +=
          (violatedLine.empty() ? "violated: " : ", ") + features[static_cast<std::size_t>(f)].id + " (" + kind + ")";
  const TextPainter painter(12);
  const int lineH = 17;
  int cols = 1, rows = 0, colW = W;
  if (painter.ok()) {
    int widest = 0;
    for (const auto& [list, col] : sum.legend)
      widest = std::max(widest, painter.width(listName(list)));
    colW = std::min(W, widest + 30);
    cols = std::max(1, W / std::max(1, colW));
    rows = static_cast<int>((sum.legend.size() + static_cast<std::size_t>(cols) - 1) / static_cast<std::size_t>(cols));
    sum.font = painter.font();
  }
  const int legendH = painter.ok() ? 6 + lineH * (rows + (violatedLine.empty() ? 0 : 1)) : std::max(12, o.height / 20);
  const int H = o.height + legendH;
  img.resize(static_cast<std::size_t>(W * H * 3), 255);
  const auto fill = [&](int x0, int y0, int x1, int y1, const std::array<unsigned char, 3>& col) {
    for (int py = std::max(0, y0); py < std::min(H, y1); ++py)
      for (int px = std::max(0, x0); px < std::min(W, x1); ++px)
        for (int c = 0; c < 3; ++c)
          img[static_cast<std::size_t>((py * W + px) * 3 + c)] = col[static_cast<std::size_t>(c)];
  };
  if (painter.ok()) {
    int y = o.height + 4;
    if (!violatedLine.empty()) {
      fill(6, y + 3, 18, y + 15, {225, 25, 25});
      painter.draw(img, W, H, 24, y + 13, violatedLine, {190, 20, 20});
      y += lineH;
    }
    for (std::size_t k = 0; k < sum.legend.size(); ++k) {
      const int cx = static_cast<int>(k % static_cast<std::size_t>(cols)) * colW;
      const int cy = y + static_cast<int>(k / static_cast<std::size_t>(cols)) * lineH;
      fill(cx + 6, cy + 3, cx + 18, cy + 15, sum.legend[k].second);
      painter.draw(img, W, H, cx + 24, cy + 13, listName(sum.legend[k].first), {30, 30, 30});
    }
  } else {
    const int sw = used.empty() ? W : std::max(1, W / static_cast<int>(used.size()));
    for (std::size_t k = 0; k < used.size(); ++k)
      fill(static_cast<int>(k) * sw + 2, o.height + 2, std::min(W, static_cast<int>(k + 1) * sw) - 2, H - 2,
           sum.legend[k].second);
  }
  // The legend also goes into a PNG text chunk, for tools and tests.
  std::string legendText;
  for (const auto& [list, col] : sum.legend) {
    std::string names;
    for (int f : list)
      names += (names.empty() ? "" : "+") + features[static_cast<std::size_t>(f)].id;
    char buf[16];
    std::snprintf(buf, sizeof buf, "#%02x%02x%02x", col[0], col[1], col[2]);
    legendText += std::string(buf) + " " + names + "\n";
  }
  if (!violatedLine.empty())
    legendText += violatedLine + "\n";
  // PNG via libpng, written atomically. (Nothing with a destructor lives
  // between setjmp and the end of encoding.)
  writeFileAtomically(
      path,
      [&](std::ostream& out) {
        png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
        png_infop info = png ? png_create_info_struct(png) : nullptr;
        if (!png || !info)
          throw InputError(path, "cannot start the PNG encoder");
        if (setjmp(png_jmpbuf(png))) {
          png_destroy_write_struct(&png, &info);
          throw InputError(path, "PNG encoding failed");
        }
        png_set_write_fn(png, &out, pngWrite, pngFlush);
        png_set_IHDR(png, info, static_cast<png_uint_32>(W), static_cast<png_uint_32>(H), 8, PNG_COLOR_TYPE_RGB,
                     PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
        png_text text[1];
        text[0].compression = PNG_TEXT_COMPRESSION_NONE;
        text[0].key = const_cast<char*>("semform-legend");
        text[0].text = const_cast<char*>(legendText.c_str());
        png_set_text(png, info, text, 1);
        png_write_info(png, info);
        for (int y = 0; y < H; ++y)
          png_write_row(png, &img[static_cast<std::size_t>(y * W * 3)]);
        png_write_end(png, nullptr);
        png_destroy_write_struct(&png, &info);
      },
      true);
  return sum;
}

} // namespace semform::cells
