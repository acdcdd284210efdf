#include "semform/cells/cellular_model.h"

#include "cellular_model_internal.h"
#include "features_internal.h"
#include "semform/nurbs/error.h"
#include "semform/nurbs/hash.h"
#include "union_find.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>
#include <tuple>
#include <unordered_map>

// The labelling works on its own block-sparse arrays rather than on an
// OpenVDB tree: an owner list per voxel is a transition function of the
// features' interiors, and OpenVDB has no operation that combines N trees'
// tiles and leaves into such lists, nor a connected-components tool for
// multi-valued grids. Blocks are OpenVDB's leaf regions, so interior tiles
// stay one element each (a whole block is labelled and joined with a single
// operation) and the export turns the result back into a pruned Int32Grid.

namespace semform::cells {

using openvdb::Coord;
using openvdb::Int32Grid;

namespace {

using implicit::kKeyBias;
using implicit::kKeyBits;
using implicit::kKeyMask;
using implicit::kKeyStep;
/// Offset steps to the next voxel along x, y, z inside a block.
constexpr int kOffStep[3] = {64, 8, 1};
constexpr int kOffShift[3] = {6, 3, 0}; ///< log2 of kOffStep (a shift, not a division, in the voxel loops)
constexpr std::uint16_t kNoComp = 0xffff;
// FaceRecord::dir besides the six neighbours: this block, or unowned space
// across face d (kUnowned + d), so that an update can replace one face's
// records of a block next to the re-labelled region and keep the rest.
constexpr std::uint8_t kSelf = 6, kUnowned = 8;
/// blockRecords' parts: the block's inside, and each of its six faces (bit 1 + d).
constexpr unsigned kInside = 1u, kAllParts = 0x7fu;
constexpr unsigned facePart(int d) {
  return 1u << (1 + d);
}

/// The voxel of face index u (0..63) at depth d along axis a: the two other
/// axes in order, the first of them the slower.
constexpr int faceOffset(int a, int u, int d) {
  const int s = u >> 3, t = u & 7;
  int c[3] = {0, 0, 0};
  const int lo = (a + 1) % 3 < (a + 2) % 3 ? (a + 1) % 3 : (a + 2) % 3;
  c[a] = d;
  c[lo] = s;
  c[3 - a - lo] = t;
  return c[0] * 64 + c[1] * 8 + c[2];
}
/// faceOffset for depth 0 ([a][0]) and 7 ([a][1]), tabulated.
constexpr auto kFaceOffsets = [] {
  std::array<std::array<std::array<int, 64>, 2>, 3> t{};
  for (int a = 0; a < 3; ++a)
    for (int u = 0; u < 64; ++u) {
      t[static_cast<std::size_t>(a)][0][static_cast<std::size_t>(u)] = faceOffset(a, u, 0);
      t[static_cast<std::size_t>(a)][1][static_cast<std::size_t>(u)] = faceOffset(a, u, 7);
    }
  return t;
}();

int local(int off, int axis) {
  return (off >> kOffShift[axis]) & 7;
}

/// The index of the element of `v` that `is`, tried at `last` first, else
/// of `make()` appended: for the handful of records and label pairs a block
/// meets in runs, over and over.
template <class T, class Is, class Make>
[[gnu::always_inline]] inline std::size_t findFrom(std::vector<T>& v, std::size_t last, Is is, Make make) {
  if (last < v.size() && is(v[last]))
    return last;
  for (std::size_t i = 0; i < v.size(); ++i)
    if (is(v[i]))
      return i;
  v.push_back(make());
  return v.size() - 1;
}

/// Whether a row of 8 voxels (contiguous along z) holds one value throughout.
template <class T> bool oneValue(const T* row) {
  return std::memcmp(row, row + 1, (kBlockDim - 1) * sizeof *row) == 0;
}

std::size_t indexOf(const std::vector<BlockKey>& keys, BlockKey k) {
  const auto it = std::lower_bound(keys.begin(), keys.end(), k);
  return it != keys.end() && *it == k ? static_cast<std::size_t>(it - keys.begin()) : keys.size();
}

/// Owner lists of one block, from the features covering it: local lists
/// (labels 1..n index them) and 512 local labels, or none for a uniform block.
struct LocalBlock {
  BlockKey key = 0;
  std::vector<std::vector<int>> lists;
  /// The voxels' local labels (0: unowned, i + 1: lists[i]) in the block
  /// they will be stored in (storeLabels turns them into list ids in
  /// place); null: uniform (lists[0] everywhere).
  std::shared_ptr<MixedBlock> voxels;
};

struct Entry {
  BlockKey key;
  std::int32_t feature;
  std::int32_t mask;
  bool operator<(const Entry& o) const { return key != o.key ? key < o.key : feature < o.feature; }
};

LocalBlock labelBlock(const Entry* e, std::size_t k, const std::vector<FeatureBlocksPtr>& fb) {
  LocalBlock out;
  out.key = e[0].key;
  bool whole = true;
  for (std::size_t j = 0; j < k; ++j)
    whole = whole && e[j].mask < 0;
  if (whole) {
    std::vector<int> l;
    for (std::size_t j = 0; j < k; ++j)
      l.push_back(e[j].feature);
    out.lists.push_back(std::move(l));
    return out;
  }
  // Word by word (64 voxels): the voxels split into groups of one signature
  // (bit j: inside the j-th covering feature; W words for k features) by
  // each feature's mask word in turn; a group's label is its signature's
  // local list. A few groups per word, where a signature per voxel was looked
  // up 512 times.
  const std::size_t W = (k + 63) / 64;
  out.voxels = std::make_shared_for_overwrite<MixedBlock>();
  std::int32_t* lab = out.voxels->labels.data();
  std::fill_n(lab, kBlockVoxels, 0);
  std::vector<std::uint64_t> sigs; // local list i's signature at [i·W, (i+1)·W)
  // Groups of one word: their voxels and signatures (at most 64 groups).
  std::vector<std::uint64_t> voxels(64), next(64), sig(64 * W), nextSig(64 * W);
  for (std::size_t w = 0; w < kBlockVoxels / 64; ++w) {
    std::size_t n = 1;
    voxels[0] = ~std::uint64_t{0};
    std::fill_n(sig.begin(), W, 0);
    for (std::size_t j = 0; j < k; ++j) {
      const std::uint64_t mw =
          e[j].mask < 0 ? ~std::uint64_t{0}
                        : fb[static_cast<std::size_t>(e[j].feature)]->masks[static_cast<std::size_t>(e[j].mask)][w];
      std::size_t m = 0;
      for (std::size_t g = 0; g < n; ++g)
        for (const bool in : {true, false})
          if (const std::uint64_t part = voxels[g] & (in ? mw : ~mw)) {
            next[m] = part;
            std::copy_n(&sig[g * W], W, &nextSig[m * W]);
            if (in)
              nextSig[m * W + j / 64] |= std::uint64_t{1} << (j % 64);
            ++m;
          }
      voxels.swap(next);
      sig.swap(nextSig);
      n = m;
    }
    for (std::size_t g = 0; g < n; ++g) {
      const std::uint64_t* s = &sig[g * W];
      if (std::all_of(s, s + W, [](std::uint64_t x) { return x == 0; }))
        continue; // unowned: label 0
      std::size_t i = 0;
      while (i < out.lists.size() && !std::equal(s, s + W, &sigs[i * W]))
        ++i;
      if (i == out.lists.size()) {
        std::vector<int> l;
        for (std::size_t j = 0; j < k; ++j)
          if ((s[j / 64] >> (j % 64)) & 1u)
            l.push_back(e[j].feature);
        out.lists.push_back(std::move(l));
        sigs.insert(sigs.end(), s, s + W);
      }
      for (std::uint64_t v = voxels[g]; v; v &= v - 1)
        lab[w * 64 + static_cast<std::size_t>(__builtin_ctzll(v))] = static_cast<std::int32_t>(i + 1);
    }
  }
  return out;
}

/// The connected components of one mixed block's equally labelled voxels
/// (face neighbours, label 0 left out): `comp` per voxel (kNoComp for label
/// 0), numbered in order of each component's first voxel; returns how many.
/// Over runs of equal labels along z (a row of 8 voxels is contiguous),
/// united with the overlapping runs of the rows at y - 1 and x - 1: a
/// block has a few runs per row, so this does an eighth of a voxel-wise
/// union-find's work.
std::uint16_t blockComponents(const std::int32_t* lab, std::uint16_t* comp) {
  struct Run {
    std::uint16_t start; // offset of its first voxel
    std::uint8_t end;    // z past its last voxel
  };
  std::array<Run, kBlockVoxels> runs;
  std::array<std::uint16_t, kBlockDim * kBlockDim + 1> rowStart;
  std::uint16_t nr = 0;
  for (int row = 0; row < kBlockDim * kBlockDim; ++row) {
    rowStart[static_cast<std::size_t>(row)] = nr;
    const std::int32_t* l = lab + row * kBlockDim;
    if (oneValue(l)) { // most rows
      if (l[0])
        runs[nr++] = {static_cast<std::uint16_t>(row * kBlockDim), static_cast<std::uint8_t>(kBlockDim)};
      continue;
    }
    for (int z = 0; z < kBlockDim;) {
      int e = z + 1;
      while (e < kBlockDim && l[e] == l[z])
        ++e;
      if (l[z])
        runs[nr++] = {static_cast<std::uint16_t>(row * kBlockDim + z), static_cast<std::uint8_t>(e)};
      z = e;
    }
  }
  rowStart[kBlockDim * kBlockDim] = nr;
  // Union-find over runs; the smaller run wins, so a root is its
  // component's first run (runs are in voxel order).
  std::array<std::uint16_t, kBlockVoxels> parent;
  std::iota(parent.begin(), parent.begin() + nr, std::uint16_t{0});
  const auto find = [&](std::uint16_t x) {
    while (parent[x] != x)
      x = parent[x] = parent[parent[x]];
    return x;
  };
  const auto join = [&](int row, int other) { // runs of two neighbouring rows
    std::uint16_t i = rowStart[static_cast<std::size_t>(row)], j = rowStart[static_cast<std::size_t>(other)];
    const std::uint16_t ie = rowStart[static_cast<std::size_t>(row) + 1],
                        je = rowStart[static_cast<std::size_t>(other) + 1];
    while (i < ie && j < je) {
      const int zi = runs[i].start & 7, zj = runs[j].start & 7;
      if (zi < runs[j].end && zj < runs[i].end && lab[runs[i].start] == lab[runs[j].start]) {
        const auto x = find(i), y = find(j);
        if (x != y)
          parent[std::max(x, y)] = std::min(x, y);
      }
      if (runs[i].end < runs[j].end)
        ++i;
      else
        ++j;
    }
  };
  for (int row = 0; row < kBlockDim * kBlockDim; ++row) {
    if (row % kBlockDim)
      join(row, row - 1); // y - 1
    if (row >= kBlockDim)
      join(row, row - kBlockDim); // x - 1
  }
  std::fill_n(comp, kBlockVoxels, kNoComp);
  std::array<std::uint16_t, kBlockVoxels> runComp;
  std::uint16_t next = 0;
  for (std::uint16_t r = 0; r < nr; ++r) {
    const std::uint16_t root = find(r);
    runComp[r] = root == r ? next++ : runComp[root];
    std::fill(comp + runs[r].start, comp + (runs[r].start & ~7) + runs[r].end, runComp[r]);
  }
  return next;
}

/// Labels the blocks of `entries` (sorted), in parallel over blocks.
std::vector<LocalBlock> labelBlocks(const std::vector<Entry>& entries, const std::vector<FeatureBlocksPtr>& fb) {
  std::vector<std::size_t> starts;
  for (std::size_t i = 0; i < entries.size(); ++i)
    if (i == 0 || entries[i].key != entries[i - 1].key)
      starts.push_back(i);
  starts.push_back(entries.size());
  std::vector<LocalBlock> out(starts.size() - 1);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, out.size(), 64), [&](const auto& r) {
    for (std::size_t b = r.begin(); b != r.end(); ++b)
      out[b] = labelBlock(&entries[starts[b]], starts[b + 1] - starts[b], fb);
  });
  return out;
}

