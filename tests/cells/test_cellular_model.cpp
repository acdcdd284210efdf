#include "semform/cells/cellular_model.h"
#include "semform/nurbs/construction.h"
#include "semform/nurbs/primitives.h"
#include "test_util.h"

#include <map>
#include <optional>
#include <random>
#include <set>
#include <tbb/global_control.h>
#include <tuple>

using namespace semform;
using namespace semform::cells;
using semform::test::kPi;
using semform::test::nearRel;

namespace {
/// A cylinder of radius r along `axis` through the origin, from -L/2 to L/2.
nurbs::Brep rod(double r, double L, const Vec3& axis) {
  const Vec3 a = axis.normalized();
  const nurbs::NurbsCurve c = nurbs::makeCircle(-0.5 * L * a, a, r);
  return nurbs::extrude(c, a, L, 0, 1e-9);
}
FeatureInput feature(const std::string& id, const nurbs::Brep& b, double h, bool additive = true) {
  return {id, additive, implicit::sampleBrep(b, {h}, id)};
}
/// The unit cube with its minimum corner at `at`.
nurbs::Brep unitBoxAt(const Vec3& at) {
  return nurbs::makeBox(Vec3(1, 1, 1), 1e-9).transformed(Eigen::Affine3d(Eigen::Translation3d(at)));
}
/// A 4 x 4 x 2 block with the unit cube at (1.5, 1.5, z0) subtracted, sampled at h.
CellularModel pocketedBlock(double z0, double h, nurbs::Brep* pocketOut = nullptr) {
  const nurbs::Brep block = nurbs::makeBox(Vec3(4, 4, 2), 1e-9);
  const nurbs::Brep pocket = unitBoxAt(Vec3(1.5, 1.5, z0));
  if (pocketOut)
    *pocketOut = pocket;
  return CellularModel::build({feature("block", block, h), feature("pocket", pocket, h, false)});
}
void expectSameCellFaces(const CellularModel& a, const CellularModel& b) {
  ASSERT_EQ(a.cellFaces().size(), b.cellFaces().size());
  for (std::size_t k = 0; k < a.cellFaces().size(); ++k) {
    const auto& x = a.cellFaces()[k];
    const auto& y = b.cellFaces()[k];
    EXPECT_EQ(x.cellA, y.cellA) << k;
    EXPECT_EQ(x.cellB, y.cellB) << k;
    EXPECT_EQ(x.voxelFaces, y.voxelFaces) << k;
    EXPECT_EQ(x.featureFaces, y.featureFaces) << k;
    EXPECT_EQ(x.onModelBoundary, y.onModelBoundary) << k;
  }
}
} // namespace

TEST(CellularModel, SteinmetzBicylinder) {
  const double r = 1, h = r / 40;
  const auto m =
      CellularModel::build({feature("x", rod(r, 4, Vec3::UnitX()), h), feature("y", rod(r, 4, Vec3::UnitY()), h)});
  // Cells: x only (two arms? no: one connected region around the core), y only, and the shared core.
  const auto ov = m.overlaps();
  ASSERT_EQ(ov.size(), 1u);
  EXPECT_TRUE(nearRel(ov[0].volume, 16.0 / 3.0 * r * r * r, 0.01));
  int shared = 0;
  for (const auto& c : m.cells()) {
    EXPECT_TRUE(c.material);
    if (c.owners.size() == 2)
      ++shared;
  }
  EXPECT_EQ(shared, 1);
  // Each rod alone splits into two arms around the core: 2 + 2 + 1 cells.
  EXPECT_EQ(m.cells().size(), 5u);
  const auto fv = m.featureVolumes();
  EXPECT_TRUE(nearRel(fv[0].volume, kPi * r * r * 4, 0.01));
}

