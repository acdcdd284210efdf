// The semform CLI run as a user runs it: real files in, exit code, stdout
// JSON and stderr messages out.

#include "semform/nurbs/error.h"
#include "test_util.h"

#include <ImfChannelList.h>
#include <ImfDoubleAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfStringAttribute.h>
#include <ImfVecAttribute.h>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nanovdb/NanoVDB.h>
#include <nanovdb/util/IO.h>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <sys/wait.h>

namespace {

struct CliRun {
  int code = -1;
  std::string out, err;
};

/// A run of `binary` (default: the executable) with `args`.
CliRun run(const std::string& args, const std::string& binary = SEMFORM_BIN) {
  const auto errPath = std::filesystem::temp_directory_path() / ("semform_cli_err_" + std::to_string(::getpid()));
  const std::string cmd = binary + " " + args + " 2>" + errPath.string();
  CliRun r;
  FILE* p = ::popen(cmd.c_str(), "r");
  std::array<char, 4096> buf{};
  std::size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0)
    r.out.append(buf.data(), n);
  const int status = ::pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream e(errPath);
  r.err.assign(std::istreambuf_iterator<char>(e), {});
  std::filesystem::remove(errPath);
  return r;
}

std::string writeTemp(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("semform_cli_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(path) << text;
  return path.string();
}

const std::string kSrc = SEMFORM_SOURCE_DIR;

/// Removes what this test process left in the temporary folder (files and
/// folders named semform_*_<pid>*), whatever the tests did.
struct TempCleanup : ::testing::Environment {
  void TearDown() override {
    const std::string pid = "_" + std::to_string(::getpid());
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(std::filesystem::temp_directory_path(), ec)) {
      const std::string name = e.path().filename().string();
      if (name.rfind("semform_", 0) == 0 && name.find(pid) != std::string::npos)
        std::filesystem::remove_all(e.path(), ec);
    }
  }
};
[[maybe_unused]] ::testing::Environment* const kCleanup = ::testing::AddGlobalTestEnvironment(new TempCleanup);

} // namespace

TEST(Cli, EvalCliMdExample) {
  const CliRun r = run("nurbs eval " + kSrc + "/examples/nurbs/eval.json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const auto& c = j["curves"][0];
  EXPECT_EQ(c["id"], "quarter_circle");
  ASSERT_EQ(c["results"].size(), 4u);
  for (const auto& res : c["results"]) {
    const auto& p = res["point"];
    EXPECT_NEAR(std::hypot(p[0].get<double>(), p[1].get<double>()), 1.0, 1e-14);
    EXPECT_EQ(res["derivatives"].size(), 3u);
  }
  // C'(0) = (0, √2, 0) for this quarter circle.
  EXPECT_NEAR(c["results"][0]["derivatives"][1][1].get<double>(), std::sqrt(2.0), 1e-14);
  const auto& s = j["surfaces"][0]["results"][0];
  EXPECT_NEAR(s["point"][2].get<double>(), 0.25, 1e-15);
  // derivatives[k][l] = d^(k+l) S / du^k dv^l; S_u = (1, 0, v), S_v = (0, 1, u), S_uv = (0, 0, 1).
  EXPECT_NEAR(s["derivatives"][1][0][2].get<double>(), 0.5, 1e-15);
  EXPECT_NEAR(s["derivatives"][0][1][1].get<double>(), 1.0, 1e-15);
  EXPECT_NEAR(s["derivatives"][1][1][2].get<double>(), 1.0, 1e-15);
}

TEST(Cli, EvalErrorsNameTheCurveAndItem) {
  const std::string base = R"({"curves": [{"id": "c1", "degree": 2, "knots": [0, 0, 0, 1, 1, 1],
     "control_points": [[1, 0, 0], [1, 1, 0], [0, 1, 0]], "weights": WEIGHTS, "evaluate": EVAL}]})";
  const auto make = [&](const std::string& w, const std::string& e) {
    std::string s = base;
    s.replace(s.find("WEIGHTS"), 7, w);
    s.replace(s.find("EVAL"), 4, e);
    return writeTemp("bad.json", s);
  };
  struct Case {
    std::string weights, eval, expect;
  };
  for (const Case& c : std::vector<Case>{{"[1, 0, 1]", "[0]", "/curves/0/weights/1"},
                                         {"[1, -1, 1]", "[0]", "/curves/0/weights/1"},
                                         {"[1, 1, 1]", "[0, 1.5]", "/curves/0/evaluate/1"},
                                         {"[1, 1]", "[0]", "/curves/0/weights"}}) {
    const CliRun r = run("nurbs eval " + make(c.weights, c.eval));
    EXPECT_EQ(r.code, 2) << c.weights << " " << c.eval;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("c1"), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty()) << "no half-written output on error";
  }
  const CliRun unknown = run("nurbs eval " + writeTemp("u.json", R"({"curves": [], "surface": []})"));
  EXPECT_EQ(unknown.code, 2);
  EXPECT_NE(unknown.err.find("unknown field 'surface'"), std::string::npos) << unknown.err;
  const CliRun dup = run("nurbs eval " + writeTemp("d.json", R"({"curves": [], "curves": []})"));
  EXPECT_EQ(dup.code, 2);
  EXPECT_NE(dup.err.find("duplicate key"), std::string::npos) << dup.err;
  const CliRun syntax = run("nurbs eval " + writeTemp("s.json", "{\"curves\": [\n  1,\n}"));
  EXPECT_EQ(syntax.code, 2);
  EXPECT_NE(syntax.err.find("line 3"), std::string::npos) << syntax.err;
  const CliRun knots =
      run("nurbs eval " + writeTemp("k.json", R"({"curves": [{"id": "k", "degree": 1, "knots": [0, 0, 0.7, 0.5, 1, 1],
     "control_points": [[0,0,0],[1,0,0],[2,0,0],[3,0,0]]}]})"));
  EXPECT_EQ(knots.code, 2);
  EXPECT_NE(knots.err.find("/curves/0/knots/3"), std::string::npos) << knots.err;
  EXPECT_EQ(run("nurbs eval /nonexistent.json").code, 2);
  EXPECT_EQ(run("frobnicate").code, 2);
}

TEST(Cli, TessellateWritesAWatertightMesh) {
  const auto out = std::filesystem::temp_directory_path() / ("semform_cli_boss_" + std::to_string(::getpid()) + ".ply");
  const CliRun r =
      run("nurbs tessellate " + kSrc + "/examples/nurbs/freeform_boss.json --out " + out.string() + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["watertight"].get<bool>());
  EXPECT_LE(j["error_bound"].get<double>(), 0.01);
  EXPECT_EQ(j["faces"], (nlohmann::json{"start", "end", "lateral"}));
  EXPECT_NEAR(j["mesh_volume"].get<double>(), j["volume"].get<double>(), 2 * j["area"].get<double>() * 0.01);
  EXPECT_TRUE(std::filesystem::exists(out));
  std::filesystem::remove(out);
  // A profile that is not closed: exit 2 naming the pointer; no file written.
  const auto bad =
      writeTemp("open.json", R"({"solid": {"extrude": {"profile": {"through": [[0,0,0],[1,0,0],[1,1,0],[0,1,0]]},
      "direction": [0,0,1], "distance": 1}}})");
  const CliRun e = run("nurbs tessellate " + bad + " --out " + out.string());
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.err.find("/solid/extrude"), std::string::npos) << e.err;
  EXPECT_NE(e.err.find("not closed"), std::string::npos) << e.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_EQ(run("nurbs tessellate " + bad).code, 2); // --out missing
}

TEST(Cli, SolveReportsWorldPointsAndExactMeasures) {
  const auto mesh =
      std::filesystem::temp_directory_path() / ("semform_cli_solve_" + std::to_string(::getpid()) + ".obj");
  const CliRun r = run("solve " + kSrc + "/examples/freeform_boss.json --json --mesh " + mesh.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["features"].size(), 3u);
  const auto& base = j["features"][0];
  EXPECT_EQ(base["id"], "base");
  EXPECT_EQ(base["class"], "Block");
  EXPECT_NEAR(base["volume"].get<double>(), 100.0 * 60 * 20, 1e-6);
  EXPECT_NEAR(base["area"].get<double>(), 2 * (100.0 * 60 + 100 * 20 + 60 * 20), 1e-6);
  EXPECT_EQ(base["faces"], (nlohmann::json{"bottom", "top", "side"}));
  const auto& boss = j["features"][1];
  EXPECT_NEAR(boss["points"]["a"][0].get<double>(), 40, 1e-9);
  EXPECT_NEAR(boss["points"]["a"][2].get<double>(), 20, 1e-9);
  EXPECT_NEAR(boss["parameters"]["height"].get<double>(), 10, 0);
  EXPECT_TRUE(std::filesystem::exists(mesh));
  std::filesystem::remove(mesh);
  // Bad model: exit 2, the file and JSON pointer named, nothing on stdout.
  const auto bad =
      writeTemp("badmodel.json", R"({"semform": 1, "features": [{"id": "b", "class": "Nope", "placement": {}}]})");
  const CliRun e = run("solve " + bad + " --json");
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.err.find("#/features/0/class"), std::string::npos) << e.err;
  EXPECT_TRUE(e.out.empty());
  // A feature whose shape cannot be built: exit 2 naming the feature and the stage.
  const std::string text =
      R"({"semform": 1, "include": [")" + kSrc + R"(/examples/classes/standard.json"], "features": [
      {"id": "base", "class": "Block", "params": {"length": 0}, "placement": {}}]})";
  const CliRun s2 = run("solve " + writeTemp("degenerate.json", text));
  EXPECT_EQ(s2.code, 2);
  EXPECT_NE(s2.err.find("feature 'base'"), std::string::npos) << s2.err;
  EXPECT_NE(s2.err.find("[stage: "), std::string::npos) << s2.err;
  EXPECT_EQ(run("solve").code, 2);
}