/// A block labelled locally on its way into LabelBlocks: its own lists,
/// interned as `ids`.
struct PendingBlock {
  BlockKey key = 0;
  std::vector<int> ids;              ///< local list i + 1 -> interned list id
  std::shared_ptr<MixedBlock> local; ///< local labels (see LocalBlock::voxels); null: ids[0] everywhere
};

/// Interns the local blocks' lists in `lists`.
void internBlocks(std::vector<LocalBlock>& blocks, std::vector<std::vector<int>>& lists,
                  std::map<std::vector<int>, int>& intern, std::vector<PendingBlock>& out) {
  for (auto& b : blocks) {
    PendingBlock p;
    p.key = b.key;
    for (auto& l : b.lists) {
      auto [pos, added] = intern.emplace(l, static_cast<int>(lists.size()));
      if (added)
        lists.push_back(std::move(l));
      p.ids.push_back(pos->second);
    }
    p.local = std::move(b.voxels);
    out.push_back(std::move(p));
  }
}

/// What storeLabels keeps of an update's previous model: its blocks
/// outside the re-labelled region (sorted), their mixed voxels moved out
/// of `steal` when that is the old model and nothing else holds it.
struct KeptBlocks {
  const CellularModel::Impl* old = nullptr;
  const std::vector<BlockKey>* region = nullptr;
  CellularModel::Impl* steal = nullptr;
};

/// Per stored block, the new mixed blocks (whose components the Finisher
/// computes), null for the rest; and how the old list ids were renumbered.
struct StoredLabels {
  std::vector<MixedBlock*> fresh;
  std::vector<int> remap; ///< old list id -> new
  bool identity = true;   ///< no id used moved
  /// Per stored block: its index in the old model when kept from it
  /// (outside the re-labelled region), else SIZE_MAX.
  std::vector<std::size_t> kept;
};