TEST(CellularModel, TricylinderAndLens) {
  const double r = 1, h = r / 40;
  const auto m =
      CellularModel::build({feature("x", rod(r, 3, Vec3::UnitX()), h), feature("y", rod(r, 3, Vec3::UnitY()), h),
                            feature("z", rod(r, 3, Vec3::UnitZ()), h)});
  double triple = 0;
  for (const auto& c : m.cells())
    if (c.owners.size() == 3)
      triple += c.volume;
  EXPECT_TRUE(nearRel(triple, 8 * (2 - std::sqrt(2.0)) * r * r * r, 0.01));
  // Lens of two unit spheres 1 apart: V = π (4R + d)(2R - d)² / 12.
  const double R = 1, d = 1;
  const auto lens = CellularModel::build(
      {feature("a", nurbs::makeSphere(R, 1e-9), h),
       feature("b", nurbs::makeSphere(R, 1e-9).transformed(Eigen::Affine3d(Eigen::Translation3d(d, 0, 0))), h)});
  ASSERT_EQ(lens.overlaps().size(), 1u);
  EXPECT_TRUE(nearRel(lens.overlaps()[0].volume, kPi * (4 * R + d) * (2 * R - d) * (2 * R - d) / 12, 0.01));
  EXPECT_EQ(lens.cells().size(), 3u);
}

TEST(CellularModel, SubtractiveFeatureInsideAnAdditiveOneIsAVoidCell) {
  const auto m = pocketedBlock(0.5, 0.05); // fully inside
  ASSERT_EQ(m.cells().size(), 2u);
  const int inner = m.cellAt(Vec3(2, 2, 1)), outer = m.cellAt(Vec3(0.5, 0.5, 0.5));
  ASSERT_GE(inner, 0);
  ASSERT_GE(outer, 0);
  const auto& v = m.cells()[static_cast<std::size_t>(inner)];
  EXPECT_FALSE(v.material);
  EXPECT_EQ(v.owners, (std::vector<int>{0, 1}));
  EXPECT_FALSE(v.touchesOutside); // a closed void
  EXPECT_EQ(v.neighbours, (std::vector<int>{outer}));
  EXPECT_TRUE(m.cells()[static_cast<std::size_t>(outer)].material);
  EXPECT_TRUE(nearRel(v.volume, 1.0, 0.02));
  EXPECT_TRUE(nearRel(m.cells()[static_cast<std::size_t>(outer)].volume, 32.0 - 1.0, 0.01));
  EXPECT_EQ(m.cellAt(Vec3(10, 10, 10)), -1);
  EXPECT_EQ(m.ownerLists().size(), 3u); // {}, {block}, {block, pocket}
}

TEST(CellularModel, ResultsDoNotDependOnTheThreadCount) {
  const double h = 0.04;
  const nurbs::Brep a = rod(1, 3, Vec3::UnitX()), b = rod(0.7, 3, Vec3(1, 1, 0));
  std::uint64_t hash[3];
  std::vector<double> vols[3];
  std::vector<std::tuple<int, int, std::size_t, std::vector<std::pair<int, int>>>> faces[3];
  int k = 0;
  for (int threads : {1, 2, 8}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    const auto m = CellularModel::build({feature("a", a, h), feature("b", b, h)});
    hash[k] = m.labelHash();
    for (const auto& c : m.cells())
      vols[k].push_back(c.volume);
    for (const auto& f : m.cellFaces())
      faces[k].emplace_back(f.cellA, f.cellB, f.voxelFaces, f.featureFaces);
    ++k;
  }
  EXPECT_EQ(hash[0], hash[1]);
  EXPECT_EQ(hash[0], hash[2]);
  EXPECT_EQ(vols[0], vols[1]);
  EXPECT_EQ(vols[0], vols[2]);
  EXPECT_FALSE(faces[0].empty());
  EXPECT_EQ(faces[0], faces[1]);
  EXPECT_EQ(faces[0], faces[2]);
}