TEST(Cli, CellsVoxelOnlyHasNoBound) {
  const CliRun r = run("cells " + kSrc + "/examples/freeform_boss.json --json --voxel-only");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_FALSE(j["overlaps"].empty());
  for (const auto& o : j["overlaps"])
    EXPECT_TRUE(o["volume_bound"].is_null());
  EXPECT_FALSE(j["features"][0].contains("level_set_volume")) << "measures only with --measures";
  const CliRun m = run("cells " + kSrc + "/examples/freeform_boss.json --json --measures");
  ASSERT_EQ(m.code, 0) << m.err;
  EXPECT_NEAR(nlohmann::json::parse(m.out)["features"][0]["level_set_volume"].get<double>(), 120000, 0.01 * 120000);
}

// Features that only meet — a blend tangent to its boss, bosses standing on
// a plate — are not overlaps, though their tessellations may graze each
// other within the tessellation error.
TEST(Cli, CellsDoesNotListTangentOrStandingContacts) {
  const CliRun r = run("cells " + kSrc + "/examples/lofted_and_swept.json --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["overlaps"].size(), 1u) << j["overlaps"].dump();
  EXPECT_EQ(j["overlaps"][0]["features"], (nlohmann::json{"base", "handle"}));
  const CliRun p = run("cells " + kSrc + "/examples/perforated_plate.json --json");
  ASSERT_EQ(p.code, 0) << p.err;
  const auto plate = nlohmann::json::parse(p.out);
  for (const auto& o : plate["overlaps"])
    EXPECT_GT(o["volume"].get<double>(), 1.0) << o.dump(); // the holes through the plate; no boss on it
}

// `cells --gap G`: two posts standing on a block 0.4 apart, a rod 1.3
// above it (examples/clearance.json): contacts with their area, clearances
// with the exact distance, closest first; bad gaps refused by name.
TEST(Cli, CellsGapListsContactsAndClearances) {
  const double pi = 3.14159265358979323846;
  const CliRun r = run("cells " + kSrc + "/examples/clearance.json --json --gap 2");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["contacts"].size(), 2u) << j["contacts"].dump();
  for (const auto& c : j["contacts"]) {
    EXPECT_EQ(c["features"][0], "base");
    EXPECT_LE(std::abs(c["area"].get<double>() - 25 * pi), c["area_bound"].get<double>()) << c.dump();
    EXPECT_EQ(c["faces"], (nlohmann::json{"base.top", c["features"][1].get<std::string>() + ".bottom"}));
  }
  ASSERT_EQ(j["clearances"].size(), 2u) << j["clearances"].dump();
  EXPECT_EQ(j["clearances"][0]["features"], (nlohmann::json{"post1", "post2"}));
  EXPECT_NEAR(j["clearances"][0]["distance"].get<double>(), 0.4, 1e-9);
  EXPECT_EQ(j["clearances"][1]["features"], (nlohmann::json{"base", "rod"}));
  EXPECT_NEAR(j["clearances"][1]["distance"].get<double>(), 1.3, 1e-9);
  for (const auto& c : j["clearances"]) {
    const auto& p = c["points"];
    const double d =
        std::hypot(p[0][0].get<double>() - p[1][0].get<double>(), p[0][1].get<double>() - p[1][1].get<double>(),
                   p[0][2].get<double>() - p[1][2].get<double>());
    EXPECT_NEAR(d, c["distance"].get<double>(), 1e-12);
    EXPECT_LT(c["distance_bound"].get<double>(), 0.03 * c["distance"].get<double>());
  }
  const CliRun small = run("cells " + kSrc + "/examples/clearance.json --json --gap 1");
  ASSERT_EQ(small.code, 0) << small.err;
  EXPECT_EQ(nlohmann::json::parse(small.out)["clearances"].size(), 1u) << "the rod is 1.3 away";
  EXPECT_FALSE(nlohmann::json::parse(run("cells " + kSrc + "/examples/clearance.json --json").out).contains("contacts"))
      << "no gap keys without --gap";
  const CliRun zero = run("cells " + kSrc + "/examples/clearance.json --gap 0");
  EXPECT_EQ(zero.code, 2);
  EXPECT_NE(zero.err.find("--gap expects a positive number"), std::string::npos) << zero.err;
  const CliRun voxels = run("cells " + kSrc + "/examples/clearance.json --gap 1 --voxel-only");
  EXPECT_NE(voxels.code, 0);
  EXPECT_NE(voxels.err.find("gap"), std::string::npos) << voxels.err;
}

TEST(Cli, CellsReportsOverlapsAndVolumes) {
  const CliRun r = run("cells " + kSrc + "/examples/freeform_boss.json --json --threads 2");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_DOUBLE_EQ(j["voxel_size"].get<double>(), 0.5);
  // base, boss, hole: the 12 deep hole goes through the 10 high boss into the base.
  ASSERT_EQ(j["features"].size(), 3u);
  EXPECT_NEAR(j["features"][0]["volume"].get<double>(), 120000, 1e-6); // grid-aligned block: exact
  const double pi = 3.14159265358979323846;
  bool baseHole = false;
  for (const auto& o : j["overlaps"]) {
    if (o["features"] == nlohmann::json{"base", "hole"}) {
      baseHole = true;
      // The exact tier: the hole's 2 mm inside the base, r = 4, within its bound.
      const double exact = pi * 16 * 2;
      EXPECT_NEAR(o["volume"].get<double>(), exact, 0.005 * exact);
      EXPECT_LE(std::abs(o["volume"].get<double>() - exact), o["volume_bound"].get<double>());
    }
    EXPECT_NE(o["features"], (nlohmann::json{"base", "boss"})) << "coincident faces must not overlap";
  }
  EXPECT_TRUE(baseHole);
  for (const auto& c : j["cells"]) {
    const bool holeOwned = c["owners"].back() == "hole";
    EXPECT_EQ(c["material"].get<bool>(), !holeOwned);
  }
  // Cell faces name the feature faces lying on them; the hole's entrance on
  // the boss top is not on the model boundary.
  bool entrance = false;
  for (const auto& cf : j["cell_faces"])
    for (const auto& f : cf["feature_faces"])
      if (f == "hole.entrance" && cf["cells"][1].is_null()) {
        entrance = true;
        EXPECT_FALSE(cf["model_boundary"].get<bool>());
      }
  EXPECT_TRUE(entrance);
  // Same answer with one thread, and a bad voxel size is refused.
  const CliRun one = run("cells " + kSrc + "/examples/freeform_boss.json --json --threads 1");
  EXPECT_EQ(one.out, r.out);
  const CliRun bad = run("cells " + kSrc + "/examples/freeform_boss.json --voxel-size 500");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("larger than feature"), std::string::npos) << bad.err;
}