/// The labelled blocks (sorted by key) and the kept ones -> LabelBlocks
/// with owner-list ids in canonical order (lexicographic by content, the
/// empty list first, unused lists dropped), so ids do not depend on how the
/// labels were reached: a full build and an incremental update agree
/// exactly. The kept blocks are walked in place (a pending entry per kept
/// block was a tenth of an edit on a 100-rod model).
StoredLabels storeLabels(CellularModel::Impl& impl, std::vector<PendingBlock>& blocks, const KeptBlocks& from = {}) {
  const CellularModel::Impl* old = from.old;
  const std::size_t nOld = old ? old->labels.keys.size() : 0;
  // The old blocks kept (outside the region), by a walk of both sorted lists.
  std::vector<std::size_t> keptOld;
  keptOld.reserve(nOld);
  for (std::size_t b = 0, r = 0; b < nOld; ++b) {
    const BlockKey k = old->labels.keys[b];
    while (r < from.region->size() && (*from.region)[r] < k)
      ++r;
    if (r == from.region->size() || (*from.region)[r] != k)
      keptOld.push_back(b);
  }
  std::vector<char> used(impl.lists.size(), 0);
  used[0] = 1;
  for (const auto& b : blocks)
    for (int l : b.ids)
      used[static_cast<std::size_t>(l)] = 1;
  // A kept block's components' labels are every list id it uses (no scan of its voxels).
  for (const std::size_t b : keptOld) {
    const std::uint32_t end = b + 1 < nOld ? old->compBase[b + 1] : static_cast<std::uint32_t>(old->compStats.size());
    for (std::uint32_t k = old->compBase[b]; k < end; ++k)
      used[static_cast<std::size_t>(old->compStats[k].label)] = 1;
  }
  std::vector<int> order(impl.lists.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return impl.lists[static_cast<std::size_t>(a)] < impl.lists[static_cast<std::size_t>(b)];
  });
  std::vector<int> remap(impl.lists.size(), 0);
  std::vector<std::vector<int>> lists;
  for (int o : order)
    if (used[static_cast<std::size_t>(o)]) {
      remap[static_cast<std::size_t>(o)] = static_cast<int>(lists.size());
      lists.push_back(impl.lists[static_cast<std::size_t>(o)]);
    }
  impl.lists = std::move(lists);
  // An update that adds no list before an existing one and drops none keeps
  // every id: kept blocks are then shared or moved, not remapped voxel by voxel.
  bool identity = true;
  for (std::size_t l = 0; l < remap.size() && identity; ++l)
    identity = !used[l] || remap[l] == static_cast<int>(l);
  // Per labelled block: uniform list (remapped), -1 for mixed, or -2 for unowned (dropped).
  std::vector<std::int32_t> uni(blocks.size());
  tbb::parallel_for(std::size_t{0}, blocks.size(), [&](std::size_t i) {
    const PendingBlock& b = blocks[i];
    if (!b.local) {
      uni[i] = remap[static_cast<std::size_t>(b.ids[0])];
    } else {
      const auto& lab = b.local->labels;
      const auto l0 = lab[0];
      const bool same = std::all_of(lab.begin(), lab.end(), [&](std::int32_t l) { return l == l0; });
      uni[i] = same ? (l0 == 0 ? -2 : remap[static_cast<std::size_t>(b.ids[l0 - 1u])]) : -1;
    }
  });
  LabelBlocks& lb = impl.labels;
  lb = {};
  const std::size_t most = blocks.size() + keptOld.size();
  lb.keys.reserve(most);
  lb.uniform.reserve(most);
  lb.mixed.reserve(most);
  std::vector<std::size_t> kept;
  kept.reserve(most);
  std::vector<MixedBlock*> fresh;
  fresh.reserve(most);
  // Mixed blocks to finish in parallel: a labelled one (pending index) or a
  // kept one to copy with its ids remapped (old index), and where it goes.
  struct Unfinished {
    std::size_t from, at;
    bool labelled;
  };
  std::vector<Unfinished> unfinished;
  const auto addLabelled = [&](std::size_t i) {
    if (uni[i] == -2)
      return;
    if (uni[i] < 0)
      unfinished.push_back({i, lb.keys.size(), true});
    lb.keys.push_back(blocks[i].key);
    lb.uniform.push_back(uni[i]);
    lb.mixed.emplace_back();
    kept.push_back(SIZE_MAX);
    fresh.push_back(nullptr);
  };
  std::size_t l = 0;
  for (const std::size_t b : keptOld) {
    const BlockKey k = old->labels.keys[b];
    while (l < blocks.size() && blocks[l].key < k)
      addLabelled(l++);
    const std::int32_t u = old->labels.uniform[b];
    if (u < 0 && !identity)
      unfinished.push_back({b, lb.keys.size(), false});
    lb.keys.push_back(k);
    lb.uniform.push_back(u >= 0 ? remap[static_cast<std::size_t>(u)] : -1);
    // Labels unchanged and ids too: the block as it is. (Not by `?:`: with
    // a const operand its result is a const copy, so nothing would move.)
    if (u < 0 && identity && from.steal)
      lb.mixed.push_back(std::move(from.steal->labels.mixed[b]));
    else if (u < 0 && identity)
      lb.mixed.push_back(old->labels.mixed[b]);
    else
      lb.mixed.emplace_back();
    kept.push_back(b);
    fresh.push_back(nullptr);
  }
  while (l < blocks.size())
    addLabelled(l++);
  // A new mixed block's local labels become list ids in place (its
  // components are left to the Finisher); a kept one is copied with its ids
  // remapped (its components stay).
  tbb::parallel_for(std::size_t{0}, unfinished.size(), [&](std::size_t d) {
    const Unfinished& t = unfinished[d];
    if (t.labelled) {
      PendingBlock& b = blocks[t.from];
      for (auto& lab : b.local->labels)
        lab = lab ? remap[static_cast<std::size_t>(b.ids[static_cast<std::size_t>(lab) - 1])] : 0;
      fresh[t.at] = b.local.get();
      lb.mixed[t.at] = b.local;
      return;
    }
    const MixedBlock& was = *old->labels.mixed[t.from];
    auto m = std::make_shared_for_overwrite<MixedBlock>(); // every voxel is written below
    for (std::size_t k = 0; k < kBlockVoxels; ++k)
      m->labels[k] = remap[static_cast<std::size_t>(was.labels[k])];
    m->comp = was.comp;
    lb.mixed[t.at] = std::move(m);
  });
  return {std::move(fresh), std::move(remap), identity, std::move(kept)};
}

/// Cells, adjacency and cell faces from the labels.
class Finisher {
public:
  /// `stored` (from storeLabels): the mixed blocks whose components are to
  /// be found, and how list ids moved. `old` and `region` (sorted): an
  /// update's previous model and the blocks it re-labelled; blocks outside
  /// keep their components, edges and interface records.
  Finisher(CellularModel::Impl& impl, StoredLabels stored, const CellularModel::Impl* old = nullptr,
           const std::vector<BlockKey>* region = nullptr)
      : impl_(impl), lb_(impl.labels), fresh_(std::move(stored.fresh)), remap_(std::move(stored.remap)),
        identity_(stored.identity), old_(old), region_(region), kept_(std::move(stored.kept)) {}

  void run() {
    const std::size_t n = lb_.keys.size();
    // Neighbour blocks along -x, +x, -y, +y, -z, +z: keys + step are as
    // sorted as the keys, so one merge walk per direction finds them all
    // (n binary searches per direction cost more than the rest of an update).
    nbr_.assign(n, {});
    tbb::parallel_for(0, 6, [&](int d) {
      const BlockKey step = kKeyStep[d / 2];
      const bool up = d % 2 == 1;
      std::size_t j = 0;
      for (std::size_t b = 0; b < n; ++b) {
        if (!up && lb_.keys[b] < step) { // no block below the key range
          nbr_[b][static_cast<std::size_t>(d)] = n;
          continue;
        }
        const BlockKey want = up ? lb_.keys[b] + step : lb_.keys[b] - step;
        while (j < n && lb_.keys[j] < want)
          ++j;
        nbr_[b][static_cast<std::size_t>(d)] = j < n && lb_.keys[j] == want ? j : n;
      }
    });
    components();
    cellsFromComponents();
    interfaces();
  }

private:
  int labelAt(std::size_t b, int off) const {
    return lb_.uniform[b] >= 0 ? lb_.uniform[b] : lb_.mixed[b]->labels[static_cast<std::size_t>(off)];
  }
  /// Component of a voxel (global index), or -1 for an unowned voxel.
  std::int64_t compAt(std::size_t b, int off) const {
    if (lb_.uniform[b] >= 0)
      return impl_.compBase[b];
    const std::uint16_t c = lb_.mixed[b]->comp[static_cast<std::size_t>(off)];
    return c == kNoComp ? -1 : static_cast<std::int64_t>(impl_.compBase[b] + c);
  }
  int cellAt(std::size_t b, int off) const {
    const std::int64_t c = compAt(b, off);
    return c < 0 ? -1 : impl_.cellOfComp[static_cast<std::size_t>(c)];
  }