TEST(CellularModel, IncrementalUpdatesEqualFullRebuilds) {
  // A random sequence of edits (moving and resizing features, adding one):
  // after each, the incrementally updated model equals a full rebuild.
  const double h = 0.1;
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> U(-1, 1);
  const auto sphereAt = [&](const Vec3& c, double r) {
    return nurbs::makeSphere(r, 1e-9).transformed(Eigen::Affine3d(Eigen::Translation3d(c)));
  };
  std::vector<FeatureInput> feats{feature("block", nurbs::makeBox(Vec3(4, 3, 2), 1e-9), h),
                                  feature("ball", sphereAt(Vec3(2, 1.5, 2), 1.0), h),
                                  feature("cut", sphereAt(Vec3(1, 1, 1), 0.6), h, false)};
  CellularModel m = CellularModel::build(feats);
  for (int step = 0; step < 6; ++step) {
    // Odd steps update from a model about to be replaced (what is kept is
    // moved out of it); at step 5 another copy holds it, so nothing may be
    // taken from it, and that copy must stay the model it was.
    std::optional<CellularModel> held;
    const std::vector<FeatureInput> before = feats;
    if (step == 5)
      held = m;
    std::vector<std::size_t> changed;
    if (step == 3) {
      feats.push_back(feature("extra", sphereAt(Vec3(3, 2, 1), 0.7), h));
      changed.push_back(feats.size() - 1);
    } else {
      const std::size_t i = 1 + static_cast<std::size_t>(step % 2);
      const Vec3 c(2 + U(rng), 1.5 + 0.5 * U(rng), 1 + 0.5 * U(rng));
      feats[i] = feature(feats[i].id, sphereAt(c, 0.6 + 0.3 * std::abs(U(rng))), h, feats[i].additive);
      changed.push_back(i);
    }
    m = step % 2 ? std::move(m).updated(feats, changed) : m.updated(feats, changed);
    const CellularModel full = CellularModel::build(feats);
    if (held) {
      const CellularModel old = CellularModel::build(before);
      EXPECT_EQ(held->labelHash(), old.labelHash());
      EXPECT_EQ(held->cells().size(), old.cells().size());
      expectSameCellFaces(*held, old);
    }
    EXPECT_EQ(m.labelHash(), full.labelHash()) << "step " << step;
    ASSERT_EQ(m.cells().size(), full.cells().size()) << "step " << step;
    for (std::size_t k = 0; k < full.cells().size(); ++k) {
      EXPECT_EQ(m.cells()[k].owners, full.cells()[k].owners);
      EXPECT_EQ(m.cells()[k].voxels, full.cells()[k].voxels);
      EXPECT_EQ(m.cells()[k].neighbours, full.cells()[k].neighbours);
      // Bounds come from per-component statistics kept across updates.
      EXPECT_EQ(m.cells()[k].bounds.lo, full.cells()[k].bounds.lo);
      EXPECT_EQ(m.cells()[k].bounds.hi, full.cells()[k].bounds.hi);
    }
    EXPECT_EQ(m.ownerLists(), full.ownerLists());
    expectSameCellFaces(m, full);
  }
}

TEST(CellularModel, UpdatesFarFromMostBlocksKeepTheRestExactly) {
  // A long bar with a ball at each end; only one ball moves, so most blocks
  // (and their interface records) are kept from the previous model.
  const double h = 0.1;
  const auto sphereAt = [&](const Vec3& c, double r) {
    return nurbs::makeSphere(r, 1e-9).transformed(Eigen::Affine3d(Eigen::Translation3d(c)));
  };
  std::vector<FeatureInput> feats{feature("bar", nurbs::makeBox(Vec3(12, 2, 2), 1e-9), h),
                                  feature("left", sphereAt(Vec3(1, 1, 2), 0.8), h),
                                  feature("right", sphereAt(Vec3(11, 1, 2), 0.8), h, false)};
  CellularModel m = CellularModel::build(feats);
  for (int step = 0; step < 4; ++step) {
    feats[2] = feature("right", sphereAt(Vec3(11 - 0.13 * step, 1 + 0.07 * step, 2 - 0.1 * step), 0.8), h, false);
    m = m.updated(feats, {2});
    const CellularModel full = CellularModel::build(feats);
    EXPECT_EQ(m.labelHash(), full.labelHash()) << "step " << step;
    ASSERT_EQ(m.cells().size(), full.cells().size());
    for (std::size_t k = 0; k < full.cells().size(); ++k) {
      EXPECT_EQ(m.cells()[k].neighbours, full.cells()[k].neighbours);
      EXPECT_EQ(m.cells()[k].touchesOutside, full.cells()[k].touchesOutside);
      EXPECT_EQ(m.cells()[k].voxels, full.cells()[k].voxels);
      EXPECT_EQ(m.cells()[k].bounds.lo, full.cells()[k].bounds.lo);
      EXPECT_EQ(m.cells()[k].bounds.hi, full.cells()[k].bounds.hi);
    }
    expectSameCellFaces(m, full);
  }
}