TEST(Cli, ExportIsReadableBySimulationTools) {
  const auto dir = std::filesystem::temp_directory_path() / ("semform_cli_export_" + std::to_string(::getpid()));
  const CliRun r = run("export " + kSrc + "/examples/freeform_boss.json --out " + dir.string() + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["grids"], (nlohmann::json{"base", "boss", "hole", "model"}));
  EXPECT_EQ(j["label_grids"], (nlohmann::json{"cells", "base.face", "boss.face", "hole.face"}));
  // pyopenvdb (the system python3) lists every grid of model.vdb and reads names, classes, voxel size and values.
  const std::string py = "/usr/bin/python3 " + kSrc + "/tests/cli/check_vdb.py " + dir.string() + " 0.5 2>&1";
  FILE* p = ::popen(py.c_str(), "r");
  std::string pyOut;
  std::array<char, 512> buf{};
  while (std::fgets(buf.data(), buf.size(), p))
    pyOut += buf.data();
  EXPECT_EQ(::pclose(p), 0) << pyOut;
  // OpenVDB's own vdb_print lists the Int32 grids of labels.vdb.
  FILE* vp = ::popen(("vdb_print -l " + (dir / "labels.vdb").string() + " 2>&1").c_str(), "r");
  std::string vpOut;
  while (std::fgets(buf.data(), buf.size(), vp))
    vpOut += buf.data();
  EXPECT_EQ(::pclose(vp), 0) << vpOut;
  EXPECT_NE(vpOut.find("Name: cells"), std::string::npos) << vpOut.substr(0, 500);
  EXPECT_NE(vpOut.find("Tree_int32_5_4_3"), std::string::npos);
  // The face-index table: base.face's values name the base's faces.
  EXPECT_NE(vpOut.find("face_names"), std::string::npos) << vpOut.substr(0, 2000);
  // NanoVDB's own reader (Debian's libnanovdb-dev) opens model.nvdb: the same
  // level sets, the same placement (voxel (i, j, k) centred at (i + 1/2)·h),
  // the exact distance to the base's top face at voxel centres around it.
  EXPECT_EQ(j["nvdb"], (dir / "model.nvdb").string());
  auto handles = nanovdb::io::readGrids((dir / "model.nvdb").string());
  ASSERT_EQ(handles.size(), 4u);
  for (std::size_t g = 0; g < handles.size(); ++g) {
    const nanovdb::FloatGrid* grid = handles[g].grid<float>();
    ASSERT_NE(grid, nullptr) << g;
    EXPECT_EQ(std::string(grid->gridName()), j["grids"][g].get<std::string>());
    EXPECT_TRUE(grid->isLevelSet()) << grid->gridName();
    EXPECT_DOUBLE_EQ(grid->voxelSize()[0], 0.5);
  }
  {
    const nanovdb::FloatGrid* base = handles[0].grid<float>();
    const auto acc = base->getAccessor();
    for (double z : {18.75, 19.25, 19.75, 20.25, 20.75}) { // the base is 100 x 60 x 20 from the origin
      const nanovdb::Vec3d ijk = base->worldToIndex(nanovdb::Vec3d(50.25, 10.25, z));
      const nanovdb::Coord c = nanovdb::Coord::Floor(ijk + nanovdb::Vec3d(0.5)); // the voxel centred there
      EXPECT_NEAR(ijk[2], std::round(ijk[2]), 1e-9) << z;                        // a voxel centre
      EXPECT_NEAR(acc.getValue(c), z - 20, 1e-4) << z;
    }
    const nanovdb::Coord far = nanovdb::Coord::Floor(base->worldToIndex(nanovdb::Vec3d(-40, -40, -40)));
    EXPECT_FLOAT_EQ(acc.getValue(far), 1.5f); // the background, + band · h, outside
  }
  // The PLY boundary (binary little-endian, CLI.md export): closed (every
  // edge twice), every triangle labelled with a material cell and a face.
  std::ifstream ply(dir / "model.ply", std::ios::binary);
  std::string line;
  std::size_t nv = 0, nf = 0, labels = 0;
  bool binary = false;
  while (std::getline(ply, line) && line != "end_header") {
    binary = binary || line == "format binary_little_endian 1.0";
    if (line.rfind("element vertex", 0) == 0)
      nv = std::stoul(line.substr(15));
    if (line.rfind("element face", 0) == 0)
      nf = std::stoul(line.substr(13));
    if (line.rfind("comment face_label", 0) == 0)
      ++labels;
  }
  ASSERT_TRUE(binary);
  ASSERT_GT(nf, 1000u);
  const auto read = [&](auto& v) { ply.read(reinterpret_cast<char*>(&v), sizeof v); };
  std::vector<std::array<double, 3>> v(nv);
  for (auto& vertex : v)
    for (double& x : vertex) {
      float f = 0;
      read(f);
      x = f;
    }
  std::map<std::pair<int, int>, int> edges;
  std::size_t unlabelled = 0, noCell = 0;
  double signedVolume = 0; // divergence theorem: positive when wound outward
  for (std::size_t i = 0; i < nf; ++i) {
    std::uint8_t n = 0;
    std::int32_t a = 0, b = 0, c = 0, label = 0, cell = 0;
    read(n);
    read(a);
    read(b);
    read(c);
    read(label);
    read(cell);
    ASSERT_EQ(n, 3) << "triangle " << i;
    ASSERT_TRUE(a >= 0 && b >= 0 && c >= 0 && static_cast<std::size_t>(std::max({a, b, c})) < nv) << "triangle " << i;
    const auto &pa = v[static_cast<std::size_t>(a)], &pb = v[static_cast<std::size_t>(b)],
               &pc = v[static_cast<std::size_t>(c)];
    signedVolume += (pa[0] * (pb[1] * pc[2] - pb[2] * pc[1]) - pa[1] * (pb[0] * pc[2] - pb[2] * pc[0]) +
                     pa[2] * (pb[0] * pc[1] - pb[1] * pc[0])) /
                    6.0;
    for (auto [x, y] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}})
      ++edges[{std::min(x, y), std::max(x, y)}];
    unlabelled += label < 0 || label >= static_cast<int>(labels);
    noCell += cell < 0;
  }
  ASSERT_TRUE(ply.good());
  ply.peek();
  EXPECT_TRUE(ply.eof()) << "bytes after the last face";
  std::size_t open = 0;
  for (const auto& [e, count] : edges)
    open += count != 2;
  EXPECT_EQ(open, 0u) << "the boundary mesh is not closed";
  EXPECT_EQ(unlabelled, 0u);
  EXPECT_LT(noCell, nf / 100) << "triangles whose inner cell was not found";
  EXPECT_GE(labels, 5u); // base.top, base.side, base.bottom, boss.top, boss.side, hole faces
  // Wound outward: the signed volume is the material volume (cells), within the
  // voxel staircase (0.5 % here).
  const CliRun cells = run("cells " + kSrc + "/examples/freeform_boss.json --json --voxel-only");
  ASSERT_EQ(cells.code, 0) << cells.err;
  const double material = nlohmann::json::parse(cells.out)["model"]["material_volume"].get<double>();
  EXPECT_NEAR(signedVolume, material, 0.005 * material);
  // features.step: one named solid per feature (read back by OCCT in io_tests).
  EXPECT_EQ(j["step"], (dir / "features.step").string());
  EXPECT_EQ(j["step_solids"], 3);
  std::ifstream step(dir / "features.step");
  const std::string stepText((std::istreambuf_iterator<char>(step)), {});
  EXPECT_EQ(stepText.rfind("ISO-10303-21;", 0), 0u);
  for (const char* name : {"PRODUCT('base'", "PRODUCT('boss'", "PRODUCT('hole'", "ADVANCED_FACE('top'"})
    EXPECT_NE(stepText.find(name), std::string::npos) << name;
  std::filesystem::remove_all(dir);
}

TEST(Cli, RenderWritesAPictureWithALegend) {
  const auto png =
      std::filesystem::temp_directory_path() / ("semform_cli_render_" + std::to_string(::getpid()) + ".png");
  const CliRun r =
      run("render " + kSrc + "/examples/freeform_boss.json --out " + png.string() + " --size 320x240 --view top");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("base"), std::string::npos);
  EXPECT_NE(r.out.find("boss"), std::string::npos);
  std::ifstream in(png, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  ASSERT_GT(bytes.size(), 100u);
  EXPECT_EQ(bytes.substr(1, 3), "PNG");
  // IHDR: width and height (big endian) right after the signature and chunk header.
  const auto be32 = [&](std::size_t at) {
    return (static_cast<unsigned>(static_cast<unsigned char>(bytes[at])) << 24) |
           (static_cast<unsigned>(static_cast<unsigned char>(bytes[at + 1])) << 16) |
           (static_cast<unsigned>(static_cast<unsigned char>(bytes[at + 2])) << 8) |
           static_cast<unsigned>(static_cast<unsigned char>(bytes[at + 3]));
  };
  EXPECT_EQ(be32(16), 320u);
  EXPECT_GT(be32(20), 240u); // the picture plus the legend strip
  EXPECT_NE(bytes.find("semform-legend"), std::string::npos);
  EXPECT_EQ(r.err.find("no font"), std::string::npos) << r.err; // the names are drawn in the picture
  EXPECT_EQ(bytes.find("violated:"), std::string::npos);
  std::filesystem::remove(png);
  // A violated feature is marked, and named in the legend.
  const std::string through = writeTemp("through_render.json", R"({"semform": 1, "include": [")" + kSrc +
                                                                   R"(/examples/classes/standard.json"],
    "sampling": {"voxel_size": 0.5},
    "features": [
      {"id": "base", "class": "Block", "params": {"length": 40, "width": 30, "height": 10}, "placement": {}},
      {"id": "hole", "class": "BlindHole", "params": {"radius": 3, "depth": 14}, "attach": {"to": "base.top", "at": [20, 15, 10]}}]})");
  const CliRun v = run("render " + through + " --out " + png.string() + " --size 200x160 --view top");
  ASSERT_EQ(v.code, 0) << v.err;
  EXPECT_NE(v.out.find("violated: hole (transmutation)"), std::string::npos) << v.out;
  std::ifstream vin(png, std::ios::binary);
  const std::string vbytes((std::istreambuf_iterator<char>(vin)), {});
  EXPECT_NE(vbytes.find("violated: hole (transmutation)"), std::string::npos);
  std::filesystem::remove(png);
  EXPECT_EQ(run("render " + kSrc + "/examples/freeform_boss.json --out " + png.string() + " --view sideways").code, 2);
  EXPECT_FALSE(std::filesystem::exists(png));
  // A PNG under another name is refused, not written.
  const auto jpg =
      std::filesystem::temp_directory_path() / ("semform_cli_render_" + std::to_string(::getpid()) + ".jpg");
  const CliRun j = run("render " + kSrc + "/examples/freeform_boss.json --out " + jpg.string());
  EXPECT_EQ(j.code, 2);
  EXPECT_NE(j.err.find("name the file .png"), std::string::npos) << j.err;
  EXPECT_FALSE(std::filesystem::exists(jpg));
}

