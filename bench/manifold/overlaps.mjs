// The Manifold peer of the rods-scene overlap benchmark (bench_validity,
// BM_Overlaps_rods_manifold) and of the oblique family (bench_families,
// BM_Overlaps_family_manifold). Reads the scene the benchmark wrote (a block
// and axis-aligned rods, or cylinders in any direction), builds the same
// solids as mesh solids, keeps the
// pairs whose bounding boxes meet and measures each pair's
// intersection().volume(); one thread (WASM). Prints
//   {"ms": <time from the scene to the answers>, "pairs": [[a, b, volume], ...]}
// Usage: node overlaps.mjs scene.json [segments per circle, default 128]
import { readFileSync } from 'node:fs';
import Module from 'manifold-3d';

const scene = JSON.parse(readFileSync(process.argv[2], 'utf8'));
const segments = Number(process.argv[3] ?? 128);
const wasm = await Module();
wasm.setup();
const { Manifold } = wasm;

// One small boolean first, so that the timing below has the WASM code compiled.
const warm = Manifold.cube([1, 1, 1]).intersect(Manifold.cube([1, 1, 1]).translate([0.5, 0, 0]));
warm.volume();
warm.delete();

const t0 = performance.now();
// The feature order of the document: the block first, then the rods.
const solids = [Manifold.cube(scene.block, false)];
const rotation = [[0, 90, 0], [-90, 0, 0], [0, 0, 0]]; // z onto x, y, z (as the document)
for (const r of scene.rods ?? []) {
  solids.push(
    Manifold.cylinder(r.len, scene.radius, scene.radius, segments, false)
      .rotate(rotation[r.axis])
      .translate([r.x, r.y, r.z]));
}
// Cylinders in any direction (the oblique family): the class frame turned
// by the document's rotation [rx, ry, rz] (about x, then y, then z, in
// degrees, as Manifold's rotate applies them), then moved to its origin.
for (const c of scene.cylinders ?? []) {
  solids.push(
    Manifold.cylinder(c.height, c.radius, c.radius, segments, false).rotate(c.rotation).translate(c.origin));
}
const boxes = solids.map((s) => s.boundingBox());
const meets = (a, b) =>
  a.min[0] < b.max[0] && b.min[0] < a.max[0] && a.min[1] < b.max[1] && b.min[1] < a.max[1] &&
  a.min[2] < b.max[2] && b.min[2] < a.max[2];
const pairs = [];
for (let a = 0; a < solids.length; ++a)
  for (let b = a + 1; b < solids.length; ++b) {
    if (!meets(boxes[a], boxes[b])) continue;
    const common = solids[a].intersect(solids[b]);
    const v = common.volume();
    common.delete();
    if (v > scene.tolerance) pairs.push([a, b, v]);
  }
const ms = performance.now() - t0;
for (const s of solids) s.delete();
process.stdout.write(JSON.stringify({ ms, pairs }) + '\n');