  /// Components inside each block (in parallel), then joined across block
  /// faces (edges found in parallel, united serially; roots are minima, so
  /// the result does not depend on the order).
  void components() {
    const std::size_t n = lb_.keys.size();
    // Per block: where it was in the old model when its labels are unchanged
    // (outside the re-labelled region), so its components' statistics and
    // its edges to unchanged neighbours are kept rather than recomputed.
    // (kept_ comes from storeLabels, which knows each block's origin.)
    std::vector<std::uint32_t> count(n, 1);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256), [&](const auto& r) {
      for (std::size_t b = r.begin(); b != r.end(); ++b) {
        if (lb_.uniform[b] >= 0)
          continue;
        if (fresh_[b]) {
          count[b] = blockComponents(fresh_[b]->labels.data(), fresh_[b]->comp.data());
          continue;
        }
        // Kept from the old model (shared, or copied with its ids
        // remapped): labels unchanged up to renumbering, so are its components.
        const LabelBlocks& ol = old_->labels;
        const std::size_t ob = kept_[b];
        const std::uint32_t end =
            ob + 1 < ol.keys.size() ? old_->compBase[ob + 1] : static_cast<std::uint32_t>(old_->cellOfComp.size());
        count[b] = end - old_->compBase[ob];
      }
    });
    impl_.compBase.assign(n, 0);
    std::uint32_t total = 0;
    for (std::size_t b = 0; b < n; ++b) {
      impl_.compBase[b] = total;
      total += count[b];
    }
    comps_ = total;
    const std::size_t none = kNone;
    const std::vector<std::size_t>& kept = kept_;
    // Component statistics: voxels, first voxel, local bounds.
    impl_.compStats.assign(total, {});
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256), [&](const auto& r) {
      for (std::size_t b = r.begin(); b != r.end(); ++b) {
        CompStat* st = &impl_.compStats[impl_.compBase[b]];
        if (kept[b] != none && kept[b] < old_->labels.keys.size()) {
          std::copy_n(&old_->compStats[old_->compBase[kept[b]]], count[b], st);
          if (!identity_)
            for (std::uint32_t k = 0; k < count[b]; ++k)
              st[k].label = remap_[static_cast<std::size_t>(st[k].label)];
          continue;
        }
        if (lb_.uniform[b] >= 0) {
          *st = {static_cast<std::uint32_t>(kBlockVoxels), lb_.uniform[b], {0, 0, 0}, {7, 7, 7}};
          continue;
        }
        const std::int32_t* labels = lb_.mixed[b]->labels.data();
        // By runs of one component along z (a row of 8 voxels is contiguous).
        const std::uint16_t* comp = lb_.mixed[b]->comp.data();
        for (int row = 0; row < kBlockDim * kBlockDim; ++row) {
          const std::uint16_t* c = comp + row * kBlockDim;
          const auto x = static_cast<std::uint8_t>(row >> 3), y = static_cast<std::uint8_t>(row & 7);
          const bool one = oneValue(c); // most rows
          for (int z = 0; z < kBlockDim;) {
            int e = one ? kBlockDim : z + 1;
            while (e < kBlockDim && c[e] == c[z])
              ++e;
            if (c[z] != kNoComp) {
              CompStat& cs = st[c[z]];
              const std::array<std::uint8_t, 3> lo{x, y, static_cast<std::uint8_t>(z)},
                  hi{x, y, static_cast<std::uint8_t>(e - 1)};
              if (cs.voxels == 0) {
                cs.label = labels[row * kBlockDim + z];
                cs.lo = lo;
                cs.hi = hi;
              }
              cs.voxels += static_cast<std::uint32_t>(e - z);
              for (std::size_t a = 0; a < 3; ++a) {
                cs.lo[a] = std::min(cs.lo[a], lo[a]);
                cs.hi[a] = std::max(cs.hi[a], hi[a]);
              }
            }
            z = e;
          }
        }
      }
    });
    // Edges across the +x/+y/+z block faces in local component terms, kept
    // where neither block changed; stored flat (one array and per-block
    // starts: per-block vectors were 10^5 allocations per update). A block
    // has at most 3 · 64 edges, gathered on the stack; chunks of blocks
    // (fixed, so the order does not depend on the threads) are gathered in
    // parallel and then concatenated.
    const auto blockEdges = [&](std::size_t b, LocalEdge* out) {
      std::size_t m = 0;
      const bool keptHere = kept[b] != none && kept[b] < old_->labels.keys.size();
      for (int a = 0; a < 3; ++a) {
        const std::size_t nb = nbr_[b][static_cast<std::size_t>(2 * a + 1)];
        if (nb == n)
          continue;
        if (keptHere && kept[nb] != none && kept[nb] < old_->labels.keys.size()) {
          const std::size_t ob = kept[b];
          for (std::size_t k = old_->edgeStart[ob]; k < old_->edgeStart[ob + 1]; ++k)
            if (old_->edges[k].axis == a)
              out[m++] = old_->edges[k];
          continue;
        }
        const std::size_t first = m;
        const auto ax = static_cast<std::uint8_t>(a);
        if (lb_.uniform[b] >= 0 && lb_.uniform[nb] >= 0) {
          if (lb_.uniform[b] != 0 && lb_.uniform[b] == lb_.uniform[nb])
            out[m++] = {0, 0, ax};
          continue;
        }
        // The face voxels: local[a] = 7 here, 0 in the neighbour.
        for (int u = 0; u < 64; ++u) {
          const int p = kFaceOffsets[static_cast<std::size_t>(a)][1][static_cast<std::size_t>(u)],
                    q = kFaceOffsets[static_cast<std::size_t>(a)][0][static_cast<std::size_t>(u)];
          const int lp = labelAt(b, p);
          if (!lp || lp != labelAt(nb, q))
            continue;
          const LocalEdge e{localComp(b, p), localComp(nb, q), ax};
          if (m == first || !(out[m - 1] == e))
            out[m++] = e;
        }
        std::sort(out + first, out + m);
        m = static_cast<std::size_t>(std::unique(out + first, out + m) - out);
      }
      return m;
    };
    impl_.edgeStart.assign(n + 1, 0);
    constexpr std::size_t kChunk = 256;
    std::vector<std::vector<LocalEdge>> chunkEdges((n + kChunk - 1) / kChunk);
    tbb::parallel_for(std::size_t{0}, chunkEdges.size(), [&](std::size_t c) {
      std::array<LocalEdge, 3 * 64> buf;
      auto& ce = chunkEdges[c];
      for (std::size_t b = c * kChunk; b < std::min(n, (c + 1) * kChunk); ++b) {
        const std::size_t m = blockEdges(b, buf.data());
        impl_.edgeStart[b + 1] = static_cast<std::uint32_t>(m);
        ce.insert(ce.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(m));
      }
    });
    for (std::size_t b = 0; b < n; ++b)
      impl_.edgeStart[b + 1] += impl_.edgeStart[b];
    impl_.edges.resize(impl_.edgeStart[n]);
    tbb::parallel_for(std::size_t{0}, chunkEdges.size(), [&](std::size_t c) {
      std::copy(chunkEdges[c].begin(), chunkEdges[c].end(), impl_.edges.begin() + impl_.edgeStart[c * kChunk]);
    });
    uf_.emplace(total);
    for (std::size_t b = 0; b < n; ++b)
      for (std::size_t k = impl_.edgeStart[b]; k < impl_.edgeStart[b + 1]; ++k) {
        const LocalEdge& le = impl_.edges[k];
        const std::size_t nb = nbr_[b][static_cast<std::size_t>(2 * le.axis + 1)];
        uf_->unite(impl_.compBase[b] + le.a, impl_.compBase[nb] + le.b);
      }
  }

  std::uint16_t localComp(std::size_t b, int off) const {
    return lb_.uniform[b] >= 0 ? std::uint16_t{0} : lb_.mixed[b]->comp[static_cast<std::size_t>(off)];
  }

  /// Cell ids in order of each cell's first voxel (block key order, then
  /// offset): its root component is its first component.
  void cellsFromComponents() {
    auto& cells = impl_.cells;
    cells.clear();
    impl_.cellOfComp.assign(comps_, -1);
    for (std::uint32_t c = 0; c < comps_; ++c) {
      const std::uint32_t root = uf_->find(c);
      impl_.cellOfComp[c] = root == c ? static_cast<int>(cells.size()) : impl_.cellOfComp[root];
      if (root == c) {
        Cell cell;
        cell.id = static_cast<int>(cells.size());
        cells.push_back(cell);
      }
    }
    // Per-cell label, voxel count and index bounds, block by block.
    std::vector<Coord> lo(cells.size(), Coord::max()), hi(cells.size(), Coord::min());
    std::vector<int> label(cells.size(), 0);
    // From the components' statistics (a cell's voxels are its components').
    const std::size_t n = lb_.keys.size();
    for (std::size_t b = 0; b < n; ++b) {
      const Coord o = blockOrigin(lb_.keys[b]);
      const std::uint32_t end = b + 1 < n ? impl_.compBase[b + 1] : comps_;
      for (std::uint32_t k = impl_.compBase[b]; k < end; ++k) {
        const CompStat& st = impl_.compStats[k];
        if (st.voxels == 0)
          continue;
        const auto c = static_cast<std::size_t>(impl_.cellOfComp[k]);
        cells[c].voxels += st.voxels;
        label[c] = st.label;
        lo[c].minComponent(o.offsetBy(st.lo[0], st.lo[1], st.lo[2]));
        hi[c].maxComponent(o.offsetBy(st.hi[0], st.hi[1], st.hi[2]));
      }
    }
    const double h = impl_.h, h3 = h * h * h;
    for (std::size_t c = 0; c < cells.size(); ++c) {
      Cell& cell = cells[c];
      cell.owners = impl_.lists[static_cast<std::size_t>(label[c])];
      cell.material = impl_.additive[static_cast<std::size_t>(cell.owners.back())];
      cell.volume = static_cast<double>(cell.voxels) * h3;
      // Voxel i spans [i·h, (i+1)·h] on the shared transform.
      cell.bounds.extend(Vec3(lo[c].x() * h, lo[c].y() * h, lo[c].z() * h));
      cell.bounds.extend(Vec3((hi[c].x() + 1) * h, (hi[c].y() + 1) * h, (hi[c].z() + 1) * h));
    }
  }

  /// One block's interfaces in component terms (FaceRecord): every voxel
  /// face once — inside the block, across its +x/+y/+z faces, and across
  /// the -x/-y/-z faces that have no block beyond. Feature faces are read
  /// from the face grids of the features whose membership changes there.
  /// Appended to `out` and `faces` (faceStart relative to faces' size);
  /// `parts` (kInside, facePart(d)): which of them.
  void blockRecords(std::size_t b, std::vector<FaceRecord>& out, std::vector<std::pair<int, int>>& faces,
                    unsigned parts) const {
    const std::size_t n = lb_.keys.size();
    struct Rec {
      std::uint16_t a, b;
      std::uint8_t dir;
      std::uint32_t count;
      std::vector<std::pair<int, int>> faces;
    };
    std::vector<Rec> recs;
    // Label pair -> the features whose membership changes across it. A block
    // has a handful of records and label pairs, met in runs: a linear search
    // from the last hit beats a map (this loop visits every voxel face).
    struct Diff {
      int a, b;
      std::vector<int> features;
    };
    std::vector<Diff> diffs;
    std::size_t lastRec = 0, lastDiff = 0;
    const Coord o = blockOrigin(lb_.keys[b]);
    const auto localComp = [&](std::size_t blk, int off) -> std::uint16_t {
      if (lb_.uniform[blk] >= 0)
        return 0;
      return lb_.mixed[blk]->comp[static_cast<std::size_t>(off)];
    };
    // A voxel face between (b, p) and (nb, q) (nb: a neighbour direction,
    // kSelf, or kUnowned), at index coordinates pc and qc.
    // Their labels lp != lq (the callers' test: equally labelled face
    // neighbours are one component, so one cell, and no interface).
    const auto add = [&](int p, int lp, std::uint8_t dir, std::size_t nb, int q, int lq, const Coord& pc,
                         const Coord& qc, int axis) {
      const std::uint16_t cp = localComp(b, p);
      const std::uint16_t cq = dir >= kUnowned ? kNoComp : localComp(nb, q);
      lastRec = findFrom(
          recs, lastRec, [&](const Rec& x) { return x.a == cp && x.dir == dir && x.b == cq; },
          [&] {
            return Rec{cp, cq, dir, 0, {}};
          });
      Rec& r = recs[lastRec];
      ++r.count;
      lastDiff = findFrom(
          diffs, lastDiff, [&](const Diff& x) { return x.a == lp && x.b == lq; },
          [&] {
            Diff d{lp, lq, {}};
            const auto& A = impl_.lists[static_cast<std::size_t>(lp)];
            const auto& B = impl_.lists[static_cast<std::size_t>(lq)];
            std::set_symmetric_difference(A.begin(), A.end(), B.begin(), B.end(), std::back_inserter(d.features));
            return d;
          });
      const Diff* dit = &diffs[lastDiff];
      // The lower of the two voxels along the axis: the face crossed between their centres.
      const Coord& low = pc[axis] < qc[axis] ? pc : qc;
      const int lowIjk[3] = {low.x(), low.y(), low.z()};
      for (int feat : dit->features) {
        const auto fi = static_cast<std::size_t>(feat);
        if (fi >= impl_.occupancy.size() || !impl_.occupancy[fi])
          continue;
        const int id = implicit::faceBetween(*impl_.occupancy[fi], lowIjk, axis);
        // A record meets a few faces, over and over: keep each once.
        if (id >= 0 && std::find(r.faces.begin(), r.faces.end(), std::make_pair(feat, id)) == r.faces.end())
          r.faces.emplace_back(feat, id);
      }
    };
    const bool uniform = lb_.uniform[b] >= 0;
    // A block's labels as a pointer, or its one label (no branch per voxel).
    const auto labelsOf = [&](std::size_t blk) -> const std::int32_t* {
      return lb_.uniform[blk] >= 0 ? nullptr : lb_.mixed[blk]->labels.data();
    };
    const std::int32_t* here = labelsOf(b);
    const std::int32_t hereUniform = lb_.uniform[b];
    const auto labelHere = [&](int off) { return here ? here[off] : hereUniform; };
    for (int a = 0; a < 3; ++a) {
      Coord step(0, 0, 0);
      step[a] = 1;
      if (!uniform && (parts & kInside)) {
        // Inside the block: rows of 8 voxels along z are contiguous, so
        // whole rows equal to the next one along x or y (or rows of one
        // component along z) are passed over without a look at a voxel.
        const std::uint16_t* comp = lb_.mixed[b]->comp.data();
        const int d = kOffStep[a];
        for (int row = 0; row < kBlockDim * kBlockDim; ++row) {
          const std::uint16_t* c = comp + row * kBlockDim;
          if (a == 2 ? oneValue(c)
                     : local(row * kBlockDim, a) == kBlockDim - 1 || std::memcmp(c, c + d, kBlockDim * sizeof *c) == 0)
            continue;
          for (int z = 0; z < (a == 2 ? kBlockDim - 1 : kBlockDim); ++z) {
            const int p = row * kBlockDim + z;
            if (comp[p] != comp[p + d]) {
              const Coord pc = o.offsetBy(local(p, 0), local(p, 1), local(p, 2));
              add(p, here[p], kSelf, b, p + d, here[p + d], pc, pc + step, a); // other components: other labels
            }
          }
        }
      }
      const std::size_t up = nbr_[b][static_cast<std::size_t>(2 * a + 1)];
      const std::size_t down = nbr_[b][static_cast<std::size_t>(2 * a)];
      if (uniform && up != n && lb_.uniform[up] >= 0 && down != n && cellAt(b, 0) == cellAt(up, 0))
        continue; // two uniform blocks of one cell: no interface here
      const bool upPart = parts & facePart(2 * a + 1), downPart = (parts & facePart(2 * a)) && down == n;
      if (!upPart && !downPart)
        continue;
      const std::int32_t* there = up != n ? labelsOf(up) : nullptr;
      const std::int32_t thereUniform = up != n ? lb_.uniform[up] : 0;
      for (int u = 0; u < 64; ++u) {
        const int p = kFaceOffsets[static_cast<std::size_t>(a)][1][static_cast<std::size_t>(u)],
                  q = kFaceOffsets[static_cast<std::size_t>(a)][0][static_cast<std::size_t>(u)];
        const int lp = labelHere(p);
        if (upPart && up != n) {
          if (const int lq = there ? there[q] : thereUniform; lp != lq) {
            const Coord pc = o.offsetBy(local(p, 0), local(p, 1), local(p, 2));
            add(p, lp, static_cast<std::uint8_t>(2 * a + 1), up, q, lq, pc, pc + step, a);
          }
        } else if (upPart && lp) {
          const Coord pc = o.offsetBy(local(p, 0), local(p, 1), local(p, 2));
          add(p, lp, static_cast<std::uint8_t>(kUnowned + 2 * a + 1), n, 0, 0, pc, pc + step, a);
        }
        if (const int lq = labelHere(q); downPart && lq) {
          const Coord qc = o.offsetBy(local(q, 0), local(q, 1), local(q, 2));
          add(q, lq, static_cast<std::uint8_t>(kUnowned + 2 * a), n, 0, 0, qc, qc - step, a);
        }
      }
    }
    for (auto& r : recs) {
      std::sort(r.faces.begin(), r.faces.end()); // each kept once (see add)
      out.push_back({r.a, r.b, r.dir, r.count, static_cast<std::uint32_t>(faces.size()),
                     static_cast<std::uint32_t>(r.faces.size())});
      faces.insert(faces.end(), r.faces.begin(), r.faces.end());
    }
  }

  /// Interfaces: per-block records (in parallel; an update reuses those of
  /// blocks whose own and neighbouring labels it did not touch), then
  /// gathered by cell pair.
  void interfaces() {
    const std::size_t n = lb_.keys.size();
    // Per fixed chunk of blocks (so the layout does not depend on the
    // threads): the kept blocks' ranges copied, the others' records made,
    // then the chunks concatenated.
    constexpr std::size_t kChunk = 256;
    const std::size_t chunks = (n + kChunk - 1) / kChunk;
    std::vector<std::vector<FaceRecord>> chunkRecs(chunks);
    std::vector<std::vector<std::pair<int, int>>> chunkFaces(chunks);
    impl_.recordStart.assign(n + 1, 0);
    tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
      auto& recs = chunkRecs[c];
      auto& faces = chunkFaces[c];
      if (old_ && !old_->labels.keys.empty()) { // sized as the old model's blocks were, on average
        const double per = static_cast<double>(kChunk) / static_cast<double>(old_->labels.keys.size()) * 1.25;
        recs.reserve(static_cast<std::size_t>(per * static_cast<double>(old_->records.size())) + 16);
        faces.reserve(static_cast<std::size_t>(per * static_cast<double>(old_->recordFaces.size())) + 16);
      }
      for (std::size_t b = c * kChunk; b < std::min(n, (c + 1) * kChunk); ++b) {
        const std::size_t before = recs.size();
        const unsigned stale = old_ ? staleParts(b) : kAllParts;
        if (stale != kAllParts) { // kept_[b] is set
          const std::size_t ob = kept_[b];
          for (std::uint32_t k = old_->recordStart[ob]; k < old_->recordStart[ob + 1]; ++k) {
            FaceRecord r = old_->records[k];
            if (partOf(r) & stale)
              continue;
            const auto* f = &old_->recordFaces[r.faceStart];
            r.faceStart = static_cast<std::uint32_t>(faces.size());
            faces.insert(faces.end(), f, f + r.faceCount);
            recs.push_back(r);
          }
        }
        if (stale)
          blockRecords(b, recs, faces, stale);
        impl_.recordStart[b + 1] = static_cast<std::uint32_t>(recs.size() - before);
      }
    });
    for (std::size_t b = 0; b < n; ++b)
      impl_.recordStart[b + 1] += impl_.recordStart[b];
    std::vector<std::size_t> faceBase(chunks + 1, 0);
    for (std::size_t c = 0; c < chunks; ++c)
      faceBase[c + 1] = faceBase[c] + chunkFaces[c].size();
    impl_.records.resize(impl_.recordStart[n]);
    impl_.recordFaces.resize(faceBase[chunks]);
    tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
      FaceRecord* out = impl_.records.data() + impl_.recordStart[c * kChunk];
      for (FaceRecord r : chunkRecs[c]) {
        r.faceStart += static_cast<std::uint32_t>(faceBase[c]);
        *out++ = r;
      }
      std::copy(chunkFaces[c].begin(), chunkFaces[c].end(), impl_.recordFaces.begin() + faceBase[c]);
    });
    // Gathered by cell pair: a hash index with a last-hit cache (a block's
    // records mostly share a pair) and each feature face kept once — the
    // model-wide pass an update cannot skip, where a std::map lookup and a
    // growing face list per record cost 5 ms on a 100-rod model. In fixed
    // chunks of blocks side by side, then merged by pair (counts summed,
    // faces united and sorted: the result does not depend on the chunks).
    struct Acc {
      std::pair<int, int> key;
      std::size_t count = 0;
      std::vector<std::pair<int, int>> faces;
    };
    const auto packPair = [](int a, int b) {
      return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) | static_cast<std::uint32_t>(b);
    };
    constexpr std::size_t kGatherChunk = 2048;
    std::vector<std::vector<Acc>> chunkAcc((n + kGatherChunk - 1) / kGatherChunk);
    tbb::parallel_for(std::size_t{0}, chunkAcc.size(), [&](std::size_t c) {
      std::vector<Acc>& acc = chunkAcc[c];
      std::unordered_map<std::uint64_t, std::size_t> where;
      std::uint64_t lastKey = ~std::uint64_t{0};
      std::size_t last = 0;
      for (std::size_t b = c * kGatherChunk; b < std::min(n, (c + 1) * kGatherChunk); ++b) {
        for (std::uint32_t k = impl_.recordStart[b]; k < impl_.recordStart[b + 1]; ++k) {
          const FaceRecord& r = impl_.records[k];
          const auto cellOf = [&](std::size_t blk, std::uint16_t cp) {
            return cp == kNoComp ? -1 : impl_.cellOfComp[impl_.compBase[blk] + cp];
          };
          const int ca = cellOf(b, r.a);
          const int cb = r.dir >= kUnowned ? -1 : cellOf(r.dir == kSelf ? b : nbr_[b][r.dir], r.b);
          if (ca == cb)
            continue;
          const bool swap = ca < 0 || (cb >= 0 && cb < ca);
          const int lo = swap ? cb : ca, hi = swap ? ca : cb;
          const std::uint64_t key = packPair(lo, hi);
          if (key != lastKey) {
            const auto [it, added] = where.try_emplace(key, acc.size());
            if (added)
              acc.push_back({{lo, hi}, 0, {}});
            last = it->second;
            lastKey = key;
          }
          Acc& fa = acc[last];
          fa.count += r.count;
          for (std::uint32_t i = r.faceStart; i < r.faceStart + r.faceCount; ++i)
            if (const auto& f = impl_.recordFaces[i]; std::find(fa.faces.begin(), fa.faces.end(), f) == fa.faces.end())
              fa.faces.push_back(f);
        }
      }
    });
    // The chunks' pairs together, by pair, each pair once.
    std::vector<Acc> all;
    for (auto& ca : chunkAcc)
      std::move(ca.begin(), ca.end(), std::back_inserter(all));
    std::sort(all.begin(), all.end(), [](const Acc& x, const Acc& y) { return x.key < y.key; });
    std::vector<Acc> acc;
    for (Acc& next : all) {
      if (!acc.empty() && acc.back().key == next.key) {
        acc.back().count += next.count;
        acc.back().faces.insert(acc.back().faces.end(), next.faces.begin(), next.faces.end());
      } else {
        acc.push_back(std::move(next));
      }
    }
    for (Acc& fa : acc) {
      std::sort(fa.faces.begin(), fa.faces.end());
      fa.faces.erase(std::unique(fa.faces.begin(), fa.faces.end()), fa.faces.end());
    }
    auto& cells = impl_.cells;
    impl_.cellFaces.clear();
    const double h2 = impl_.h * impl_.h;
    for (auto& fa : acc) {
      const auto& key = fa.key;
      CellFace cf;
      cf.cellA = key.first;
      cf.cellB = key.second;
      cf.voxelFaces = fa.count;
      cf.area = static_cast<double>(fa.count) * h2;
      cf.featureFaces = std::move(fa.faces);
      Cell& a = cells[static_cast<std::size_t>(cf.cellA)];
      const bool mb = cf.cellB >= 0 && cells[static_cast<std::size_t>(cf.cellB)].material;
      cf.onModelBoundary = a.material != mb;
      if (cf.cellB < 0) {
        a.touchesOutside = true;
      } else {
        a.neighbours.push_back(cf.cellB);
        cells[static_cast<std::size_t>(cf.cellB)].neighbours.push_back(cf.cellA);
      }
      impl_.cellFaces.push_back(std::move(cf));
    }
    for (auto& c : cells) {
      std::sort(c.neighbours.begin(), c.neighbours.end());
      c.neighbours.erase(std::unique(c.neighbours.begin(), c.neighbours.end()), c.neighbours.end());
    }
  }

  /// The parts of block b whose records an update makes anew (blockRecords'
  /// `parts`): all of a re-labelled block; of a kept one, the faces towards
  /// re-labelled blocks (from kept_; a missing neighbour is looked up in
  /// the region: it may have been removed), none when there is no such face.
  unsigned staleParts(std::size_t b) const {
    const std::size_t n = lb_.keys.size();
    if (kept_[b] == kNone)
      return kAllParts;
    unsigned parts = 0;
    for (int d = 0; d < 6; ++d) {
      const std::size_t nb = nbr_[b][static_cast<std::size_t>(d)];
      if (nb != n ? kept_[nb] == kNone
                  : std::binary_search(region_->begin(), region_->end(),
                                       d % 2 ? lb_.keys[b] + kKeyStep[d / 2] : lb_.keys[b] - kKeyStep[d / 2]))
        parts |= facePart(d);
    }
    return parts;
  }
  /// The part a record belongs to.
  static unsigned partOf(const FaceRecord& r) {
    return r.dir == kSelf ? kInside : facePart(r.dir >= kUnowned ? r.dir - kUnowned : r.dir);
  }

  CellularModel::Impl& impl_;
  const LabelBlocks& lb_;
  std::vector<MixedBlock*> fresh_;
  std::vector<int> remap_; ///< old list id -> new (kept components' labels)
  bool identity_ = true;
  const CellularModel::Impl* old_ = nullptr;
  const std::vector<BlockKey>* region_ = nullptr;
  std::vector<std::array<std::size_t, 6>> nbr_;
  std::uint32_t comps_ = 0;
  std::optional<UnionFind> uf_;
  static constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
  /// Per block: its index in the old model when outside the re-labelled region, else kNone.
  std::vector<std::size_t> kept_;
};

