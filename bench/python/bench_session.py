"""The persistent session from Python against the shell (issue: a live
modelling session): on a block with 100 rods at h = 0.5, `apply` of one
parameter edit followed by `cells()`, median over repeated edits, beside
the CLI's cost for the same edit (`semform edit --out` then `semform cells`,
each a fresh process: read, solve, sample, check) in the same run.

Two scenes, generated here with fixed seeds:
  standing  100 rods (CylindricalBoss, r 5, height 10-60) standing on the
            block's top on a 10 x 10 grid: a valid model; the edit commits.
  crossing  the overlap scene of docs/benchmarks.md (rods along x, y, z at
            random, many overlapping the block and each other); that model
            violates the classes' boundary rules already, so the edit is
            applied with accept=True (same pipeline, committed regardless).

    PYTHONPATH=build/python /usr/bin/python3 bench/python/bench_session.py [--edits N] [--json]
"""

import argparse
import json
import os
import random
import statistics
import subprocess
import sys
import tempfile
import time

import semform

SRC = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
BIN = os.environ.get("SEMFORM_BIN", os.path.join(SRC, "build", "apps", "semform"))
STANDARD = os.path.join(SRC, "examples", "classes", "standard.json")


def block():
    return {"id": "base", "class": "Block", "params": {"length": 200, "width": 200, "height": 20},
            "placement": {"origin": [0, 0, 0], "rotation": [0, 0, 0]}}


def document(features):
    return {"semform": 1, "units": "mm", "include": [STANDARD], "sampling": {"voxel_size": 0.5},
            "features": features}


def standing(n=100, seed=9):
    rng = random.Random(seed)
    feats = [block()]
    side = int(round(n ** 0.5))
    for k in range(n):
        x, y = 10 + 20 * (k % side), 10 + 20 * (k // side)
        feats.append({"id": "rod%d" % k, "class": "CylindricalBoss",
                      "params": {"radius": 5, "height": round(10 + 50 * rng.random(), 3)},
                      "attach": {"to": "base.top", "at": [x, y, 20]}})
    return document(feats)


def crossing(n=100, seed=9):
    rng = random.Random(seed)
    rot = [[0, 90, 0], [-90, 0, 0], [0, 0, 0]]  # the class's z axis onto x, y, z
    feats = [block()]
    for k in range(n):
        axis = rng.randrange(3)
        length = 40 + 80 * rng.random()
        c = [200 * rng.random(), 200 * rng.random(), -10 + 70 * rng.random()]
        c[axis] -= length / 2
        feats.append({"id": "rod%d" % k, "class": "CylindricalBoss", "params": {"radius": 5, "height": length},
                      "placement": {"origin": c, "rotation": rot[axis]}})
    return document(feats)


def median_ms(samples):
    return 1000 * statistics.median(samples)


def run_session(doc, path, feature, heights, accept, edits):
    """From nothing (load, cells) once, then `edits` edits each followed by cells()."""
    t0 = time.perf_counter()
    m = semform.Model.load(path, hints=False)
    m.cells()
    first = time.perf_counter() - t0
    times, applies = [], []
    for k in range(edits):
        h = heights[k % 2]
        t = time.perf_counter()
        r = m.apply({"op": "modify", "feature": feature, "params": {"height": h}}, accept=accept)
        t1 = time.perf_counter()
        cells = m.cells()
        t2 = time.perf_counter()
        if not r["committed"]:
            raise SystemExit("the benchmark edit was refused: %s" % r["violations"][:1])
        times.append(t2 - t)
        applies.append(t1 - t)
    return {"from_nothing_ms": 1000 * first, "median_ms": median_ms(times), "apply_median_ms": median_ms(applies),
            "min_ms": 1000 * min(times), "max_ms": 1000 * max(times), "cells": len(cells["cells"]),
            "overlaps": len(cells["overlaps"])}


def run_cli(path, feature, heights, accept, tmp, repeats):
    times = []
    for k in range(repeats):
        ops = os.path.join(tmp, "ops.json")
        with open(ops, "w") as f:
            json.dump([{"op": "modify", "feature": feature, "params": {"height": heights[k % 2]}}], f)
        out = os.path.join(tmp, "edited.json")
        t = time.perf_counter()
        args = [BIN, "edit", path, ops, "--out", out, "--no-hints", "--quiet"] + (["--accept"] if accept else [])
        subprocess.run(args, check=False, capture_output=True)
        r = subprocess.run([BIN, "cells", out, "--json"], check=True, capture_output=True)
        times.append(time.perf_counter() - t)
        json.loads(r.stdout)
    return {"median_ms": median_ms(times), "runs": repeats}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--edits", type=int, default=21, help="edits per scene in the session (median over them)")
    ap.add_argument("--cli-runs", type=int, default=3, help="CLI edit + cells runs per scene")
    ap.add_argument("--json", action="store_true", help="print the figures as JSON")
    a = ap.parse_args()
    results = {}
    with tempfile.TemporaryDirectory(prefix="semform_bench_session_") as tmp:
        for name, doc, accept in [("standing", standing(), False), ("crossing", crossing(), True)]:
            path = os.path.join(tmp, name + ".json")
            with open(path, "w") as f:
                json.dump(doc, f)
            rod = doc["features"][1]
            h = rod["params"]["height"]
            heights = [h + 1.0, h]
            s = run_session(doc, path, rod["id"], heights, accept, a.edits)
            c = run_cli(path, rod["id"], heights, accept, tmp, a.cli_runs)
            results[name] = {"features": len(doc["features"]), "session": s, "cli": c,
                             "speedup": c["median_ms"] / s["median_ms"]}
    if a.json:
        print(json.dumps(results, indent=2))
        return
    print("%-34s %12s %12s %12s" % ("Benchmark (h = 0.5, 101 features)", "median", "apply", "from nothing"))
    for name, r in results.items():
        s, c = r["session"], r["cli"]
        print("%-34s %9.1f ms %9.1f ms %9.0f ms" % ("BM_PySession_editThenCells/" + name, s["median_ms"],
                                                   s["apply_median_ms"], s["from_nothing_ms"]))
        print("%-34s %9.0f ms %12s %12s   session %.0fx faster" % ("BM_Cli_editThenCells/" + name, c["median_ms"],
                                                              "", "", r["speedup"]))
    target = all(r["session"]["median_ms"] < 20 for r in results.values())
    print("target (median < 20 ms in both scenes): %s" % ("met" if target else "NOT met"))


if __name__ == "__main__":
    sys.exit(main())