TEST(Cli, ExportSlicesAsOpenExr) {
  const auto dir = std::filesystem::temp_directory_path() / ("semform_cli_slices_" + std::to_string(::getpid()));
  const CliRun r = run("export " + kSrc + "/examples/freeform_boss.json --out " + dir.string() + " --slices z --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  // The base is 20 high and the boss 10 more, at h = 0.5 plus the narrow band: about 66 layers.
  EXPECT_GE(j["slices"].get<int>(), 60);
  // A slice through the base (z index 20 of the model box starting 3 voxels below z = 0: z ≈ 8.75).
  Imf::InputFile in((dir / "slices" / "slice_z_00020.exr").string().c_str());
  const auto dw = in.header().dataWindow();
  const int W = dw.max.x - dw.min.x + 1, H = dw.max.y - dw.min.y + 1;
  EXPECT_NE(in.header().channels().findChannel("distance"), nullptr);
  EXPECT_NE(in.header().channels().findChannel("label"), nullptr);
  std::vector<float> dist(static_cast<std::size_t>(W * H));
  std::vector<unsigned int> lab(static_cast<std::size_t>(W * H));
  Imf::FrameBuffer fb;
  fb.insert("distance", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(dist.data()), sizeof(float),
                                   sizeof(float) * static_cast<std::size_t>(W)));
  fb.insert("label", Imf::Slice(Imf::UINT, reinterpret_cast<char*>(lab.data()), sizeof(unsigned int),
                                sizeof(unsigned int) * static_cast<std::size_t>(W)));
  in.setFrameBuffer(fb);
  in.readPixels(dw.min.y, dw.max.y);
  EXPECT_EQ(W, 206); // 100 mm / 0.5 + 2 x 3 band voxels
  const std::size_t centre = static_cast<std::size_t>((H / 2) * W + W / 2);
  EXPECT_LT(dist[centre], 0); // inside the base
  EXPECT_EQ(lab[centre], 1u); // owner list 1: {base}
  EXPECT_GT(dist[0], 0);      // the corner of the box is outside
  EXPECT_EQ(lab[0], 0u);
  // The placement in the header locates a known voxel: the one holding world
  // (20, 30, z) in the base, under the boss's edge-free region.
  const auto& hd = in.header();
  const auto* hAttr = hd.findTypedAttribute<Imf::DoubleAttribute>("semform:voxel_size");
  const auto* idx = hd.findTypedAttribute<Imf::IntAttribute>("semform:index");
  const auto* org = hd.findTypedAttribute<Imf::V3iAttribute>("semform:origin_index");
  const auto* centre0 = hd.findTypedAttribute<Imf::V3dAttribute>("semform:origin");
  const auto* axis = hd.findTypedAttribute<Imf::StringAttribute>("semform:axis");
  const auto* right = hd.findTypedAttribute<Imf::StringAttribute>("semform:right");
  const auto* up = hd.findTypedAttribute<Imf::StringAttribute>("semform:up");
  const auto* lists = hd.findTypedAttribute<Imf::StringAttribute>("semform:owner_lists");
  ASSERT_TRUE(hAttr && idx && org && centre0 && axis && right && up && lists);
  EXPECT_EQ(hAttr->value(), 0.5);
  EXPECT_EQ(axis->value(), "z");
  EXPECT_EQ(right->value(), "x");
  EXPECT_EQ(up->value(), "y");
  EXPECT_EQ(org->value().z, idx->value());
  EXPECT_DOUBLE_EQ(centre0->value().x, (org->value().x + 0.5) * 0.5);
  EXPECT_DOUBLE_EQ(centre0->value().y, (org->value().y + 0.5) * 0.5);
  const auto table = nlohmann::json::parse(lists->value());
  EXPECT_EQ(table[1], nlohmann::json::array({"base"}));
  // The base spans x and y from 0 to 100 (box 3 band voxels larger): pixel
  // (i, j) is world voxel (ox + i, oy − j); voxel 0 along x is the first inside.
  const int i0 = -org->value().x, iLast = 199 - org->value().x; // x voxels 0 and 199
  const int row = org->value().y - 100;                         // y voxel 100: y ≈ 50.25
  EXPECT_LT(dist[static_cast<std::size_t>(row * W + i0)], 0);
  EXPECT_GT(dist[static_cast<std::size_t>(row * W + i0 - 1)], 0);
  EXPECT_LT(dist[static_cast<std::size_t>(row * W + iLast)], 0);
  EXPECT_GT(dist[static_cast<std::size_t>(row * W + iLast + 1)], 0);
  std::filesystem::remove_all(dir);
  EXPECT_EQ(run("export " + kSrc + "/examples/freeform_boss.json --out " + dir.string() + " --slices w").code, 2);
}

// Open CASCADE is a plugin loaded by `export` only: no other command pays for
// loading its libraries, and without the plugin the export is refused
// before any of its files is written, naming where the plugin was looked for.
TEST(Cli, OpenCascadeIsLoadedOnlyToWriteStep) {
  FILE* p = ::popen(("ldd " + std::string(SEMFORM_ENGINE)).c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string libs;
  std::array<char, 4096> buf{};
  for (std::size_t n; (n = std::fread(buf.data(), 1, buf.size(), p)) > 0;)
    libs.append(buf.data(), n);
  ASSERT_EQ(::pclose(p), 0);
  EXPECT_NE(libs.find("libopenvdb"), std::string::npos) << libs; // the listing is real
  EXPECT_EQ(libs.find("libTK"), std::string::npos) << libs;

  const auto dir = std::filesystem::temp_directory_path() / ("semform_cli_noplugin_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  ::setenv("SEMFORM_STEP_PLUGIN", "/nonexistent/libsemform_step.so", 1);
  const CliRun r = run("export " + kSrc + "/examples/freeform_boss.json --out " + dir.string());
  ::unsetenv("SEMFORM_STEP_PLUGIN");
  EXPECT_EQ(r.code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("features.step"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("/nonexistent/libsemform_step.so"), std::string::npos) << r.err;
  std::size_t written = 0;
  if (std::filesystem::exists(dir))
    for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir))
      ++written;
  EXPECT_EQ(written, 0u);
  std::filesystem::remove_all(dir);
}

/// The libraries a run of the executable loads (the dynamic loader's own account).
std::string loadedLibraries(const std::string& args) {
  ::setenv("LD_DEBUG", "files", 1);
  const CliRun r = run(args);
  ::unsetenv("LD_DEBUG");
  return r.err;
}

// Issue 26: start-up. What needs no voxels (the usage, solving, an edit the
// document alone refuses) runs without loading OpenVDB, CGAL or the rest:
// binding them took 50-60 ms of every command. Both ways: `cells` loads them.
TEST(Cli, TheExecutableLoadsTheVoxelEngineOnlyWhenItSamples) {
  const std::string typo =
      writeTemp("typo.json", R"([{"op": "modify", "feature": "rib", "params": {"thickness": 350}}])");
  for (const std::string& args : {std::string("--version"), "solve " + kSrc + "/examples/bracket.json",
                                  "edit " + kSrc + "/examples/bracket.json " + typo}) {
    const std::string libs = loadedLibraries(args);
    EXPECT_NE(libs.find("libstdc++"), std::string::npos) << args << ": the account is real\n" << libs.substr(0, 2000);
    EXPECT_EQ(libs.find("libopenvdb"), std::string::npos) << args;
    EXPECT_EQ(libs.find("libsemform_engine"), std::string::npos) << args;
  }
  const std::string libs = loadedLibraries("cells " + kSrc + "/examples/bracket.json");
  EXPECT_NE(libs.find("libsemform_engine"), std::string::npos) << libs.substr(0, 2000);
  EXPECT_NE(libs.find("libopenvdb"), std::string::npos);
}

/// A run of every command in one process, the engine's way (semform_whole).
CliRun runWhole(const std::string& args) {
  return run(args, SEMFORM_WHOLE);
}

// An edit the executable refuses without the engine gets the whole
// pipeline's answer, byte for byte, text and --json, --out included: out of
// range, a class relation broken, both at once, a removal that orphans
// dependents, an added feature out of range; and operations after the first
// are reported not tried.
TEST(Cli, EditsRefusedOnTheDocumentAloneAnswerAsThePipelineDoes) {
  const std::string model = kSrc + "/examples/bracket.json";
  const std::vector<std::string> lists = {
      R"([{"op": "modify", "feature": "hole_left", "params": {"radius": 350}}])",
      R"([{"op": "modify", "feature": "rib", "params": {"thickness": 30}}, {"op": "remove", "feature": "slot"}])",
      R"([{"op": "modify", "feature": "rib", "params": {"thickness": 350, "height": 0.1}}])",
      R"([{"op": "remove", "feature": "base"}])",
      R"([{"op": "add", "feature": {"id": "h3", "class": "BlindHole", "params": {"radius": -1, "depth": 3},
           "attach": {"to": "base.top", "at": [60, 10, 12]}}}])",
      // A model relation (same_holes) broken by one of its two holes; a
      // group with a value out of range; a group orphaning dependents.
      R"([{"op": "modify", "feature": "hole_left", "params": {"radius": 6}},
          {"op": "modify", "feature": "hole_right", "params": {"radius": 6}}])",
      R"([{"op": "group", "ops": [{"op": "modify", "feature": "hole_left", "params": {"radius": 600}},
                                  {"op": "modify", "feature": "hole_right", "params": {"radius": 600}}]}])",
      R"([{"op": "group", "ops": [{"op": "remove", "feature": "rib"}, {"op": "remove", "feature": "base"}]}])"};
  for (std::size_t k = 0; k < lists.size(); ++k) {
    const std::string ops = writeTemp("refused_" + std::to_string(k) + ".json", lists[k]);
    EXPECT_EQ(loadedLibraries("edit " + model + " " + ops).find("libsemform_engine"), std::string::npos)
        << lists[k] << ": refused without the engine";
    for (const char* extra : {"", "--json "}) {
      const std::string outHere = writeTemp("here.json", ""), outWhole = writeTemp("whole.json", "");
      const CliRun here = run(std::string("edit ") + extra + model + " " + ops + " --out " + outHere);
      const CliRun whole = runWhole(std::string("edit ") + extra + model + " " + ops + " --out " + outWhole);
      EXPECT_EQ(here.code, 1) << lists[k] << here.out << here.err;
      EXPECT_EQ(here.code, whole.code) << lists[k];
      EXPECT_EQ(here.err, whole.err) << lists[k];
      std::string expected = whole.out;
      for (std::size_t at; (at = expected.find(outWhole)) != std::string::npos;)
        expected.replace(at, outWhole.size(), outHere);
      EXPECT_EQ(here.out, expected) << lists[k];
      EXPECT_NE(here.out.find("refused"), std::string::npos) << here.out;
      std::ifstream a(outHere), b(outWhole);
      const std::string wa((std::istreambuf_iterator<char>(a)), {}), wb((std::istreambuf_iterator<char>(b)), {});
      EXPECT_FALSE(wa.empty());
      EXPECT_EQ(wa, wb) << lists[k];
    }
  }
}

