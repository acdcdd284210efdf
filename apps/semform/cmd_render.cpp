// `semform render MODEL --out FILE.png` (CLI.md): a picture of the model.

#include "cli_common.h"
#include "semform/cells/render.h"
#include "semform/kernel/feature_model.h"
#include "semform/session/session.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <iostream>

namespace semform::cli {

namespace {
const char* kRenderUsage =
    "semform render MODEL --out FILE.png [--view iso|top|bottom|front|back|left|right|AZ,EL] [--size WxH]";
}

int runRender(std::vector<std::string> args) {
  CommandLine cl(kRenderUsage,
                 "\n\nRay-casts the model boundary, coloured by the owner list of the cell behind it, with a legend\n"
                 "naming the features of each owner list (also stored in the PNG's 'semform-legend' text chunk and\n"
                 "printed here); the faces of features that violate their classes are hatched red.\n");
  const std::string& out = cl.option("--out");
  const std::string& view = cl.option("--view");
  const std::string& size = cl.option("--size");
  const std::string& modelPath = cl.positional("MODEL");
  if (!cl.parse(args))
    return kExitOk;
  const CommonOptions& common = cl.common();
  if (out.empty())
    throw UsageError{std::string("--out is required\nusage: ") + kRenderUsage};
  // The picture is a PNG: a file named otherwise would lie about its contents.
  {
    std::string ext = std::filesystem::path(out).extension().string();
    for (char& ch : ext)
      ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    if (ext != ".png")
      throw UsageError{"--out " + out + ": render writes PNG pictures; name the file .png"};
  }
  cells::RenderOptions ro;
  if (!view.empty())
    ro.view = view;
  if (!size.empty() && std::sscanf(size.c_str(), "%dx%d", &ro.width, &ro.height) != 2)
    throw UsageError{"--size expects WxH, e.g. 800x600"};
  session::SessionOptions so = sessionOptions(common);
  so.exactTier = false; // a picture: the checks' sampling is fine enough
  session::Session session = session::Session::load(modelPath, so);
  session.checkMemory(implicit::MemoryStage::Render);
  const cells::CellularModel& cm = session.cellularModel();
  const auto& inputs = session.sampled();
  // Violated features are marked in the picture (the checks `semform check` runs).
  for (const auto& v : session.checkReport().violations)
    for (std::size_t k = 0; k < inputs.size(); ++k)
      if (inputs[k].id == v.feature && std::none_of(ro.violated.begin(), ro.violated.end(), [&](const auto& e) {
            return e.first == static_cast<int>(k) && e.second == validity::kindName(v.kind);
          }))
        ro.violated.emplace_back(static_cast<int>(k), validity::kindName(v.kind));
  const auto sum = cells::renderModel(out, inputs, cm, ro);
  if (!common.quiet) {
    std::cout << "wrote " << out << "\n";
    for (const auto& [list, col] : sum.legend) {
      std::string names;
      for (int f : list)
        names += (names.empty() ? "" : " + ") + inputs[static_cast<std::size_t>(f)].id;
      std::printf("  #%02x%02x%02x  %s\n", col[0], col[1], col[2], names.c_str());
    }
    for (const auto& [f, kind] : ro.violated)
      std::printf("  violated: %s (%s), hatched red\n", inputs[static_cast<std::size_t>(f)].id.c_str(), kind.c_str());
    if (sum.font.empty())
      std::cerr << "semform render: no font found (Debian's fonts-dejavu-core): the legend in the picture has no "
                   "names\n";
  }
  return kExitOk;
}

} // namespace semform::cli