/// Each feature's interior blocks, in parallel across features.
std::vector<FeatureBlocksPtr> featureBlocks(const std::vector<FeatureInput>& features,
                                            const std::vector<std::size_t>& which) {
  std::vector<FeatureBlocksPtr> out(which.size());
  for (std::size_t i = 0; i < which.size(); ++i) {
    const auto& occ = features[which[i]].levelSet.impl().occupancy;
    if (!occ)
      throw InputError("feature '" + features[which[i]].id + "'", "has not been sampled");
    out[i] = FeatureBlocksPtr(occ, &occ->blocks); // shares the level set's scan
  }
  return out;
}

} // namespace

void checkVoxelSizes(const std::vector<FeatureInput>& features, double h) {
  for (const auto& f : features)
    if (f.levelSet.voxelSize() != h)
      throw InputError("feature '" + f.id + "'", "sampled at voxel size " + formatNumber(f.levelSet.voxelSize()) +
                                                     ", the model at " + formatNumber(h) +
                                                     ": all features must share one voxel size");
}

BlockKey blockKey(const Coord& o) {
  return implicit::blockKeyOf(o.x(), o.y(), o.z());
}

Coord blockOrigin(BlockKey k) {
  const auto axis = [&](int shift) {
    return static_cast<int>((static_cast<std::int64_t>((k >> shift) & kKeyMask) - kKeyBias) * kBlockDim);
  };
  return Coord(axis(2 * kKeyBits), axis(kKeyBits), axis(0));
}