TEST(CellularModel, UpdatesAddingAndRemovingBlocksBesideKeptOnesEqualFullRebuilds) {
  // A peg through a thin plate, moved in steps of a fraction of a block and
  // grown and shrunk, so that blocks above and below the plate appear and
  // disappear beside blocks the update keeps: the kept blocks' faces
  // towards them (interfaces with the peg, or with unowned space) are the
  // ones an update re-scans, and the rest of their records is kept.
  const double h = 0.1;
  const auto pegAt = [&](double x, double y, double z0, double len) {
    return nurbs::makeBox(Vec3(0.5, 0.35, len), 1e-9).transformed(Eigen::Affine3d(Eigen::Translation3d(x, y, z0)));
  };
  // A post beside the peg's first places (its blocks are on their +x side,
  // so the post's blocks keep their labels while their -x faces change).
  std::vector<FeatureInput> feats{
      feature("plate", nurbs::makeBox(Vec3(4, 3, 0.4), 1e-9), h), feature("peg", pegAt(1.0, 0.9, -0.55, 1.5), h),
      feature("slot", pegAt(2.6, 1.7, 0.1, 0.6), h, false), feature("post", pegAt(1.6, 0.85, 0.2, 1.2), h)};
  CellularModel m = CellularModel::build(feats);
  const double steps[][4] = {{0.3, 0.4, -0.55, 1.5}, {1.0, 0.9, -0.55, 1.5}, {1.13, 0.93, -1.3, 2.9},
                             {0.2, 1.02, -0.2, 0.9}, {2.45, 1.6, -0.9, 1.8}, {1.05, 0.95, 0.05, 1.3},
                             {2.5, 1.66, 0.05, 0.3}, {1.0, 0.9, -0.55, 1.5}};
  for (std::size_t step = 0; step < std::size(steps); ++step) {
    const double* s = steps[step];
    feats[1] = feature("peg", pegAt(s[0], s[1], s[2], s[3]), h);
    m = step % 2 ? std::move(m).updated(feats, {1}) : m.updated(feats, {1});
    const CellularModel full = CellularModel::build(feats);
    EXPECT_EQ(m.labelHash(), full.labelHash()) << "step " << step;
    ASSERT_EQ(m.cells().size(), full.cells().size()) << "step " << step;
    for (std::size_t k = 0; k < full.cells().size(); ++k) {
      EXPECT_EQ(m.cells()[k].neighbours, full.cells()[k].neighbours) << "step " << step;
      EXPECT_EQ(m.cells()[k].touchesOutside, full.cells()[k].touchesOutside) << "step " << step;
    }
    expectSameCellFaces(m, full);
  }
}

