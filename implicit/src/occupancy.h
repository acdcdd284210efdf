#pragma once

// Internal: a feature's occupancy by exact scan conversion of its certified
// tessellation — the crossings of the rays through the voxel centres along
// each axis, and the 8³ blocks its interior covers. No OpenVDB here.

#include "oriented_box.h"
#include "semform/nurbs/tessellation.h"
#include "uninitialized.h"

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

namespace semform::implicit {

/// Blocks are the 8³ regions of OpenVDB's leaf nodes, keyed by their origin
/// packed into 21 bits per axis (x, y, z, so keys sort lexicographically).
/// Voxel offsets inside a block follow LeafNode: x·64 + y·8 + z.
constexpr int kBlockDim = 8;
constexpr int kBlockVoxels = 512;
using BlockKey = std::uint64_t;
using BlockMask = std::array<std::uint64_t, 8>; ///< one bit per voxel offset
constexpr int kKeyBits = 21;
constexpr std::int64_t kKeyBias = std::int64_t{1} << (kKeyBits - 1); ///< block index 0 is stored as kKeyBias
constexpr BlockKey kKeyMask = (BlockKey{1} << kKeyBits) - 1;
/// Key steps to the next block along x, y, z.
constexpr BlockKey kKeyStep[3] = {BlockKey{1} << (2 * kKeyBits), BlockKey{1} << kKeyBits, 1};

/// Where one feature's interior lies, block by block: whole blocks and
/// partial ones (a bit per voxel whose centre is inside).
struct FeatureBlocks {
  std::vector<BlockKey> keys;     ///< sorted
  std::vector<std::int32_t> mask; ///< index into masks, or -1 for a whole block
  std::vector<BlockMask> masks;
};
using FeatureBlocksPtr = std::shared_ptr<const FeatureBlocks>;

/// Throws InputError naming `voxel_size` when a block index leaves the key range.
BlockKey blockKeyOf(int x, int y, int z);
/// The same without throwing: false (key untouched) beyond the key range.
bool tryBlockKeyOf(int x, int y, int z, BlockKey& key);

/// A ray crossing of the mesh: ray parameter (the world coordinate along the
/// ray's axis), the B-rep face, and whether the ray enters (+1) or leaves (-1).
struct Crossing {
  double t = 0;
  std::int32_t face = -1;
  std::int32_t dir = 0;
};

/// The crossings of the rays along axis `axis` through the voxel centres
/// (i + 1/2)·h of the other two axes a1 = axis+1, a2 = axis+2 (mod 3), over
/// the columns i0 <= i < i0+ni, j0 <= j < j0+nj, sorted by t per column.
struct AxisScan {
  int axis = 2;
  int i0 = 0, j0 = 0, ni = 0, nj = 0;
  std::vector<std::uint32_t> start; ///< ni·nj + 1 offsets into items (column (i, j) at (i - i0)·nj + (j - j0))
  std::vector<Crossing> items;