openvdb::Int32Grid::Ptr labelGrid(const CellularModel::Impl& impl) {
  auto grid = Int32Grid::create(0);
  grid->setTransform(implicit::sharedTransform(impl.h));
  auto& tree = grid->tree();
  const LabelBlocks& lb = impl.labels;
  for (std::size_t b = 0; b < lb.keys.size(); ++b) {
    const Coord o = blockOrigin(lb.keys[b]);
    if (lb.uniform[b] >= 0) {
      tree.addTile(1, o, lb.uniform[b], true);
      continue;
    }
    auto* leaf = new openvdb::Int32Tree::LeafNodeType(o, 0, false);
    for (int off = 0; off < kBlockVoxels; ++off)
      if (const int l = lb.mixed[b]->labels[static_cast<std::size_t>(off)])
        leaf->setValueOn(static_cast<openvdb::Index>(off), l);
    tree.addLeaf(leaf);
  }
  tree.prune();
  grid->setName("cells");
  return grid;
}

namespace {
/// The box of the label blocks (lowest block origin, shape in voxels).
std::pair<Coord, std::array<int, 3>> labelBox(const LabelBlocks& lb) {
  if (lb.keys.empty())
    return {Coord(0), {0, 0, 0}};
  Coord lo = blockOrigin(lb.keys[0]), hi = lo;
  for (const BlockKey k : lb.keys) {
    const Coord o = blockOrigin(k);
    lo.minComponent(o);
    hi.maxComponent(o);
  }
  return {lo, {hi[0] - lo[0] + kBlockDim, hi[1] - lo[1] + kBlockDim, hi[2] - lo[2] + kBlockDim}};
}
} // namespace

