"""Reads a semform export with pyopenvdb (as a simulation set-up script would)
and checks its grids; exits non-zero with a message on any mismatch."""
import json
import sys

import pyopenvdb as vdb

folder, voxel = sys.argv[1], float(sys.argv[2])
path = folder + "/model.vdb"
# model.vdb holds only float grids, so pyopenvdb lists and reads them all.
heads = vdb.readAllGridMetadata(path)
grids, meta = vdb.readAll(path)
by_name = {g.name: g for g in grids}
# Debian's pyopenvdb cannot open the Int32 grids of labels.vdb, but reads
# its file metadata, which lists them with their types.
labels_meta = vdb.readMetadata(folder + "/labels.vdb")
listed = {g["name"]: g["type"] for g in json.loads(labels_meta["grids"])}
features = json.loads(meta["features"])
owners = json.loads(meta["owner_lists"])
errors = []
if sorted(h.name for h in heads) != sorted(by_name):
    errors.append("readAllGridMetadata lists %r" % [h.name for h in heads])
if labels_meta["owner_lists"] != meta["owner_lists"]:
    errors.append("labels.vdb and model.vdb disagree on the owner lists")
if meta["units"] != "mm":
    errors.append("units %r" % meta["units"])
if abs(meta["voxel_size"] - voxel) > 1e-12:
    errors.append("voxel_size %r" % meta["voxel_size"])
for f in features:
    if f not in by_name:
        errors.append("missing level set " + f)
    elif by_name[f].gridClass != vdb.GridClass.LEVEL_SET:
        errors.append(f + " is not a level set")
    if listed.get(f + ".face") != "int32":
        errors.append("missing Int32 face grid " + f)
if "model" not in by_name:
    errors.append("missing grid model")
if listed.get("cells") != "int32":
    errors.append("missing Int32 grid cells")
for g in grids:
    if abs(g.transform.voxelSize()[0] - voxel) > 1e-12:
        errors.append("%s voxel size %r" % (g.name, g.transform.voxelSize()))
model = by_name["model"].getConstAccessor()
base = by_name["base"]
# A point inside the base block (world 50, 30, 5): inside the model and the
# base; near the base's top face (z = 20) the distance is about 0.25 (voxel
# centres at (i + 1/2) h).
ijk = base.transform.worldToIndexCellCentered((50.0, 30.0, 5.0))
if not model.getValue(ijk) < 0:
    errors.append("model level set not negative inside the base")
top = base.transform.worldToIndexCellCentered((10.0, 10.0, 20.25))
d = base.getConstAccessor().getValue(top)
if abs(d - 0.25) > 0.05:
    errors.append("base distance above its top is %r, expected 0.25" % d)
if owners[1] != ["base"]:
    errors.append("owner list 1 is %r" % owners[1])
# Far outside: positive background.
if not model.getValue(base.transform.worldToIndexCellCentered((500.0, 500.0, 500.0))) > 0:
    errors.append("model level set not positive outside")
if errors:
    print("; ".join(errors))
    sys.exit(1)
print("ok: %d grids" % len(grids))
