"""Writes the 5 000-feature plates of docs/reliability.md ("Big models").

usage: /usr/bin/python3 bench/python/big_plate.py OUT.json [--mixed]
A plate 1000 x 1000 x 10 with 4 999 features on its top on a 13.9 mm grid:
cylindrical bosses, or (--mixed) cylindrical bosses, through holes,
freeform bosses (10 x 10) and blind holes in turn; voxel size 2. Both
models are valid (no two features meet but through the plate).
"""

import json
import sys
from pathlib import Path

SRC = Path(__file__).resolve().parents[2]


def plate(mixed):
    feats = [{"id": "plate", "class": "Block", "params": {"length": 1000, "width": 1000, "height": 10},
              "placement": {"origin": [0, 0, 0], "rotation": [0, 0, 0]}}]
    kinds = [("CylindricalBoss", {"radius": 3, "height": 5})]
    if mixed:
        kinds += [("ThroughHole", {"radius": 2}),
                  ("FreeformBoss", {"length": 10, "width": 10, "height": 4, "bulge": 1}),
                  ("BlindHole", {"radius": 2, "depth": 4})]
    for n in range(4999):
        cls, params = kinds[n % len(kinds)]
        i, j = divmod(n, 71)
        feats.append({"id": f"f{n}", "class": cls, "params": params,
                      "attach": {"to": "plate.top", "at": [8 + i * 13.9, 8 + j * 13.9, 10]}})
    return {"semform": 1, "units": "mm", "include": [str(SRC / "examples/classes/standard.json")],
            "sampling": {"voxel_size": 2}, "features": feats}


if __name__ == "__main__":
    Path(sys.argv[1]).write_text(json.dumps(plate("--mixed" in sys.argv[2:])))
