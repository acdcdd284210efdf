#!/usr/bin/env python3
"""An independent check of the volume two CylindricalBoss features share:
points at random (fixed seed) in the intersection of their boxes, tested
against the two finite cylinders in closed form (numpy).

  mc_cylinders.py MODEL.json FEATURE_A FEATURE_B [--points N]

Prints the estimate and its 3-sigma error. Placements follow the model
format: rotation [rx, ry, rz] in degrees, R = Rz·Ry·Rx, the class frame's z
axis the cylinder's, its bottom centre at `origin`.
"""
import argparse
import json

import numpy as np


def cylinder(feature):
    rx, ry, rz = np.radians(feature["placement"]["rotation"])
    Rx = np.array([[1, 0, 0], [0, np.cos(rx), -np.sin(rx)], [0, np.sin(rx), np.cos(rx)]])
    Ry = np.array([[np.cos(ry), 0, np.sin(ry)], [0, 1, 0], [-np.sin(ry), 0, np.cos(ry)]])
    Rz = np.array([[np.cos(rz), -np.sin(rz), 0], [np.sin(rz), np.cos(rz), 0], [0, 0, 1]])
    axis = Rz @ Ry @ Rx @ np.array([0, 0, 1.0])
    return np.array(feature["placement"]["origin"], float), axis, feature["params"]["radius"], feature["params"]["height"]


def inside(points, c):
    o, a, r, h = c
    v = points - o
    t = v @ a
    q = v - np.outer(t, a)
    return (t >= 0) & (t <= h) & ((q * q).sum(1) <= r * r)


def box(c):
    o, a, r, h = c
    e = o + h * a
    return np.minimum(o, e) - r, np.maximum(o, e) + r


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("model")
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--points", type=int, default=40_000_000)
    args = ap.parse_args()
    features = {f["id"]: f for f in json.load(open(args.model))["features"]}
    a, b = cylinder(features[args.a]), cylinder(features[args.b])
    (la, ha), (lb, hb) = box(a), box(b)
    lo, hi = np.maximum(la, lb), np.minimum(ha, hb)
    if (lo >= hi).any():
        print(f"{args.a} {args.b}: boxes apart, 0")
        return
    rng = np.random.default_rng(1)
    hits = tested = 0
    chunk = 4_000_000
    while tested < args.points:
        n = min(chunk, args.points - tested)
        p = lo + (hi - lo) * rng.random((n, 3))
        hits += int((inside(p, a) & inside(p, b)).sum())
        tested += n
    V = float(np.prod(hi - lo))
    f = hits / tested
    print(f"{args.a} {args.b}: {V * f:.2f} ± {3 * V * np.sqrt(f * (1 - f) / tested):.2f} (3 sigma)")


if __name__ == "__main__":
    main()
