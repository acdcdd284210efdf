#!/usr/bin/env python3
"""Models of many features spread over a large plate (issue 26: "10 000
features < 120 s and < 8 GB"), written as semform model documents:

  large.py holes N > model.json   a 1000 x 1000 x 20 mm plate with N through
                                  holes (radius 3) on a square grid
  large.py pins N > model.json    the same plate with N cylinders (radius 2,
                                  length 15) centred on the grid points inside
                                  it, at random rotations (fixed seed): oblique
                                  pairs with the plate and, where two lean
                                  together, with each other

N is rounded down to a square; the grid's pitch is 1000 / sqrt(N) mm; h = 0.5.
"""
import argparse
import json
import math
import os
import random
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
STANDARD = os.path.join(HERE, "..", "..", "examples", "classes", "standard.json")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("kind", choices=["holes", "pins"])
    ap.add_argument("n", type=int)
    ap.add_argument("--seed", type=int, default=7)
    args = ap.parse_args()
    rng = random.Random(args.seed)
    side = int(math.isqrt(args.n))
    pitch = 1000.0 / side
    doc = {"semform": 1, "units": "mm", "include": [os.path.abspath(STANDARD)], "sampling": {"voxel_size": 0.5},
           "features": [{"id": "base", "class": "Block", "params": {"length": 1000, "width": 1000, "height": 20},
                         "placement": {"origin": [0, 0, 0], "rotation": [0, 0, 0]}}]}
    k = 0
    for i in range(side):
        for j in range(side):
            x, y = pitch * (i + 0.5), pitch * (j + 0.5)
            if args.kind == "holes":
                doc["features"].append({"id": f"h{k}", "class": "ThroughHole", "params": {"radius": 3, "depth": 20},
                                        "attach": {"to": "base.top", "at": [x, y, 20]}})
            else:
                rot = [rng.uniform(-180, 180), rng.uniform(-90, 90), rng.uniform(-180, 180)]
                doc["features"].append({"id": f"c{k}", "class": "CylindricalBoss",
                                        "params": {"radius": 2, "height": 15},
                                        "placement": {"origin": [x, y, 10], "rotation": rot}})
            k += 1
    json.dump(doc, sys.stdout)


if __name__ == "__main__":
    main()