// Issue 29: parameters tied by a relation. Edited one by one the first is
// refused, hinting the other in the same group; with --atomic the list is
// one group, checked once, and commits.
TEST(Cli, AtomicEditsChangeTiedParametersTogether) {
  const std::string model = kSrc + "/examples/bracket.json";
  const std::string ops = writeTemp("tied.json", R"([{"op": "modify", "feature": "hole_left", "params": {"radius": 6}},
    {"op": "modify", "feature": "hole_right", "params": {"radius": 6}}])");
  const CliRun oneByOne = run("edit " + model + " " + ops);
  EXPECT_EQ(oneByOne.code, 1) << oneByOne.out << oneByOne.err;
  EXPECT_NE(oneByOne.out.find("same_holes"), std::string::npos) << oneByOne.out;
  EXPECT_NE(oneByOne.out.find("hint: set hole_right.radius = 6 in the same edit"), std::string::npos) << oneByOne.out;
  const std::string out = writeTemp("tied_out.json", "");
  const CliRun atomic = run("edit --atomic --json " + model + " " + ops + " --out " + out);
  EXPECT_EQ(atomic.code, 0) << atomic.out << atomic.err;
  const auto j = nlohmann::json::parse(atomic.out);
  EXPECT_EQ(j["committed"], 1);
  EXPECT_EQ(j["results"][0]["status"], "committed");
  const auto written = nlohmann::json::parse(std::ifstream(out));
  for (const auto& f : written["features"])
    if (f["id"] == "hole_left" || f["id"] == "hole_right") {
      EXPECT_EQ(f["params"]["radius"], 6) << f.dump();
    }
}

TEST(Cli, CheckReportsValidityWithExitCodes) {
  const CliRun ok = run("check " + kSrc + "/examples/freeform_boss.json --json");
  EXPECT_EQ(ok.code, 0) << ok.err;
  const auto j = nlohmann::json::parse(ok.out);
  EXPECT_TRUE(j["valid"].get<bool>());
  EXPECT_TRUE(j["violations"].empty());
  // A blind hole deeper than the boss and the base: transmuted into a through hole.
  const std::string text = R"({"semform": 1, "include": [")" + kSrc + R"(/examples/classes/standard.json"],
    "sampling": {"voxel_size": 0.5},
    "features": [
      {"id": "base", "class": "Block", "params": {"length": 40, "width": 30, "height": 10}, "placement": {}},
      {"id": "hole", "class": "BlindHole", "params": {"radius": 3, "depth": 14}, "attach": {"to": "base.top", "at": [20, 15, 10]}}]})";
  const CliRun bad = run("check " + writeTemp("through.json", text) + " --json");
  EXPECT_EQ(bad.code, 1) << bad.err;
  const auto b = nlohmann::json::parse(bad.out);
  EXPECT_FALSE(b["valid"].get<bool>());
  ASSERT_EQ(b["violations"].size(), 1u) << bad.out;
  const auto& v = b["violations"][0];
  for (const char* field :
       {"kind", "feature", "class", "faces", "cells", "bbox", "stage", "confirmed", "message", "hints"})
    EXPECT_TRUE(v.contains(field)) << field;
  EXPECT_EQ(v["kind"], "transmutation");
  EXPECT_EQ(v["feature"], "hole");
  EXPECT_EQ(v["class"], "BlindHole");
  EXPECT_EQ(v["stage"], "interaction");
  EXPECT_EQ(v["confirmed"], "exact");
  EXPECT_EQ(v["hints"][0]["action"], "replace_class");
  EXPECT_EQ(v["hints"][0]["class"], "ThroughHole");
  // Human output names it too; bad input is exit 2.
  const CliRun human = run("check " + writeTemp("through.json", text));
  EXPECT_EQ(human.code, 1);
  EXPECT_NE(human.out.find("transmutation"), std::string::npos) << human.out;
  EXPECT_EQ(run("check /nonexistent.json").code, 2);
}

