#include "semform/cells/cellular_model.h"

#include "cellular_model_internal.h"
#include "semform/nurbs/error.h"

#include <algorithm>
#include <array>
#include <map>
#include <numeric>
#include <openvdb/tools/LevelSetUtil.h>
#include <openvdb/tree/LeafManager.h>
#include <set>
#include <unordered_map>

namespace semform::cells {

using openvdb::Coord;
using openvdb::Int32Grid;

namespace {

/// Union-find with path halving; the smaller index wins, so roots do not
/// depend on the order of unions.
struct UnionFind {
  std::vector<std::uint32_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  std::uint32_t find(std::uint32_t x) {
    while (parent[x] != x)
      x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(std::uint32_t a, std::uint32_t b) {
    a = find(a), b = find(b);
    if (a != b)
      parent[std::max(a, b)] = std::min(a, b);
  }
};

} // namespace

namespace {

/// Owner-list ids in canonical order (lexicographic by content, the empty
/// list first), so that ids do not depend on the order voxels were
/// labelled in: a full build and an incremental update agree exactly.
void canonicalise(CellularModel::Impl& impl, Int32Grid& labels) {
  std::vector<int> order(impl.lists.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return impl.lists[static_cast<std::size_t>(a)] < impl.lists[static_cast<std::size_t>(b)];
  });
  // Keep only lists still used (updates can orphan some).
  std::vector<char> used(impl.lists.size(), 0);
  used[0] = 1;
  for (auto it = labels.cbeginValueOn(); it; ++it)
    used[static_cast<std::size_t>(*it)] = 1;
  std::vector<int> remap(impl.lists.size(), 0);
  std::vector<std::vector<int>> lists;
  for (int o : order)
    if (used[static_cast<std::size_t>(o)]) {
      remap[static_cast<std::size_t>(o)] = static_cast<int>(lists.size());
      lists.push_back(impl.lists[static_cast<std::size_t>(o)]);
    }
  for (auto it = labels.beginValueOn(); it; ++it)
    it.setValue(remap[static_cast<std::size_t>(*it)]);
  impl.lists = std::move(lists);
}

} // namespace

void finishFromLabels(CellularModel::Impl& implRef, const Int32Grid::Ptr& labels) {
  using Impl = CellularModel::Impl;
  Impl* impl = &implRef;
  canonicalise(*impl, *labels);
  impl->cells.clear();
  auto acc = labels->getAccessor();
  // 2. Connected components of equal labels (6-neighbour union-find over the leaves).
  openvdb::tree::LeafManager<openvdb::Int32Tree> leaves(labels->tree());
  const std::size_t nLeaves = leaves.leafCount();
  std::unordered_map<Coord, std::size_t> leafIndex;
  for (std::size_t l = 0; l < nLeaves; ++l)
    leafIndex.emplace(leaves.leaf(l).origin(), l);
  constexpr std::uint32_t kLeafSize = openvdb::Int32Tree::LeafNodeType::SIZE;
  UnionFind uf(nLeaves * kLeafSize);
  // Neighbour leaves along +x, +y, +z, found once per leaf.
  using Leaf = openvdb::Int32Tree::LeafNodeType;
  constexpr int kDim = static_cast<int>(Leaf::DIM);
  std::vector<std::array<std::int64_t, 3>> nextLeaf(nLeaves, {-1, -1, -1});
  for (std::size_t l = 0; l < nLeaves; ++l)
    for (int axis = 0; axis < 3; ++axis) {
      Coord o = leaves.leaf(l).origin();
      o[axis] += kDim;
      auto it = leafIndex.find(o);
      if (it != leafIndex.end())
        nextLeaf[l][static_cast<std::size_t>(axis)] = static_cast<std::int64_t>(it->second);
    }
  // Offsets in a leaf: x * 64 + y * 8 + z.
  constexpr std::uint32_t kStride[3] = {kDim * kDim, kDim, 1};
  for (std::size_t l = 0; l < nLeaves; ++l) {
    const Leaf& leaf = leaves.leaf(l);
    for (auto it = leaf.cbeginValueOn(); it; ++it) {
      const std::uint32_t off = static_cast<std::uint32_t>(it.pos());
      const auto self = static_cast<std::uint32_t>(l * kLeafSize + off);
      const int label = *it;
      const std::uint32_t local[3] = {off >> 6, (off >> 3) & 7u, off & 7u};
      for (int axis = 0; axis < 3; ++axis) {
        const Leaf* nl = &leaf;
        std::size_t nli = l;
        std::uint32_t noff = off + kStride[axis];
        if (local[axis] == kDim - 1) {
          const std::int64_t nx = nextLeaf[l][static_cast<std::size_t>(axis)];
          if (nx < 0)
            continue;
          nli = static_cast<std::size_t>(nx);
          nl = &leaves.leaf(nli);
          noff = off - (kDim - 1) * kStride[axis];
        }
        if (nl->isValueOn(noff) && nl->getValue(noff) == label)
          uf.unite(self, static_cast<std::uint32_t>(nli * kLeafSize + noff));
      }
    }
  }
  // 3. Cells in order of their first voxel (tree order): deterministic ids.
  auto cellIds = Int32Grid::create(0);
  cellIds->setTransform(labels->transformPtr());
  auto cacc = cellIds->getAccessor();
  std::unordered_map<std::uint32_t, int> rootCell;
  const double h3 = impl->h * impl->h * impl->h;
  for (std::size_t l = 0; l < nLeaves; ++l)
    for (auto it = leaves.leaf(l).cbeginValueOn(); it; ++it) {
      const auto root = uf.find(static_cast<std::uint32_t>(l * kLeafSize + it.pos()));
      auto [pos, added] = rootCell.emplace(root, static_cast<int>(impl->cells.size()));
      if (added) {
        Cell cell;
        cell.id = pos->second;
        cell.owners = impl->lists[static_cast<std::size_t>(*it)];
        cell.material = impl->additive[static_cast<std::size_t>(cell.owners.back())];
        impl->cells.push_back(cell);
      }
      Cell& cell = impl->cells[static_cast<std::size_t>(pos->second)];
      ++cell.voxels;
      const auto w = labels->transform().indexToWorld(it.getCoord());
      cell.bounds.extend(Vec3(w.x() - 0.5 * impl->h, w.y() - 0.5 * impl->h, w.z() - 0.5 * impl->h));
      cell.bounds.extend(Vec3(w.x() + 0.5 * impl->h, w.y() + 0.5 * impl->h, w.z() + 0.5 * impl->h));
      cacc.setValueOn(it.getCoord(), pos->second + 1);
    }
  // 4. Adjacency and cell faces across voxel faces; contact with unowned space.
  struct FaceAcc {
    std::size_t count = 0;
    std::set<std::pair<int, int>> faces;
  };
  std::map<std::pair<int, int>, FaceAcc> faceAcc;
  std::vector<openvdb::Int32Grid::ConstAccessor> fgrid;
  for (const auto& g : impl->faceGrids)
    fgrid.push_back(g->getConstAccessor());
  const std::vector<int> none;
  for (std::size_t l = 0; l < nLeaves; ++l)
    for (auto it = leaves.leaf(l).cbeginValueOn(); it; ++it) {
      const Coord c = it.getCoord();
      const int me = cacc.getValue(c) - 1;
      for (int axis = 0; axis < 3; ++axis)
        for (int sgn : {-1, 1}) {
          Coord n = c;
          n[axis] += sgn;
          const int other = cacc.isValueOn(n) ? cacc.getValue(n) - 1 : -1;
          if (other == me)
            continue;
          if (other < 0)
            impl->cells[static_cast<std::size_t>(me)].touchesOutside = true;
          else
            impl->cells[static_cast<std::size_t>(me)].neighbours.push_back(other);
          if (other >= 0 && other < me)
            continue; // each interface once (from its lower cell)
          FaceAcc& fa = faceAcc[{me, other}];
          ++fa.count;
          // The features whose membership changes here, and their faces.
          const auto& A = impl->cells[static_cast<std::size_t>(me)].owners;
          const auto& B = other >= 0 ? impl->cells[static_cast<std::size_t>(other)].owners : none;
          std::vector<int> diff;
          std::set_symmetric_difference(A.begin(), A.end(), B.begin(), B.end(), std::back_inserter(diff));
          for (int f : diff) {
            if (static_cast<std::size_t>(f) >= fgrid.size())
              continue;
            auto& fg = fgrid[static_cast<std::size_t>(f)];
            const int id = fg.isValueOn(c) ? fg.getValue(c) : fg.isValueOn(n) ? fg.getValue(n) : -1;
            if (id >= 0)
              fa.faces.insert({f, id});
          }
        }
    }
  impl->cellFaces.clear();
  const double h2 = impl->h * impl->h;
  for (const auto& [key, fa] : faceAcc) {
    CellFace cf;
    cf.cellA = key.second < 0 ? key.first : std::min(key.first, key.second);
    cf.cellB = key.second < 0 ? -1 : std::max(key.first, key.second);
    cf.voxelFaces = fa.count;
    cf.area = static_cast<double>(fa.count) * h2;
    cf.featureFaces.assign(fa.faces.begin(), fa.faces.end());
    const bool ma = impl->cells[static_cast<std::size_t>(cf.cellA)].material;
    const bool mb = cf.cellB >= 0 && impl->cells[static_cast<std::size_t>(cf.cellB)].material;
    cf.onModelBoundary = ma != mb;
    impl->cellFaces.push_back(std::move(cf));
  }
  std::sort(impl->cellFaces.begin(), impl->cellFaces.end(), [](const CellFace& x, const CellFace& y) {
    return std::make_pair(x.cellA, x.cellB) < std::make_pair(y.cellA, y.cellB);
  });
  for (auto& cell : impl->cells) {
    cell.volume = static_cast<double>(cell.voxels) * h3;
    std::sort(cell.neighbours.begin(), cell.neighbours.end());
    cell.neighbours.erase(std::unique(cell.neighbours.begin(), cell.neighbours.end()), cell.neighbours.end());
  }
  impl->labels = labels;
  impl->cellIds = cellIds;
}

CellularModel CellularModel::build(const std::vector<FeatureInput>& features) {
  auto impl = std::make_shared<Impl>();
  if (features.empty())
    throw InputError("features", "a cellular model needs at least one feature");
  impl->h = features[0].levelSet.voxelSize();
  impl->featureCount = features.size();
  for (const auto& f : features) {
    if (f.levelSet.voxelSize() != impl->h)
      throw InputError("feature '" + f.id + "'", "sampled at voxel size " + formatNumber(f.levelSet.voxelSize()) +
                                                     ", the model at " + formatNumber(impl->h) +
                                                     ": all features must share one voxel size");
    impl->additive.push_back(f.additive);
  }
  // 1. Label grid: owner lists interned; transitions (list, feature) cached.
  auto labels = Int32Grid::create(0);
  labels->setTransform(implicit::sharedTransform(impl->h));
  std::map<std::vector<int>, int> intern{{{}, 0}};
  auto& ltree = labels->tree();
  for (std::size_t i = 0; i < features.size(); ++i) {
    const auto& sdf = *features[i].levelSet.impl().sdf;
    auto inside = openvdb::tools::sdfInteriorMask(sdf, 0.0f);
    inside->tree().voxelizeActiveTiles();
    // Transitions old list -> old list + {i}, by old id (features come in
    // precedence order, so appending keeps lists sorted).
    std::vector<int> next(impl->lists.size(), -1);
    const auto sacc = sdf.getConstAccessor();
    // Leaf by leaf: one label leaf and one distance leaf per mask leaf, then
    // plain offsets (no per-voxel tree look-ups).
    for (auto leafIt = inside->tree().cbeginLeaf(); leafIt; ++leafIt) {
      const auto& mleaf = *leafIt;
      auto* lleaf = ltree.touchLeaf(mleaf.origin());
      const auto* sleaf = sdf.tree().probeConstLeaf(mleaf.origin());
      const float tile = sleaf ? 0.0f : sacc.getValue(mleaf.origin());
      for (auto it = mleaf.cbeginValueOn(); it; ++it) {
        const auto off = it.pos();
        // sdfInteriorMask also marks the voxels just outside the zero
        // crossing: a voxel belongs to the feature when its centre is inside.
        if (!((sleaf ? sleaf->getValue(off) : tile) < 0.0f))
          continue;
        const int old = lleaf->isValueOn(off) ? lleaf->getValue(off) : 0;
        if (static_cast<std::size_t>(old) >= next.size())
          next.resize(impl->lists.size(), -1);
        int& t = next[static_cast<std::size_t>(old)];
        if (t < 0) {
          std::vector<int> l = impl->lists[static_cast<std::size_t>(old)];
          l.push_back(static_cast<int>(i));
          auto [pos, added] = intern.emplace(l, static_cast<int>(impl->lists.size()));
          if (added)
            impl->lists.push_back(l);
          t = pos->second;
        }
        lleaf->setValueOn(off, t);
      }
    }
  }
  for (const auto& f : features) {
    impl->featureBoxes.push_back(f.levelSet.impl().sdf->evalActiveVoxelBoundingBox());
    impl->faceGrids.push_back(f.levelSet.impl().faces);
  }
  finishFromLabels(*impl, labels);
  CellularModel m;
  m.impl_ = impl;
  return m;
}

CellularModel CellularModel::updated(const std::vector<FeatureInput>& features,
                                     const std::vector<std::size_t>& changed) const {
  const Impl& old = *impl_;
  if (features.size() != old.featureCount && features.size() != old.featureCount + 1)
    throw InputError("features",
                     "an incremental update takes the same features or one more at the end; rebuild otherwise");
  auto impl = std::make_shared<Impl>();
  impl->h = old.h;
  impl->featureCount = features.size();
  impl->lists = old.lists;
  for (const auto& f : features) {
    if (f.levelSet.voxelSize() != impl->h)
      throw InputError("feature '" + f.id + "'", "sampled at voxel size " + formatNumber(f.levelSet.voxelSize()) +
                                                     ", the model at " + formatNumber(impl->h));
    impl->additive.push_back(f.additive);
    impl->featureBoxes.push_back(f.levelSet.impl().sdf->evalActiveVoxelBoundingBox());
    impl->faceGrids.push_back(f.levelSet.impl().faces);
  }
  // The region to re-label: every changed feature's old and new extent.
  std::vector<openvdb::CoordBBox> region;
  for (std::size_t i : changed) {
    if (i >= features.size())
      throw InputError("changed", "feature index " + std::to_string(i) + " is out of range");
    if (i < old.featureBoxes.size() && !old.featureBoxes[i].empty())
      region.push_back(old.featureBoxes[i]);
    if (!impl->featureBoxes[i].empty())
      region.push_back(impl->featureBoxes[i]);
  }
  auto labels = old.labels->deepCopy();
  auto acc = labels->getAccessor();
  std::map<std::vector<int>, int> intern;
  for (std::size_t k = 0; k < impl->lists.size(); ++k)
    intern.emplace(impl->lists[k], static_cast<int>(k));
  std::vector<openvdb::FloatGrid::ConstAccessor> sdf;
  for (const auto& f : features)
    sdf.push_back(f.levelSet.impl().sdf->getConstAccessor());
  std::vector<int> owners;
  for (const auto& box : region)
    for (auto c = box.beginXYZ(); c; ++c) {
      const Coord ijk = *c;
      owners.clear();
      for (std::size_t f = 0; f < features.size(); ++f)
        if (impl->featureBoxes[f].isInside(ijk) && sdf[f].getValue(ijk) < 0.0f)
          owners.push_back(static_cast<int>(f));
      if (owners.empty()) {
        if (acc.isValueOn(ijk))
          acc.setValueOff(ijk, 0);
        continue;
      }
      auto [pos, added] = intern.emplace(owners, static_cast<int>(impl->lists.size()));
      if (added)
        impl->lists.push_back(owners);
      acc.setValueOn(ijk, pos->second);
    }
  finishFromLabels(*impl, labels);
  CellularModel m;
  m.impl_ = impl;
  return m;
}

double CellularModel::voxelSize() const {
  return impl_->h;
}
const std::vector<Cell>& CellularModel::cells() const {
  return impl_->cells;
}
const std::vector<CellFace>& CellularModel::cellFaces() const {
  return impl_->cellFaces;
}
const std::vector<std::vector<int>>& CellularModel::ownerLists() const {
  return impl_->lists;
}

std::vector<FeatureVolume> CellularModel::featureVolumes() const {
  std::vector<FeatureVolume> v(impl_->featureCount);
  for (const auto& c : impl_->cells) {
    for (int f : c.owners)
      v[static_cast<std::size_t>(f)].volume += c.volume;
    v[static_cast<std::size_t>(c.owners.back())].contributed += c.volume;
  }
  return v;
}

std::vector<Overlap> CellularModel::overlaps() const {
  std::map<std::pair<int, int>, double> acc;
  for (const auto& c : impl_->cells)
    for (std::size_t i = 0; i < c.owners.size(); ++i)
      for (std::size_t j = i + 1; j < c.owners.size(); ++j)
        acc[{c.owners[i], c.owners[j]}] += c.volume;
  std::vector<Overlap> out;
  for (const auto& [k, v] : acc)
    out.push_back({k.first, k.second, v});
  return out;
}

int CellularModel::cellAt(const Vec3& w) const {
  const Coord ijk = impl_->cellIds->transform().worldToIndexCellCentered(openvdb::Vec3d(w.x(), w.y(), w.z()));
  const auto acc = impl_->cellIds->getConstAccessor();
  return acc.isValueOn(ijk) ? acc.getValue(ijk) - 1 : -1;
}

std::uint64_t CellularModel::labelHash() const {
  std::uint64_t hsh = 1469598103934665603ull;
  const auto mix = [&](std::uint64_t v) {
    hsh ^= v;
    hsh *= 1099511628211ull;
  };
  for (auto it = impl_->labels->cbeginValueOn(); it; ++it) {
    const Coord c = it.getCoord();
    mix(static_cast<std::uint64_t>(static_cast<std::uint32_t>(c.x())));
    mix(static_cast<std::uint64_t>(static_cast<std::uint32_t>(c.y())));
    mix(static_cast<std::uint64_t>(static_cast<std::uint32_t>(c.z())));
    mix(static_cast<std::uint64_t>(*it));
  }
  return hsh;
}

} // namespace semform::cells