TEST(CellularModel, CellFacesCarryTheFeatureFacesAndTheModelBoundary) {
  // A block with a blind pocket from its top: the pocket's entrance lies on
  // the block's top and is not on the model boundary; its walls and floor are.
  nurbs::Brep pocket;
  const auto m = pocketedBlock(1.0, 0.05, &pocket); // opening in the top
  const nurbs::Brep block = nurbs::makeBox(Vec3(4, 4, 2), 1e-9);
  ASSERT_EQ(m.cells().size(), 2u);
  const int solid = m.cellAt(Vec3(0.5, 0.5, 0.5)), hole = m.cellAt(Vec3(2, 2, 1.5));
  const auto find = [&](int a, int b) -> const CellFace* {
    for (const auto& f : m.cellFaces())
      if ((f.cellA == a && f.cellB == b) || (f.cellA == b && f.cellB == a))
        return &f;
    return nullptr;
  };
  const CellFace* skin = find(solid, -1);
  const CellFace* walls = find(std::min(solid, hole), std::max(solid, hole));
  const CellFace* entrance = find(hole, -1);
  ASSERT_TRUE(skin && walls && entrance);
  EXPECT_TRUE(skin->onModelBoundary);
  EXPECT_TRUE(walls->onModelBoundary);
  EXPECT_FALSE(entrance->onModelBoundary); // void against unowned space
  // Areas (grid-aligned faces: exact): block skin less the entrance, pocket walls + floor, entrance.
  EXPECT_NEAR(skin->area, 2 * (16 + 8 + 8) - 1, 1e-9);
  EXPECT_NEAR(walls->area, 4 * 1 + 1, 1e-9);
  EXPECT_NEAR(entrance->area, 1, 1e-9);
  // Feature faces: the entrance is the pocket's top ("end") and the block's top ("end").
  const auto has = [](const CellFace* f, int feat, int face) {
    return std::find(f->featureFaces.begin(), f->featureFaces.end(), std::make_pair(feat, face)) !=
           f->featureFaces.end();
  };
  EXPECT_TRUE(has(entrance, 1, pocket.findFace("end")));
  EXPECT_TRUE(has(entrance, 0, block.findFace("end")));
  EXPECT_TRUE(has(walls, 1, pocket.findFace("lateral")));
  EXPECT_TRUE(has(walls, 1, pocket.findFace("start")));
  EXPECT_FALSE(has(walls, 0, block.findFace("end")));
}

TEST(CellularModel, ModelMeasuresMatchTheClosedForm) {
  // A 4 x 4 x 2 block with a pocket 1 x 1 and 0.75 deep, open at the top
  // face: volume 32 - 0.75, area 64 - 1 (the opening) + 1 (the floor) +
  // 4 · 0.75 (the walls) = 67.
  const double h = 0.05;
  const std::vector<FeatureInput> in{feature("block", nurbs::makeBox(Vec3(4, 4, 2), 1e-9), h),
                                     feature("pocket", unitBoxAt(Vec3(1.5, 1.5, 1.25)), h, false)};
  const ModelMeasures mm = measureModel(in);
  EXPECT_TRUE(nearRel(mm.volume, 31.25, 0.005)) << mm.volume;
  EXPECT_TRUE(nearRel(mm.area, 67.0, 0.02)) << mm.area;
  // Level-set measures of one feature.
  EXPECT_TRUE(nearRel(in[0].levelSet.volume(), 32.0, 0.005));
  EXPECT_TRUE(nearRel(in[0].levelSet.area(), 64.0, 0.02));
  // No additive feature: no material, a clear error.
  EXPECT_THROW(measureModel({in[1]}), InputError);
}