TEST(Cli, EditCommitsValidOperationsAndRollsBackTheFirstInvalidOne) {
  const std::string model = kSrc + "/examples/freeform_boss.json";
  const std::string ops = writeTemp("ops.json", R"([
    {"op": "modify", "feature": "hole", "params": {"radius": 3}},
    {"op": "modify", "feature": "hole", "params": {"depth": 40}},
    {"op": "modify", "feature": "hole", "params": {"radius": 2}}])");
  const auto out = std::filesystem::temp_directory_path() / ("semform_edit_" + std::to_string(::getpid()) + ".json");
  const CliRun r = run("edit " + model + " " + ops + " --out " + out.string() + " --json");
  EXPECT_EQ(r.code, 1) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j["valid"].get<bool>());
  EXPECT_EQ(j["operation"], 1);
  EXPECT_EQ(j["committed"], 1);
  ASSERT_FALSE(j["violations"].empty());
  bool interval = false;
  for (const auto& h : j["violations"][0]["hints"])
    if (h["action"] == "set_parameter" && h["parameter"] == "depth") {
      interval = true;
      EXPECT_LT(h["interval"][0].get<double>(), 12.0);
      EXPECT_GT(h["interval"][1].get<double>(), 12.0);
      EXPECT_LT(h["interval"][1].get<double>(), 40.0);
    }
  EXPECT_TRUE(interval) << r.out;
  // The written model is the last valid state: radius 3 committed, depth unchanged.
  const auto doc = nlohmann::json::parse(std::ifstream(out));
  EXPECT_EQ(doc["features"][2]["params"]["radius"], 3);
  EXPECT_EQ(doc["features"][2]["params"]["depth"], 12);
  // Written into another folder, its include is re-expressed from there: it loads.
  const CliRun reread = run("check " + out.string());
  EXPECT_EQ(reread.code, 0) << reread.err;
  std::filesystem::remove(out);
  // --accept keeps the invalid state and goes on.
  const CliRun a = run("edit " + model + " " + ops + " --accept --no-hints --out " + out.string() + " --json");
  EXPECT_EQ(a.code, 1) << a.err;
  const auto doc2 = nlohmann::json::parse(std::ifstream(out));
  EXPECT_EQ(doc2["features"][2]["params"]["depth"], 40);
  EXPECT_EQ(doc2["features"][2]["params"]["radius"], 2);
  std::filesystem::remove(out);
  // --accept reports every operation's violations, not only the last.
  const auto accepted = nlohmann::json::parse(a.out); // kept: the loop below iterates into it
  ASSERT_EQ(accepted["results"].size(), 3u);
  for (const auto& res : accepted["results"])
    if (res["operation"] != 0) {
      EXPECT_EQ(res["status"], "committed_invalid");
      EXPECT_FALSE(res["violations"].empty());
    }
  // --keep-going: the refused depth is skipped, radius 2 is still committed,
  // and the text summary says what became of each operation.
  const CliRun k = run("edit " + model + " " + ops + " --keep-going --no-hints --out " + out.string());
  EXPECT_EQ(k.code, 1) << k.err;
  EXPECT_NE(k.out.find("operation 1 refused, 1 violation(s):"), std::string::npos) << k.out;
  EXPECT_NE(k.out.find("2 of 3 operation(s) committed (0, 2); refused: 1"), std::string::npos) << k.out;
  const auto doc3 = nlohmann::json::parse(std::ifstream(out));
  EXPECT_EQ(doc3["features"][2]["params"]["depth"], 12);
  EXPECT_EQ(doc3["features"][2]["params"]["radius"], 2);
  std::filesystem::remove(out);
  const CliRun stop = run("edit " + model + " " + ops + " --no-hints");
  EXPECT_NE(stop.out.find("1 of 3 operation(s) committed (0); refused: 1; not tried: 2"), std::string::npos)
      << stop.out;
  // All valid: exit 0.
  const std::string fine =
      writeTemp("fine.json", R"([{"op": "modify", "feature": "hole", "params": {"radius": 3.5}}])");
  EXPECT_EQ(run("edit " + model + " " + fine + " --json").code, 0);
  // A malformed operation list: exit 2, nothing written.
  const std::string broken =
      writeTemp("broken.json", R"([{"op": "modify", "feature": "nope", "params": {"depth": 1}}])");
  const CliRun e = run("edit " + model + " " + broken + " --out " + out.string());
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.err.find("nope"), std::string::npos) << e.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(Cli, AListWithABadLaterOperationIsRefusedWholeAndNamesIt) {
  // The first operation alone would commit; a bad second one refuses the
  // whole list (exit 2, nothing written), named by file and pointer —
  // including an expression nested past any stack (a crash before). (A
  // height of 1e-300, which failed deep in the geometry, is outside its
  // range: a violation found on the document now, see
  // Validity.AnOutOfRangeEditIsRefusedOnTheDocumentAlone.)
  const std::string model = kSrc + "/examples/freeform_boss.json";
  const auto out = std::filesystem::temp_directory_path() / ("semform_whole_" + std::to_string(::getpid()) + ".json");
  const std::string first = R"({"op": "modify", "feature": "hole", "params": {"radius": 3}}, )";
  const std::string deep(15000, '(');
  const std::pair<std::string, std::string> bad[] = {
      {R"({"op": "modify", "feature": "hole", "params": {"radus": 3}})", "#/1/params/radus"},
      {R"({"op": "remove_constraint", "constraint": "c9"})", "#/1/constraint"},
      {R"({"op": "add_constraint", "constraint": {"id": "c", "relation": ")" + deep + "1" + std::string(15000, ')') +
           R"( == 1"}})",
       "#/1/constraint"},
  };
  for (const auto& [op, pointer] : bad) {
    const std::string ops = writeTemp("whole.json", "[" + first + op + "]");
    const CliRun r = run("edit " + model + " " + ops + " --out " + out.string());
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("whole.json" + pointer), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(out)) << op;
    std::filesystem::remove(out);
  }
}

TEST(Cli, ADocumentLargerThanTheBudgetCanReadIsRefusedBeforeParsing) {
  // 3 MB of document under a 64 MiB budget: reading JSON takes up to 32
  // times its size, so at most 2 MiB is read (a 16 MB document peaked at
  // 433 MiB under --memory 100 before).
  std::ifstream in(kSrc + "/examples/freeform_boss.json");
  std::string text((std::istreambuf_iterator<char>(in)), {});
  std::string inc = "\"classes/standard.json\"";
  text.replace(text.find(inc), inc.size(), "\"" + kSrc + "/examples/classes/standard.json\"");
  text.insert(text.rfind('}'), std::string(3 << 20, ' '));
  const std::string doc = writeTemp("padded.json", text);
  const CliRun r = run("check " + doc + " --memory 64");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("more than the limit of 2097152"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("memory budget is 64 MiB"), std::string::npos) << r.err;
  EXPECT_EQ(run("check " + doc).code, 0); // the default budget reads it
}

TEST(Cli, InputsThatCannotBeReadAreRefusedWithTheReason) {
  // Regular files only: a device, a FIFO nobody writes to and a folder are
  // refused at once (they were read until memory ran out, or blocked forever).
  const auto tmp = std::filesystem::temp_directory_path();
  const std::string fifo = (tmp / ("semform_cli_fifo_" + std::to_string(::getpid()))).string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string folder = (tmp / ("semform_cli_folder_" + std::to_string(::getpid()))).string();
  std::filesystem::create_directories(folder);
  for (const auto& [path, why] : std::vector<std::pair<std::string, std::string>>{
           {"/dev/zero", "it is a device"},
           {fifo, "it is a FIFO"},
           {folder, "it is a directory"},
           {(tmp / "semform_cli_missing.json").string(), "No such file or directory"}}) {
    const CliRun r = run("solve " + path);
    EXPECT_EQ(r.code, 2) << path;
    EXPECT_NE(r.err.find(path + "#/: cannot open the file: " + why), std::string::npos) << r.err;
  }
  // A symlink loop, as the model and as an include: exit 2 naming the include's pointer.
  const std::string a = (tmp / ("semform_cli_loopa_" + std::to_string(::getpid()))).string();
  const std::string b = (tmp / ("semform_cli_loopb_" + std::to_string(::getpid()))).string();
  std::filesystem::create_symlink(b, a);
  std::filesystem::create_symlink(a, b);
  const CliRun loop = run("solve " + a);
  EXPECT_EQ(loop.code, 2);
  EXPECT_NE(loop.err.find("Too many levels of symbolic links"), std::string::npos) << loop.err;
  const CliRun inc = run("solve " + writeTemp("include_loop.json", R"({"semform": 1, "include": [")" + a + R"("]})"));
  EXPECT_EQ(inc.code, 2);
  EXPECT_NE(inc.err.find("#/include/0: cannot read the included file"), std::string::npos) << inc.err;
  std::filesystem::remove(a);
  std::filesystem::remove(b);
  std::filesystem::remove(fifo);
  std::filesystem::remove_all(folder);
}

TEST(Cli, WeightsMustMatchTheControlPoints) {
  // "weights": [] is not "no weights": it was evaluated as non-rational.
  const auto eval = [&](const std::string& name, const std::string& text) {
    return run("nurbs eval " + writeTemp(name, text));
  };
  const CliRun curve = eval("w_curve.json", R"({"curves": [{"degree": 1, "knots": [0, 0, 1, 1],
      "control_points": [[0, 0, 0], [1, 0, 0]], "weights": [], "evaluate": [0.5]}]})");
  EXPECT_EQ(curve.code, 2);
  EXPECT_NE(curve.err.find("#/curves/0/weights: "), std::string::npos) << curve.err;
  EXPECT_NE(curve.err.find("expected one weight per control point (2), found 0"), std::string::npos) << curve.err;
  const CliRun surface = eval("w_surface.json", R"({"surfaces": [{"degree_u": 1, "degree_v": 1,
      "knots_u": [0, 0, 1, 1], "knots_v": [0, 0, 1, 1],
      "control_points": [[[0, 0, 0], [0, 1, 0]], [[1, 0, 0], [1, 1, 1]]],
      "weights": [[1, 1], [1]], "evaluate": [[0.5, 0.5]]}]})");
  EXPECT_EQ(surface.code, 2);
  EXPECT_NE(surface.err.find("#/surfaces/0/weights/1: "), std::string::npos) << surface.err;
  EXPECT_NE(surface.err.find("expected one weight per control point of the row (2), found 1"), std::string::npos)
      << surface.err;
}

TEST(Cli, RepeatedAndEmptyOptions) {
  const std::string model = kSrc + "/examples/bracket.json";
  // A repeated flag is the flag.
  const CliRun twice = run("check " + model + " --json --json");
  EXPECT_EQ(twice.code, 0) << twice.err;
  EXPECT_TRUE(nlohmann::json::parse(twice.out)["valid"].get<bool>());
  // An empty value is an error, not an absent option; two different values too.
  const CliRun empty = run("check " + model + " --voxel-size ''");
  EXPECT_EQ(empty.code, 2);
  EXPECT_NE(empty.err.find("--voxel-size needs a value"), std::string::npos) << empty.err;
  const CliRun conflict = run("check " + model + " --voxel-size 1 --voxel-size=2");
  EXPECT_EQ(conflict.code, 2);
  EXPECT_NE(conflict.err.find("--voxel-size is given twice"), std::string::npos) << conflict.err;
}

