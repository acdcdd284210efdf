#!/usr/bin/env python3
"""Benchmark families for interference detection (issue 26): a block
200 x 200 x 20 mm and N features of one kind placed at random (fixed seed),
written as a semform model document.

  families.py FAMILY N [--seed S] [--voxel H] > model.json

FAMILY is one of
  rods     radius-5 cylinders along x, y or z (the axis-aligned reference)
  oblique  cylinders of radius 2, 3, 5 or 8 along random directions
  lofted   skins through three ellipses of random size, randomly rotated
  swept    swept ribs (a circle along an arc) lying in random planes, crossing
  knobs    revolved knobs (a waisted profile), randomly rotated
  bosses   freeform bosses on a crowned parent (a skin that bulges)

Every family shares the block, the footprint and the voxel size of the rods
scene (h = 0.5), so only the geometry changes between them.
"""
import argparse
import json
import math
import os
import random
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
STANDARD = os.path.join(HERE, "..", "..", "examples", "classes", "standard.json")

# A skin through three ellipses: the "lofted freeform feature" of the issue.
# Each ellipse is a closed cubic through its four vertices; the middle one
# is shifted and sized by its own parameters so the skin bends.
ELLIPSE_SKIN = {
    "nature": "additive",
    "parameters": {
        "a0": {"default": 10, "range": [1, 100]}, "b0": {"default": 6, "range": [1, 100]},
        "a1": {"default": 7, "range": [1, 100]}, "b1": {"default": 9, "range": [1, 100]},
        "a2": {"default": 4, "range": [1, 100]}, "b2": {"default": 3, "range": [1, 100]},
        "shift": {"default": 3, "range": [0.1, 50]},
        "height": {"default": 30, "range": [1, 500]},
    },
    "points": {"c0": [0, 0, 0], "c1": [3, 0, 15], "c2": [0, 0, 30]},
    "point_constraints": [
        {"id": "fc0", "fix": "c0"},
        {"id": "c2x", "plane": ["c0", "c2"], "normal": [1, 0, 0]},
        {"id": "c2y", "plane": ["c0", "c2"], "normal": [0, 1, 0]},
        {"id": "hgt", "distance": ["c0", "c2"], "value": "height"},
        {"id": "c1y", "plane": ["c0", "c1"], "normal": [0, 1, 0]},
        {"id": "c1mid", "equal_distance": [["c0", "c1"], ["c1", "c2"]]},
        {"id": "c1shift", "distance_to_line": ["c1", "c0", "c2"], "value": "shift"},
    ],
    "curves": {},
    "shape": {"skin": {"sections": ["e0", "e1", "e2"], "degree": 2}},
    "faces": {"bottom": "first", "top": "last", "side": "lateral"},
}
for k, z in enumerate([0, 15, 30]):
    cx = 3 if k == 1 else 0
    c = f"c{k}"
    # The ellipse's four vertices, each on the line through its centre along x or y.
    for i, (dx, dy, axis, size) in enumerate([(1, 0, 0, "a"), (0, 1, 1, "b"), (-1, 0, 0, "a"), (0, -1, 1, "b")]):
        n = f"e{k}p{i}"
        ELLIPSE_SKIN["points"][n] = [cx + 10 * dx, 10 * dy, z]
        across = [0, 1, 0] if axis == 0 else [1, 0, 0]
        ELLIPSE_SKIN["point_constraints"] += [
            {"id": f"{n}_level", "plane": [c, n], "normal": [0, 0, 1]},
            {"id": f"{n}_line", "plane": [c, n], "normal": across},
            {"id": f"{n}_size", "distance": [c, n], "value": f"{size}{k}"},
        ]
    ELLIPSE_SKIN["curves"][f"e{k}"] = {"through": [f"e{k}p{i}" for i in range(4)], "degree": 3, "closed": True}


def rotation(rng):
    """A rotation uniform on SO(3), as the format's x-then-y-then-z degrees."""
    u1, u2, u3 = rng.random(), rng.random(), rng.random()
    q = (math.sqrt(1 - u1) * math.sin(2 * math.pi * u2), math.sqrt(1 - u1) * math.cos(2 * math.pi * u2),
         math.sqrt(u1) * math.sin(2 * math.pi * u3), math.sqrt(u1) * math.cos(2 * math.pi * u3))
    x, y, z, w = q
    # R = Rz(c) Ry(b) Rx(a); recover a, b, c.
    r20 = 2 * (x * z - w * y)
    r21 = 2 * (y * z + w * x)
    r22 = 1 - 2 * (x * x + y * y)
    r10 = 2 * (x * y + w * z)
    r00 = 1 - 2 * (y * y + z * z)
    b = math.asin(max(-1.0, min(1.0, -r20)))
    a = math.atan2(r21, r22)
    c = math.atan2(r10, r00)
    return [round(math.degrees(a), 6), round(math.degrees(b), 6), round(math.degrees(c), 6)]