std::array<int, 3> CellularModel::denseShape() const {
  return labelBox(impl_->labels).second;
}

implicit::DenseVoxels<std::int32_t> CellularModel::denseLabels() const {
  // Straight from the label blocks (no grid in between).
  const LabelBlocks& lb = impl_->labels;
  implicit::DenseVoxels<std::int32_t> out;
  if (lb.keys.empty())
    return out;
  const auto box = labelBox(lb);
  const Coord lo = box.first; // not a structured binding: clang 14 cannot capture one
  for (int a = 0; a < 3; ++a) {
    out.origin[static_cast<std::size_t>(a)] = lo[a];
    out.shape[static_cast<std::size_t>(a)] = box.second[static_cast<std::size_t>(a)];
  }
  const std::size_t nx = static_cast<std::size_t>(out.shape[0]), ny = static_cast<std::size_t>(out.shape[1]),
                    nz = static_cast<std::size_t>(out.shape[2]);
  out.values.assign(nx * ny * nz, 0);
  tbb::parallel_for(std::size_t{0}, lb.keys.size(), [&](std::size_t b) {
    const Coord o = blockOrigin(lb.keys[b]) - lo;
    for (int x = 0; x < kBlockDim; ++x)
      for (int y = 0; y < kBlockDim; ++y) {
        std::int32_t* row =
            &out.values[(static_cast<std::size_t>(o[0] + x) * ny + static_cast<std::size_t>(o[1] + y)) * nz +
                        static_cast<std::size_t>(o[2])];
        const int off = (x << 6) | (y << 3); // OpenVDB leaf order: z fastest
        for (int z = 0; z < kBlockDim; ++z)
          row[z] = lb.uniform[b] >= 0 ? lb.uniform[b] : lb.mixed[b]->labels[static_cast<std::size_t>(off | z)];
      }
  });
  return out;
}