TEST(Cli, MemoryRefusalsNameWhereTheVoxelSizeCameFrom) {
  // From the document: its file and #/sampling/voxel_size; from the option:
  // --voxel-size. The estimate saturates instead of overflowing (it read
  // "needs about 0 MiB" at 1e-7).
  std::ifstream in(kSrc + "/examples/freeform_boss.json");
  std::string text((std::istreambuf_iterator<char>(in)), {});
  const std::string from = "\"voxel_size\": 0.5", to = "\"voxel_size\": 1e-7";
  ASSERT_NE(text.find(from), std::string::npos);
  text.replace(text.find(from), from.size(), to);
  std::string inc = "\"classes/standard.json\"";
  text.replace(text.find(inc), inc.size(), "\"" + kSrc + "/examples/classes/standard.json\"");
  const std::string doc = writeTemp("tiny_voxels.json", text);
  for (const char* cmd : {"check", "cells"}) {
    const CliRun r = run(std::string(cmd) + " " + doc);
    EXPECT_EQ(r.code, 2) << cmd;
    EXPECT_NE(r.err.find(doc + "#/sampling/voxel_size: memory: "), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("needs about 0 MiB"), std::string::npos) << r.err;
  }
  const CliRun opt = run("cells " + kSrc + "/examples/bracket.json --voxel-size 1e-7");
  EXPECT_EQ(opt.code, 2);
  EXPECT_NE(opt.err.find("--voxel-size 1e-07: memory: "), std::string::npos) << opt.err;
}

TEST(Cli, ExtremeNumbersAreRefusedNotWrittenAsNull) {
  // nlohmann writes NaN and infinity as null: such input is refused naming
  // the item, and a result that still overflows is refused before printing.
  const auto eval = [&](const std::string& name, const std::string& curve) {
    return run("nurbs eval " + writeTemp(name, R"({"curves": [)" + curve + "]}") + " --json");
  };
  const CliRun w = eval("x_weights.json", R"({"degree": 1, "knots": [0, 0, 1, 1],
      "control_points": [[1, 2, 0], [1, 0, 0]], "weights": [1, 1e308], "evaluate": [0, 0.5]})");
  EXPECT_EQ(w.code, 2);
  EXPECT_NE(w.err.find("#/curves/0/weights/1: "), std::string::npos) << w.err;
  EXPECT_NE(w.err.find("outside the supported range"), std::string::npos) << w.err;
  const CliRun p = eval("x_points.json", R"({"degree": 1, "knots": [0, 0, 1, 1],
      "control_points": [[1e308, -1e308, 1e308], [1, 0, 0]], "evaluate": [0.5], "derivatives": 1})");
  EXPECT_EQ(p.code, 2);
  EXPECT_NE(p.err.find("#/curves/0/control_points/0: "), std::string::npos) << p.err;
  // Within the limits, but the second derivative of a rational curve with a
  // weight ratio of 1e198 overflows.
  const CliRun d = eval("x_derivs.json", R"({"degree": 1, "knots": [0, 0, 1, 1],
      "control_points": [[1e99, -1e99, 1e99], [-1e99, 0, 0]], "weights": [1e99, 1e-99],
      "evaluate": [0, 0.5, 1], "derivatives": 2})");
  EXPECT_EQ(d.code, 2);
  EXPECT_EQ(d.out.find("null"), std::string::npos) << d.out;
  EXPECT_NE(d.err.find("result#/curves/0/"), std::string::npos) << d.err;
  EXPECT_NE(d.err.find("not a finite number"), std::string::npos) << d.err;
  // Ordinary rational input still evaluates.
  const CliRun ok = eval("x_ok.json", R"({"degree": 2, "knots": [0, 0, 0, 1, 1, 1],
      "control_points": [[1, 0, 0], [1, 1, 0], [0, 1, 0]], "weights": [1, 0.7071067811865476, 1],
      "evaluate": [0.5]})");
  EXPECT_EQ(ok.code, 0) << ok.err;
}

TEST(Cli, SolverFailuresNameTheFileAndFeature) {
  // A block of length 0 (no shape can be built): exit 2 naming the file, the
  // feature's pointer and the stage.
  const std::string doc = writeTemp("unsolvable.json", R"({"semform": 1, "include": [")" + kSrc +
                                                           R"(/examples/classes/standard.json"],
    "features": [
      {"id": "b", "class": "Block", "params": {"length": 10, "width": 10, "height": 10}, "placement": {}},
      {"id": "h", "class": "Block", "params": {"length": 0, "width": 10, "height": 10}, "placement": {"origin": [20, 0, 0]}}]})");
  for (const char* cmd : {"solve", "cells"}) {
    const CliRun r = run(std::string(cmd) + " " + doc);
    EXPECT_EQ(r.code, 2) << cmd;
    EXPECT_NE(r.err.find(doc + "#/features/1: feature 'h'"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("[stage: "), std::string::npos) << r.err;
  }
  // check reports it as a violation instead (exit 1).
  EXPECT_EQ(run("check " + doc).code, 1);
}

// Found by fuzz_ops (fuzz/README.md): an added feature with a radius of
// 4.4e93 overflowed the solver's continuation step count (undefined
// behaviour the sanitizer build reports). Now a plain refusal of the edit.
TEST(Cli, FuzzFindingExtremeParameterInAnAddedFeatureIsRefusedCleanly) {
  const std::string ops = writeTemp("ops_extreme.json", R"([{"op": "add", "feature": {"id": "h2",
    "class": "ThroughHole", "params": {"radius": 4444444444444444444444444444444444444444444444444444444444444444444444444444444444444444444444},
    "attach": {"to": "base.top", "at": [79, 40, 20]}}}])");
  const CliRun r = run("edit " + kSrc + "/fuzz/seeds/ops_model.json " + ops + " --no-hints --json");
  EXPECT_TRUE(r.code == 1 || r.code == 2) << r.code << r.err;
  if (r.code == 1) {
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["committed"], 0);
    EXPECT_EQ(j["operation"], 0);
  } else {
    EXPECT_NE(r.err.find("ops_extreme.json"), std::string::npos) << r.err;
  }
}

// The memory budget (CLI.md --memory MiB): a run it cannot hold is refused
// before allocating, naming the voxel size, the estimate and the budget.
TEST(Cli, MemoryBudgetRefusesUpFrontNamingTheVoxelSize) {
  const std::string model = kSrc + "/examples/bracket.json";
  const CliRun r = run("cells " + model + " --memory 64 --voxel-size 0.05");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("--voxel-size 0.05"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("budget of 64 MiB"), std::string::npos) << r.err;
  const CliRun d = run("cells " + model + " --memory 64");
  EXPECT_EQ(d.code, 2) << d.err;
  EXPECT_NE(d.err.find("#/sampling/voxel_size"), std::string::npos) << d.err;
  EXPECT_EQ(run("cells " + model + " --memory 0").code, 2);
  EXPECT_EQ(run("cells " + model + " --memory lots").code, 2);
  ::setenv("SEMFORM_MEMORY_MIB", "x", 1);
  const CliRun e = run("cells " + model);
  ::setenv("SEMFORM_MEMORY_MIB", "64", 1);
  const CliRun f = run("cells " + model + " --voxel-size 0.05");
  ::unsetenv("SEMFORM_MEMORY_MIB");
  EXPECT_EQ(f.code, 2) << f.err;
  EXPECT_NE(f.err.find("budget of 64 MiB"), std::string::npos) << f.err;
  EXPECT_EQ(e.code, 2) << e.err;
  EXPECT_NE(e.err.find("SEMFORM_MEMORY_MIB"), std::string::npos) << e.err;
  EXPECT_EQ(run("cells " + model + " --memory 4096 --quiet").code, 0);
}

// Messages name the offending value without echoing a huge one back whole
// (issue 14: "messages quote very long strings back whole").
TEST(Cli, LongQuotedValuesAreShortenedInMessages) {
  const std::string longName(100000, 'x');
  const std::string model = writeTemp("long_class.json", R"({"semform": 1, "units": "mm",
    "include": [")" + kSrc + R"(/examples/classes/standard.json"],
    "features": [{"id": "a", "class": ")" + longName + R"(", "params": {}}]})");
  const CliRun r = run("solve " + model);
  EXPECT_EQ(r.code, 2) << r.err.substr(0, 400);
  EXPECT_LT(r.err.size(), 1000u) << r.err.substr(0, 400);
  EXPECT_NE(r.err.find("100000 characters"), std::string::npos) << r.err.substr(0, 400);
  EXPECT_NE(r.err.find("#/features/0"), std::string::npos) << r.err.substr(0, 400);
  // An apostrophe is not a quote; short values are kept whole.
  EXPECT_EQ(semform::shortenQuoted("feature's 'hole' is 'short'"), "feature's 'hole' is 'short'");
}