def centre(rng):
    return [200 * rng.random(), 200 * rng.random(), -10 + 70 * rng.random()]


def family(name, n, rng):
    feats = []
    classes = {}
    for k in range(n):
        c = centre(rng)
        if name == "rods":
            axis = int(rng.random() * 3) % 3
            length = 40 + 80 * rng.random()
            c[axis] -= length / 2
            rot = [[0, 90, 0], [-90, 0, 0], [0, 0, 0]][axis]
            feats.append({"id": f"rod{k}", "class": "CylindricalBoss",
                          "params": {"radius": 5, "height": round(length, 6)},
                          "placement": {"origin": [round(v, 6) for v in c], "rotation": rot}})
        elif name == "oblique":
            radius = rng.choice([2, 3, 5, 8])
            length = 40 + 80 * rng.random()
            feats.append({"id": f"cyl{k}", "class": "CylindricalBoss",
                          "params": {"radius": radius, "height": round(length, 6)},
                          "placement": {"origin": [round(v, 6) for v in c], "rotation": rotation(rng)}})
        elif name == "lofted":
            classes["EllipseSkin"] = ELLIPSE_SKIN
            p = {"a0": 6 + 6 * rng.random(), "b0": 3 + 5 * rng.random(), "a1": 4 + 6 * rng.random(),
                 "b1": 4 + 6 * rng.random(), "a2": 2 + 4 * rng.random(), "b2": 2 + 3 * rng.random(),
                 "shift": 0.5 + 4 * rng.random(), "height": 20 + 30 * rng.random()}
            feats.append({"id": f"loft{k}", "class": "EllipseSkin",
                          "params": {key: round(v, 6) for key, v in p.items()},
                          "placement": {"origin": [round(v, 6) for v in c], "rotation": rotation(rng)}})
        elif name == "swept":
            span = 40 + 60 * rng.random()
            feats.append({"id": f"rib{k}", "class": "SweptRib",
                          "params": {"radius": round(1 + 2 * rng.random(), 6), "span": round(span, 6),
                                     "rise": round(span / 4 * rng.random(), 6)},
                          "placement": {"origin": [round(v, 6) for v in c], "rotation": rotation(rng)}})
        elif name == "knobs":
            r = 4 + 8 * rng.random()
            feats.append({"id": f"knob{k}", "class": "RevolvedBoss",
                          "params": {"radius": round(r, 6), "top_radius": round(r * (0.3 + 0.6 * rng.random()), 6),
                                     "height": round(8 + 20 * rng.random(), 6),
                                     "waist": round(r * 0.3 * rng.random(), 6)},
                          "placement": {"origin": [round(v, 6) for v in c], "rotation": rotation(rng)}})
        elif name == "bosses":
            feats.append({"id": f"boss{k}", "class": "FreeformBoss",
                          "params": {"length": round(15 + 30 * rng.random(), 6),
                                     "width": round(12 + 20 * rng.random(), 6),
                                     "height": round(3 + 3 * rng.random(), 6),
                                     "bulge": round(4 * rng.random(), 6)},
                          "placement": {"origin": [round(v, 6) for v in c], "rotation": rotation(rng)}})
        else:
            raise SystemExit(f"families.py: unknown family '{name}'")
    return classes, feats


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("family")
    ap.add_argument("n", type=int)
    ap.add_argument("--seed", type=int, default=26)
    ap.add_argument("--voxel", type=float, default=0.5)
    args = ap.parse_args()
    rng = random.Random(f"{args.family}/{args.seed}")
    classes, feats = family(args.family, args.n, rng)
    doc = {"semform": 1, "units": "mm", "include": [os.path.normpath(STANDARD)],
           "sampling": {"voxel_size": args.voxel},
           "features": [{"id": "base", "class": "Block", "params": {"length": 200, "width": 200, "height": 20},
                         "placement": {"origin": [0, 0, 0], "rotation": [0, 0, 0]}}] + feats}
    if classes:
        doc["classes"] = classes
    json.dump(doc, sys.stdout, indent=1)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