CellularModel CellularModel::build(const std::vector<FeatureInput>& features) {
  if (features.empty())
    throw InputError("features", "a cellular model needs at least one feature");
  auto impl = std::make_shared<Impl>();
  impl->h = features[0].levelSet.voxelSize();
  checkVoxelSizes(features, impl->h);
  impl->featureCount = features.size();
  std::vector<std::size_t> all(features.size());
  std::iota(all.begin(), all.end(), std::size_t{0});
  impl->featureBlocks = featureBlocks(features, all);
  for (const auto& f : features) {
    impl->additive.push_back(f.additive);
    impl->occupancy.push_back(f.levelSet.impl().occupancy);
  }
  std::vector<Entry> entries;
  for (std::size_t f = 0; f < features.size(); ++f) {
    const FeatureBlocks& fb = *impl->featureBlocks[f];
    for (std::size_t i = 0; i < fb.keys.size(); ++i)
      entries.push_back({fb.keys[i], static_cast<std::int32_t>(f), fb.mask[i]});
  }
  tbb::parallel_sort(entries.begin(), entries.end());
  auto local = labelBlocks(entries, impl->featureBlocks);
  std::map<std::vector<int>, int> intern{{{}, 0}};
  std::vector<PendingBlock> blocks;
  internBlocks(local, impl->lists, intern, blocks);
  Finisher(*impl, storeLabels(*impl, blocks)).run();
  CellularModel m;
  m.impl_ = impl;
  return m;
}

namespace {
/// CellularModel::updated: `steal` is `old` itself when what the update
/// keeps may be moved out of it, else null (shared).
std::shared_ptr<CellularModel::Impl> updatedImpl(const CellularModel::Impl& old, CellularModel::Impl* steal,
                                                 const std::vector<FeatureInput>& features,
                                                 const std::vector<std::size_t>& changed) {
  using Impl = CellularModel::Impl;
  if (features.size() != old.featureCount && features.size() != old.featureCount + 1)
    throw InputError("features",
                     "an incremental update takes the same features or one more at the end; rebuild otherwise");
  for (std::size_t i : changed)
    if (i >= features.size())
      throw InputError("changed", "feature index " + std::to_string(i) + " is out of range");
  if (features.size() == old.featureCount + 1 &&
      std::find(changed.begin(), changed.end(), features.size() - 1) == changed.end())
    throw InputError("changed", "the feature added at the end must be listed as changed");
  auto impl = std::make_shared<Impl>();
  impl->h = old.h;
  checkVoxelSizes(features, impl->h);
  impl->featureCount = features.size();
  impl->lists = old.lists;
  for (const auto& f : features) {
    impl->additive.push_back(f.additive);
    impl->occupancy.push_back(f.levelSet.impl().occupancy);
  }
  // Re-sample the changed features' interiors; the others are kept.
  impl->featureBlocks = old.featureBlocks; // shared: only the changed ones are replaced
  impl->featureBlocks.resize(features.size(), std::make_shared<const FeatureBlocks>());
  std::vector<std::size_t> which(changed);
  std::sort(which.begin(), which.end());
  which.erase(std::unique(which.begin(), which.end()), which.end());
  auto fresh = featureBlocks(features, which);
  // The region to re-label: the blocks the changed features cover, before and after.
  std::vector<BlockKey> region;
  for (std::size_t i = 0; i < which.size(); ++i) {
    const std::size_t f = which[i];
    if (f < old.featureBlocks.size())
      region.insert(region.end(), old.featureBlocks[f]->keys.begin(), old.featureBlocks[f]->keys.end());
    region.insert(region.end(), fresh[i]->keys.begin(), fresh[i]->keys.end());
    impl->featureBlocks[f] = std::move(fresh[i]);
  }
  std::sort(region.begin(), region.end());
  region.erase(std::unique(region.begin(), region.end()), region.end());
  std::vector<Entry> entries;
  for (std::size_t f = 0; f < features.size(); ++f) {
    const FeatureBlocks& fb = *impl->featureBlocks[f];
    if (region.empty() || fb.keys.empty() || fb.keys.back() < region.front() || fb.keys.front() > region.back())
      continue;
    for (std::size_t i = 0; i < fb.keys.size(); ++i)
      if (std::binary_search(region.begin(), region.end(), fb.keys[i]))
        entries.push_back({fb.keys[i], static_cast<std::int32_t>(f), fb.mask[i]});
  }
  tbb::parallel_sort(entries.begin(), entries.end());
  auto local = labelBlocks(entries, impl->featureBlocks);
  std::map<std::vector<int>, int> intern;
  for (std::size_t k = 0; k < impl->lists.size(); ++k)
    intern.emplace(impl->lists[k], static_cast<int>(k));
  std::vector<PendingBlock> blocks;
  internBlocks(local, impl->lists, intern, blocks);
  // Blocks outside the region keep their labels.
  Finisher(*impl, storeLabels(*impl, blocks, {&old, &region, steal}), &old, &region).run();
  return impl;
}
} // namespace

CellularModel CellularModel::updated(const std::vector<FeatureInput>& features,
                                     const std::vector<std::size_t>& changed) const& {
  CellularModel m;
  m.impl_ = updatedImpl(*impl_, nullptr, features, changed);
  return m;
}

CellularModel CellularModel::updated(const std::vector<FeatureInput>& features,
                                     const std::vector<std::size_t>& changed) && {
  // Made non-const by make_shared<Impl> (build, updatedImpl) and held by
  // this model alone: its parts may be moved out.
  Impl* own = impl_.use_count() == 1 ? const_cast<Impl*>(impl_.get()) : nullptr;
  CellularModel m;
  m.impl_ = updatedImpl(*impl_, own, features, changed);
  impl_.reset();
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
  // Called per sample on hot paths: no exceptions, and no int overflow for
  // points far outside (or not finite).
  const double h = impl_->h;
  const Vec3 g = w / h;
  if (!(g.cwiseAbs().maxCoeff() < 1e9))
    return -1; // beyond any grid
  const Coord ijk(static_cast<int>(std::floor(g.x())), static_cast<int>(std::floor(g.y())),
                  static_cast<int>(std::floor(g.z())));
  const Coord o(ijk.x() & ~7, ijk.y() & ~7, ijk.z() & ~7);
  const LabelBlocks& lb = impl_->labels;
  BlockKey key = 0;
  if (!implicit::tryBlockKeyOf(o.x(), o.y(), o.z(), key))
    return -1; // beyond any grid
  const std::size_t b = indexOf(lb.keys, key);
  if (b == lb.keys.size())
    return -1;
  const int off = (ijk.x() - o.x()) * 64 + (ijk.y() - o.y()) * 8 + (ijk.z() - o.z());
  std::uint32_t comp = impl_->compBase[b];
  if (lb.uniform[b] < 0) {
    const std::uint16_t c = lb.mixed[b]->comp[static_cast<std::size_t>(off)];
    if (c == kNoComp)
      return -1;
    comp += c;
  }
  return impl_->cellOfComp[comp];
}

std::uint64_t CellularModel::labelHash() const {
  nurbs::Hasher h;
  const LabelBlocks& lb = impl_->labels;
  for (std::size_t b = 0; b < lb.keys.size(); ++b) {
    h.word(lb.keys[b]);
    if (lb.uniform[b] >= 0) {
      h.word(static_cast<std::uint64_t>(lb.uniform[b]));
      continue;
    }
    for (int off = 0; off < kBlockVoxels; ++off)
      h.word(
          static_cast<std::uint64_t>(static_cast<std::uint32_t>(lb.mixed[b]->labels[static_cast<std::size_t>(off)])));
  }
  return h.value();
}

} // namespace semform::cells