// A byte that is not UTF-8 in a document reaches the message as \xHH, so the
// message stays valid UTF-8 (a JSON answer, a Python exception) and still
// names the file and pointer. The escaping against hand-made sequences:
// multi-byte characters kept, stray, truncated, overlong and surrogate ones escaped.
TEST(Cli, BytesThatAreNotUtf8AreEscapedInMessages) {
  const std::string model = writeTemp("not_utf8.json", "{\"semform\": 1, \"units\": \"\xff\xfe\"}");
  const CliRun r = run("check " + model);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("#/units"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("\\xFF"), std::string::npos) << r.err;
  EXPECT_EQ(semform::validUtf8(r.err), r.err) << "the message is valid UTF-8";
  EXPECT_EQ(semform::validUtf8("mm\u00b3 \u00fc \U0001D465"), "mm\u00b3 \u00fc \U0001D465");
  EXPECT_EQ(semform::validUtf8("a\xff"
                               "b"),
            "a\\xFFb");
  EXPECT_EQ(semform::validUtf8("\xc3"), "\\xC3");                            // truncated
  EXPECT_EQ(semform::validUtf8("\xc0\x80"), "\\xC0\\x80");                   // overlong NUL
  EXPECT_EQ(semform::validUtf8("\xed\xa0\x80"), "\\xED\\xA0\\x80");          // a surrogate
  EXPECT_EQ(semform::validUtf8("\xf4\x90\x80\x80"), "\\xF4\\x90\\x80\\x80"); // beyond U+10FFFF
  EXPECT_EQ(semform::InputError("it\xff", "bad\xfe").what(), std::string("it\\xFF: bad\\xFE"));
}

TEST(Cli, MisspeltNamesGetASuggestion) {
  const std::string model = kSrc + "/examples/freeform_boss.json";
  const CliRun feature =
      run("edit " + model + " " +
          writeTemp("hoel.json", R"([{"op": "modify", "feature": "hoel", "params": {"depth": 8}}])"));
  EXPECT_EQ(feature.code, 2);
  EXPECT_NE(feature.err.find("hoel.json#/0/feature: unknown feature 'hoel'; did you mean 'hole'?"), std::string::npos)
      << feature.err;
  const CliRun param = run("edit " + model + " " +
                           writeTemp("depht.json", R"([{"op": "modify", "feature": "hole", "params": {"depht": 8}}])"));
  EXPECT_NE(param.err.find("has no parameter 'depht'; did you mean 'depth'?"), std::string::npos) << param.err;
  std::ifstream in(model);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  text.replace(text.find("\"FreeformBoss\""), 14, "\"FreeFormBoss\"");
  text.replace(text.find("classes/standard.json"), 21, kSrc + "/examples/classes/standard.json");
  const CliRun cls = run("check " + writeTemp("cls.json", text));
  EXPECT_NE(cls.err.find("unknown class 'FreeFormBoss'; did you mean 'FreeformBoss'?"), std::string::npos) << cls.err;
  EXPECT_NE(run("chek " + model).err.find("did you mean 'check'?"), std::string::npos);
  EXPECT_NE(run("check " + model + " --voxel-sise 1").err.find("did you mean '--voxel-size'?"), std::string::npos);
  // Nothing close: no guess.
  const CliRun far = run("edit " + model + " " +
                         writeTemp("far.json", R"([{"op": "modify", "feature": "zzzzzz", "params": {"depth": 8}}])"));
  EXPECT_NE(far.err.find("unknown feature 'zzzzzz'"), std::string::npos) << far.err;
  EXPECT_EQ(far.err.find("did you mean"), std::string::npos) << far.err;
}

TEST(Cli, AHoleDrilledInAPocketFloorIsValidAndRemovesMaterial) {
  // Block 100 x 60 x 20, pocket 40 x 25 x 8, through hole r 4 in its floor:
  // material 120 000 - 8 000 - pi 16 * 12 = 111 396.8 mm^3.
  const std::string model = writeTemp("pocket_hole.json", R"({"semform": 1, "include": [")" + kSrc +
                                                              R"(/examples/classes/standard.json"], "features": [
    {"id": "base", "class": "Block", "params": {"length": 100, "width": 60, "height": 20},
     "placement": {"origin": [0, 0, 0], "rotation": [0, 0, 0]}},
    {"id": "pocket", "class": "Pocket", "params": {"length": 40, "width": 25, "depth": 8},
     "attach": {"to": "base.top", "at": [50, 30, 20]}},
    {"id": "hole", "class": "ThroughHole", "params": {"radius": 4, "depth": 12},
     "attach": {"to": "pocket.floor", "at": [50, 30, 12]}}]})");
  const CliRun check = run("check " + model + " --json");
  EXPECT_EQ(check.code, 0) << check.out << check.err;
  const CliRun cells = run("cells " + model + " --json");
  ASSERT_EQ(cells.code, 0) << cells.err;
  const auto j = nlohmann::json::parse(cells.out);
  // Exact: the block less its exact overlaps with the two cutters, within
  // their reported bounds (at most 1 % of each volume), and far closer
  // (the volumes are corrected for the curvature over each triangle).
  double removed = 0, removedBound = 0;
  for (const auto& o : j["overlaps"]) {
    EXPECT_EQ(o["features"][0], "base");
    removed += o["volume"].get<double>();
    removedBound += o["volume_bound"].get<double>();
  }
  const double exact = 120000 - 8000 - 3.14159265358979 * 16 * 12;
  EXPECT_NEAR(120000 - removed, exact, removedBound);
  EXPECT_LT(removedBound, 0.01 * (120000 - exact));
  EXPECT_NEAR(120000 - removed, exact, 0.01);
  // The voxel material cell agrees within its bound.
  const double material = j["model"]["material_volume"].get<double>();
  double bound = 0;
  for (const auto& c : j["cells"])
    if (c["material"].get<bool>())
      bound += c["volume_bound"].get<double>();
  EXPECT_NEAR(material, exact, bound);
}

TEST(Cli, ValidateClassCountsAreWholeNumbers) {
  // --samples and --seed go through the CLI's one number parser: a
  // trailing word, a fraction or a count out of range is a usage error
  // naming the option (stoi took "12abc" as 12).
  const std::string lib = kSrc + "/examples/classes/standard.json";
  for (const std::string bad : {"--samples 12abc", "--samples 2.5", "--samples 0", "--seed -1", "--seed 1e300"}) {
    const CliRun r = run("validate-class " + lib + " Block " + bad);
    EXPECT_EQ(r.code, 2) << bad;
    const std::string option = bad.substr(0, bad.find(' '));
    EXPECT_NE(r.err.find(option + " expects a "), std::string::npos) << bad << ": " << r.err;
  }
  const CliRun ok = run("validate-class " + lib + " Block --samples 2 --seed 7 --json");
  EXPECT_EQ(ok.code, 0) << ok.err;
  EXPECT_EQ(nlohmann::json::parse(ok.out)["samples"], 2);
}

// Issue 27: faces lying on voxel centres are decided by one rule, so
// identical fins get identical voxels wherever they sit on the grid (their
// attachment points carry the solver's 1e-15 noise; before, the fins of
// this heat sink got 2935, 3200 or 2400 mm³).
TEST(Cli, IdenticalFinsOnVoxelCentresGetIdenticalVoxels) {
  const CliRun r = run("cells " + kSrc + "/examples/heat_sink.json --json --voxel-only");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  int fins = 0;
  for (const auto& c : j["cells"])
    if (c["owners"].size() == 1 && c["owners"][0].get<std::string>().rfind("fin", 0) == 0) {
      ++fins;
      EXPECT_EQ(c["volume"].get<double>(), 3200.0) << c["owners"][0]; // 80 × 2 × 20: 4 voxels thick, faces on centres
    }
  EXPECT_EQ(fins, 9);
}

// The curve parameterisations a NURBS file accepts are the model
// document's: chord, centripetal and uniform (one table, nurbs/interpolation.h).
TEST(Cli, NurbsFilesAcceptEveryParameterisationModelDocumentsDo) {
  const std::string ply = writeTemp("param.ply", "");
  for (const std::string p : {"chord", "centripetal", "uniform"}) {
    const std::string file = writeTemp("param_" + p + ".json", R"({"tolerance": 0.01, "solid": {"extrude": {
      "profile": {"through": [[0, 0, 0], [15, -3, 0], [30, 0, 0], [30, 20, 0], [0, 20, 0]], "degree": 3,
                  "closed": true, "parameterisation": ")" + p + R"("}, "direction": [0, 0, 1], "distance": 8}}})");
    const CliRun r = run("nurbs tessellate " + file + " --out " + ply + " --json");
    EXPECT_EQ(r.code, 0) << p << ": " << r.err;
  }
  const std::string bad = writeTemp("param_bad.json", R"({"solid": {"extrude": {"profile": {"through":
      [[0, 0, 0], [15, -3, 0], [30, 0, 0], [30, 20, 0]], "closed": true, "parameterisation": "even"},
      "direction": [0, 0, 1], "distance": 8}}})");
  const CliRun r = run("nurbs tessellate " + bad + " --out " + ply);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("#/solid/extrude/profile/parameterisation: expected 'chord', 'centripetal' or 'uniform'"),
            std::string::npos)
      << r.err;
}