/// The cells, their voxel counts and the voxel faces between every two cells
/// equal a flood fill of the dense label array, done here voxel by voxel
/// with none of the model's block or run machinery.
/// At least `minPairs` pairs of cells (or a cell and outside) meet.
void expectCellsAreAFloodFillOfTheLabels(const CellularModel& m, std::size_t minPairs) {
  const double h = m.voxelSize();
  const auto d = m.denseLabels();
  const int nx = d.shape[0], ny = d.shape[1], nz = d.shape[2];
  const auto at = [&](int x, int y, int z) {
    return d.values[(static_cast<std::size_t>(x) * static_cast<std::size_t>(ny) + static_cast<std::size_t>(y)) *
                        static_cast<std::size_t>(nz) +
                    static_cast<std::size_t>(z)];
  };
  const auto inside = [&](int x, int y, int z) { return x >= 0 && y >= 0 && z >= 0 && x < nx && y < ny && z < nz; };
  // Flood fill: each component's voxel count, and the model's cell at its first voxel.
  std::vector<int> comp(d.values.size(), -1);
  std::vector<std::size_t> voxels;
  std::vector<int> cellOf;
  const int step[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  const auto index = [&](int x, int y, int z) {
    return (static_cast<std::size_t>(x) * static_cast<std::size_t>(ny) + static_cast<std::size_t>(y)) *
               static_cast<std::size_t>(nz) +
           static_cast<std::size_t>(z);
  };
  for (int x = 0; x < nx; ++x)
    for (int y = 0; y < ny; ++y)
      for (int z = 0; z < nz; ++z) {
        if (!at(x, y, z) || comp[index(x, y, z)] >= 0)
          continue;
        const int c = static_cast<int>(voxels.size());
        voxels.push_back(0);
        cellOf.push_back(
            m.cellAt(Vec3((d.origin[0] + x + 0.5) * h, (d.origin[1] + y + 0.5) * h, (d.origin[2] + z + 0.5) * h)));
        std::vector<std::array<int, 3>> stack{{x, y, z}};
        comp[index(x, y, z)] = c;
        while (!stack.empty()) {
          const auto v = stack.back();
          stack.pop_back();
          ++voxels.back();
          for (const auto& s : step) {
            const int a = v[0] + s[0], b = v[1] + s[1], e = v[2] + s[2];
            if (inside(a, b, e) && comp[index(a, b, e)] < 0 && at(a, b, e) == at(v[0], v[1], v[2])) {
              comp[index(a, b, e)] = c;
              stack.push_back({a, b, e});
            }
          }
        }
      }
  ASSERT_EQ(voxels.size(), m.cells().size());
  std::set<int> seen;
  for (std::size_t c = 0; c < voxels.size(); ++c) {
    ASSERT_GE(cellOf[c], 0);
    EXPECT_TRUE(seen.insert(cellOf[c]).second) << "two components in cell " << cellOf[c];
    EXPECT_EQ(m.cells()[static_cast<std::size_t>(cellOf[c])].voxels, voxels[c]) << c;
  }
  // Voxel faces between cells (-1: unowned, also beyond the array).
  std::map<std::pair<int, int>, std::size_t> faces;
  for (int x = -1; x < nx; ++x)
    for (int y = -1; y < ny; ++y)
      for (int z = -1; z < nz; ++z)
        for (int a = 0; a < 3; ++a) {
          const int p[3] = {x, y, z};
          int q[3] = {x, y, z};
          ++q[a];
          const bool pin = inside(p[0], p[1], p[2]), qin = inside(q[0], q[1], q[2]);
          if (!pin && !qin)
            continue;
          const int lp = pin ? at(p[0], p[1], p[2]) : 0, lq = qin ? at(q[0], q[1], q[2]) : 0;
          if (lp == lq)
            continue;
          const int cp = lp ? cellOf[static_cast<std::size_t>(comp[index(p[0], p[1], p[2])])] : -1;
          const int cq = lq ? cellOf[static_cast<std::size_t>(comp[index(q[0], q[1], q[2])])] : -1;
          const int lo = cp < 0 ? cq : cq < 0 ? cp : std::min(cp, cq);
          const int hi = cp < 0 || cq < 0 ? -1 : std::max(cp, cq);
          ++faces[{lo, hi}];
        }
  std::map<std::pair<int, int>, std::size_t> model;
  for (const auto& f : m.cellFaces())
    model[{f.cellA, f.cellB}] = f.voxelFaces;
  EXPECT_GE(faces.size(), minPairs);
  EXPECT_EQ(faces, model);
}

TEST(CellularModel, CellsAreTheConnectedComponentsOfTheLabels) {
  // Random rods and boxes, some subtractive, overlapping one another (fixed seed).
  const double h = 0.1;
  std::mt19937 rng(2026);
  std::uniform_real_distribution<double> U(0, 1);
  std::vector<FeatureInput> in;
  for (int k = 0; k < 12; ++k) {
    const Vec3 at(3 * U(rng), 3 * U(rng), 3 * U(rng));
    nurbs::Brep b = k % 3 == 2 ? unitBoxAt(at)
                               : rod(0.2 + 0.5 * U(rng), 1 + 2 * U(rng), Vec3(U(rng) - 0.5, U(rng) - 0.5, U(rng)))
                                     .transformed(Eigen::Affine3d(Eigen::Translation3d(at)));
    in.push_back(feature("f" + std::to_string(k), b, h, k % 4 != 3));
  }
  expectCellsAreAFloodFillOfTheLabels(CellularModel::build(in), 20);
}

TEST(CellularModel, VoxelCentresInsideObliqueRodsAreThoseOfTheClosedForm) {
  // Scan conversion against the closed form: every voxel centre clearly
  // inside (or outside) an oblique rod, by more than the tessellation's
  // error, is labelled (or not) — rods along directions the triangles'
  // spans meet at every slant, fine tessellations (error 1e-6).
  const double h = 0.1, r = 0.7, L = 2.5, tol = 1e-6;
  for (const Vec3& dir : {Vec3(1, 2, 3), Vec3(-3, 1, 0.5), Vec3(0.2, -0.1, 1), Vec3(1, 0, 0)}) {
    const Vec3 a = dir.normalized();
    implicit::SamplingOptions o;
    o.voxelSize = h;
    o.tessellationTolerance = tol;
    const auto m = CellularModel::build({{"rod", true, implicit::sampleBrep(rod(r, L, a), o, "rod")}});
    const auto d = m.denseLabels();
    std::size_t checked = 0, wrong = 0;
    for (int x = 0; x < d.shape[0]; ++x)
      for (int y = 0; y < d.shape[1]; ++y)
        for (int z = 0; z < d.shape[2]; ++z) {
          const Vec3 p((d.origin[0] + x + 0.5) * h, (d.origin[1] + y + 0.5) * h, (d.origin[2] + z + 0.5) * h);
          const double along = p.dot(a), radial = (p - along * a).norm();
          // Signed distance to the rod (negative inside).
          const double sd = std::max(radial - r, std::abs(along) - 0.5 * L);
          if (std::abs(sd) <= 10 * tol)
            continue;
          ++checked;
          const bool labelled = d.values[(static_cast<std::size_t>(x) * static_cast<std::size_t>(d.shape[1]) +
                                          static_cast<std::size_t>(y)) *
                                             static_cast<std::size_t>(d.shape[2]) +
                                         static_cast<std::size_t>(z)] != 0;
          if (labelled != (sd < 0))
            ++wrong;
        }
    EXPECT_GT(checked, 5000u) << dir.transpose();
    EXPECT_EQ(wrong, 0u) << dir.transpose();
    // Every voxel labelled lies in the dense box, and the box holds the rod's voxels.
    std::size_t inside = 0;
    for (const auto& c : m.cells())
      inside += c.voxels;
    EXPECT_NEAR(static_cast<double>(inside) * h * h * h, kPi * r * r * L, 0.03 * kPi * r * r * L);
  }
}

TEST(CellularModel, SeventyFeaturesOverOneBlockAreLabelledAsTheyOverlap) {
  // More features over one block than a 64-bit signature holds: 70 unit
  // boxes, box k at (0.004 k, 0.004 k, 0.004 k) (no voxel centre within
  // 0.002 of a face). Every voxel's owners are the boxes containing its
  // centre, and the cells are a flood fill of the labels.
  const double h = 0.1;
  std::vector<FeatureInput> in;
  for (int k = 0; k < 70; ++k)
    in.push_back(feature("b" + std::to_string(k), unitBoxAt(Vec3::Constant(0.004 * k)), h));
  const auto m = CellularModel::build(in);
  std::size_t checked = 0, most = 0;
  for (int x = -2; x < 14; ++x)
    for (int y = -2; y < 14; ++y)
      for (int z = -2; z < 14; ++z) {
        const Vec3 p((x + 0.5) * h, (y + 0.5) * h, (z + 0.5) * h);
        std::vector<int> owners;
        for (int k = 0; k < 70; ++k)
          if (((p.array() >= 0.004 * k) && (p.array() <= 1 + 0.004 * k)).all())
            owners.push_back(k);
        const int c = m.cellAt(p);
        if (owners.empty()) {
          EXPECT_EQ(c, -1) << p.transpose();
          continue;
        }
        ASSERT_GE(c, 0) << p.transpose();
        EXPECT_EQ(m.cells()[static_cast<std::size_t>(c)].owners, owners) << p.transpose();
        most = std::max(most, owners.size());
        ++checked;
      }
  EXPECT_GT(checked, 1000u);
  EXPECT_EQ(most, 70u); // some voxels lie in all 70
  expectCellsAreAFloodFillOfTheLabels(m, 10);
}