  /// The crossings of column (i, j) as [begin, end); empty outside the range.
  std::pair<const Crossing*, const Crossing*> column(int i, int j) const;
};

/// A segment of the (x, y) plane.
struct Segment2 {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

/// For rays at arbitrary positions (the exact tier refines columns): the
/// triangles whose projection along z may contain a point of each column
/// square [i·h, (i+1)·h] × [j·h, (j+1)·h], on the z scan's column range
/// (vertical triangles, which no z ray crosses, are left out), and the fold
/// edges whose projection meets the square.
///
/// A fold edge is a mesh edge where the z rays' crossing count changes: its
/// two triangles face opposite ways along z (a silhouette), or one of them is
/// vertical (a wall), or it has one triangle only. Off the projected fold
/// edges a feature's z intervals move smoothly with (x, y); on them an
/// interval appears, vanishes or jumps.
///
/// The triangle lists are kept per bucket of kx × ky squares: a feature
/// whose projected triangles are long along x (a rod lying along x: its side
/// strips span its length) gets buckets long along x, so that a strip is
/// listed a few times instead of once per square (a rod's strips lay in
/// 185 000 squares) while a bucket holds about the triangles one square
/// would. Which squares some triangle covers is kept per square (`covered`).
struct ColumnBuckets {
  int i0 = 0, j0 = 0, ni = 0, nj = 0; ///< squares i0 <= i < i0+ni, j0 <= j < j0+nj
  int kx = 1, ky = 1;                 ///< squares per bucket along x and y
  int bni = 0, bnj = 0;               ///< buckets along x and y
  std::vector<std::uint32_t> start;   ///< bni·bnj + 1 offsets into the items
  /// Per square (like foldStart): whether a non-vertical triangle's
  /// projected bounding box covers it.
  std::vector<std::uint8_t> covered;
  /// The non-vertical triangles per bucket, as 16-bit indices when the mesh
  /// has at most 65 535 triangles (a rod's buckets were 600 MB of a
  /// 1 000-rod run's 2 GB at 32 bits), else as 32-bit ones (`wide`).
  UninitializedVector<std::uint16_t> items16;
  UninitializedVector<std::uint32_t> items32;
  bool wide = false;
  std::vector<std::uint32_t> foldStart;         ///< ni·nj + 1 offsets into foldItems
  UninitializedVector<std::uint32_t> foldItems; ///< indices into Occupancy::folds
};

/// A mesh triangle projected along z (for rays at arbitrary positions).
struct ProjectedTriangle {
  double x[3], y[3], z[3];
  double lo[2], hi[2]; ///< projected bounding box
  double area = 0;     ///< signed projected area ×2; 0: vertical
};

/// A feature's scan conversion at voxel size h.
struct Occupancy {
  double h = 0;
  nurbs::TriangleMesh mesh;
  std::array<AxisScan, 3> scans;            ///< along x, y, z
  ColumnBuckets buckets;                    ///< for the z scan's columns
  std::vector<ProjectedTriangle> projected; ///< the mesh's triangles projected along z
  std::vector<Segment2> folds;              ///< the fold edges projected along z
  /// Per mesh triangle and edge k (corners k, k+1): the triangle across it, or −1.
  std::vector<std::array<std::int32_t, 3>> adjacent;
  FeatureBlocks blocks; ///< interior blocks from the z scan
  nurbs::Box3 bounds;   ///< the mesh's bounding box (world)
  OrientedBox oriented; ///< the mesh in an oriented box grown by its error (holds the exact solid)
  /// The B-rep the mesh was made from and the tolerance asked of it (the
  /// exact tier tessellates it again, finer where another feature can meet
  /// it); null for a mesh given as is.
  std::shared_ptr<const nurbs::Brep> brep;
  double tolerance = 0;
};

/// Scan-converts a closed, outward-wound mesh: rays through every voxel
/// centre along x, y and z; a voxel is inside when its centre lies where the
/// z ray's winding count (entries minus exits below it) is positive. Points
/// on a shared edge or vertex of the projected mesh belong to exactly one
/// triangle (a symbolic perturbation of the ray by (+δ, +δ²) in the column
/// plane), so a watertight mesh has as many entries as exits on every ray.
/// Throws InputError when the interior spans more than `maxBlocks` blocks.
std::shared_ptr<const Occupancy> scanConvert(nurbs::TriangleMesh mesh, double h, double maxBlocks = 1e8,
                                             std::shared_ptr<const nurbs::Brep> brep = nullptr, double tolerance = 0);

/// Only what the exact tier's shared volumes need: the projected triangles,
/// adjacency and column buckets over the (x, y) footprint of `footprint`
/// (castZ outside it sees nothing: the caller tests no point there that
/// could lie inside); no voxel-centre scans, blocks, folds or covered squares.
/// `brep`: the B-rep the mesh was made from (the shared volume's curvature correction evaluates it).
std::shared_ptr<const Occupancy> contactOccupancy(nurbs::TriangleMesh mesh, double h, const nurbs::Box3& footprint,
                                                  std::shared_ptr<const nurbs::Brep> brep = nullptr);

/// The crossings of a z ray at any (x, y) (world), sorted by z, from the
/// triangles bucketed at its column square (same tie rule as the scan: a ray
/// on a projected edge or vertex is taken at (x, y) + δ·(1, δ); with
/// perturbation = −1 at (x, y) − δ·(1, δ)).
void castZ(const Occupancy& occ, double x, double y, std::vector<Crossing>& out, int perturbation = 1);

/// The fold edges (projected along z) bucketed at column square (i, j)
/// (absolute square indices), appended to `out`.
void foldsAt(const Occupancy& occ, int i, int j, std::vector<Segment2>& out);
/// Whether the feature's surface reaches column square (i, j): a triangle or
/// a fold edge is bucketed there; and whether a fold edge is.
bool bucketHas(const Occupancy& occ, int i, int j, bool* folds = nullptr);
/// Whether segment s meets the box [x0, x1] × [y0, y1] (closed).
bool segmentMeetsBox(const Segment2& s, double x0, double y0, double x1, double y1);

/// The B-rep face crossed between the centre of voxel `ijk` and the centre
/// of its neighbour along +axis (the crossing nearest the voxel face), or -1
/// when the ray does not cross there.
int faceBetween(const Occupancy& occ, const int ijk[3], int axis);

} // namespace semform::implicit
