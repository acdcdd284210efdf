"""The semform Python module against the truth (PYTHON.md): the CLI's own
documents, closed forms, pyopenvdb reading the same export, and rollback.

Run by ctest (tests/CMakeLists.txt) with Debian's python3 and pytest:
    PYTHONPATH=build/python /usr/bin/python3 -m pytest tests/python
"""

import json
import math
import os
import random
import subprocess
import threading
import time

import numpy as np
import pytest

import semform

SRC = os.environ.get("SEMFORM_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
BIN = os.environ.get("SEMFORM_BIN", os.path.join(SRC, "build", "apps", "semform"))
EXAMPLES = os.path.join(SRC, "examples")
STANDARD = os.path.join(EXAMPLES, "classes", "standard.json")
BOSS = os.path.join(EXAMPLES, "freeform_boss.json")


def cli_json(*args):
    r = subprocess.run([BIN, *args, "--json"], capture_output=True, text=True)
    assert r.returncode in (0, 1), r.stderr
    return json.loads(r.stdout)


def canonical(doc):
    return json.dumps(doc, sort_keys=True)


def rod_model(radius=5.0, height=20.0):
    """A lone cylinder on the z axis, from z = 0 to `height`."""
    return {
        "semform": 1,
        "include": [STANDARD],
        "sampling": {"voxel_size": 0.5},
        "features": [
            {"id": "rod", "class": "CylindricalBoss", "params": {"radius": radius, "height": height},
             "placement": {"origin": [0, 0, 0], "rotation": [0, 0, 0]}},
        ],
    }


# --- the session and the CLI say the same ---------------------------------------------------------

def test_documents_are_the_clis():
    m = semform.Model.load(BOSS)
    assert m.features == ["base", "boss", "hole"]
    assert m.check() == cli_json("check", BOSS)
    assert m.solve() == cli_json("solve", BOSS)
    assert m.cells() == cli_json("cells", BOSS)
    with open(BOSS) as f:
        original = json.load(f)
    # The document round-trips: a model made from it solves the same.
    again = semform.Model.from_dict(m.document(), path=BOSS)
    assert again.solve() == m.solve()
    assert "Model" in repr(m) and "3 features" in repr(m)
    assert original["features"][0]["id"] == m.document()["features"][0]["id"]


def test_a_check_only_session_samples_as_the_cli_check():
    """exact_tier=False: the checks' sampling; the same violations as
    `semform check`, and overlaps still listed (on coarser tessellations,
    with correspondingly larger bounds)."""
    fast = semform.Model.load(BOSS, exact_tier=False)
    assert fast.check() == cli_json("check", BOSS)
    exact = semform.Model.load(BOSS)
    pairs = lambda m: [(o["features"], o["volume"], o["volume_bound"]) for o in m.cells()["overlaps"]]
    assert len(pairs(fast)) == len(pairs(exact)) == 2
    for (fa, va, ba), (fb, vb, bb) in zip(pairs(fast), pairs(exact)):
        assert fa == fb
        assert abs(va - vb) <= ba + bb
        assert ba > bb


def test_refused_edit_leaves_the_model_exactly_as_it_was():
    m = semform.Model.load(BOSS)
    before = canonical(m.document())
    raw_before = m._s.document()  # the exact bytes
    cells_before = m.cells()
    # A blind hole deeper than boss and base together: a through hole now (transmutation).
    r = m.apply([{"op": "modify", "feature": "hole", "params": {"depth": 40}}])
    assert r["valid"] is False and r["committed"] == 0 and r["operation"] == 0
    assert any(v["kind"] == "transmutation" for v in r["violations"]), r
    assert canonical(m.document()) == before and m._s.document() == raw_before
    assert m.revision == 0 and not m.can_undo
    assert m.cells() == cells_before
    assert m.check()["valid"] is True


def test_keep_going_skips_refusals_and_reports_each(tmp_path):
    ops = [{"op": "modify", "feature": "hole", "params": {"radius": 3}},
           {"op": "modify", "feature": "hole", "params": {"depth": 40}},   # transmutation: refused
           {"op": "modify", "feature": "boss", "params": {"height": 14}},  # height <= width / 2: refused
           {"op": "modify", "feature": "hole", "params": {"radius": 2}}]
    m = semform.Model.load(BOSS)
    r = m.apply(ops, keep_going=True)
    assert [x["status"] for x in r["results"]] == ["committed", "refused", "refused", "committed"]
    assert r["committed"] == 2 and r["operation"] == 1 and r["valid"] is False
    assert r["results"][1]["violations"][0]["kind"] == "transmutation"
    assert r["results"][2]["violations"][0]["kind"] == "algebraic"
    assert m.revision == 2
    hole = next(f for f in m.document()["features"] if f["id"] == "hole")
    assert hole["params"]["radius"] == 2 and hole["params"]["depth"] == 12
    ops_file = tmp_path / "ops.json"
    ops_file.write_text(json.dumps(ops))
    assert r == cli_json("edit", BOSS, str(ops_file), "--keep-going")
    # Without it the list stops at the first refusal.
    stop = semform.Model.load(BOSS).apply(ops)
    assert [x["status"] for x in stop["results"]] == ["committed", "refused", "not_tried", "not_tried"]


def test_committed_edit_equals_a_fresh_load_of_the_saved_result(tmp_path):
    m = semform.Model.load(BOSS)
    m.cells()  # the session now holds sampled features and cells to update
    r = m.apply([{"op": "modify", "feature": "hole", "params": {"depth": 6, "radius": 1.5}},
                 {"op": "modify", "feature": "boss", "params": {"height": 9.5}}])
    assert r["committed"] == 2 and r["valid"] is True, r
    assert m.revision == 2
    out = tmp_path / "edited.json"
    m.save(out)
    fresh = semform.Model.load(str(out))
    # The same document, its include re-expressed from the new folder.
    saved, current = fresh.document(), m.document()
    assert os.path.samefile(os.path.join(tmp_path, saved.pop("include")[0]),
                            os.path.join(EXAMPLES, current.pop("include")[0]))
    assert canonical(saved) == canonical(current)
    assert m.cells() == fresh.cells()
    assert m.check() == fresh.check()
    # And the same as the CLI's edit of the original.
    ops = tmp_path / "ops.json"
    ops.write_text(json.dumps([{"op": "modify", "feature": "hole", "params": {"depth": 6, "radius": 1.5}},
                               {"op": "modify", "feature": "boss", "params": {"height": 9.5}}]))
    cli_out = tmp_path / "cli.json"
    edit = cli_json("edit", BOSS, str(ops), "--out", str(cli_out))
    assert edit["committed"] == 2
    assert cli_json("cells", str(cli_out)) == m.cells()


def test_undo_and_redo_walk_the_history():
    m = semform.Model.load(BOSS)
    start = canonical(m.document())
    cells0 = m.cells()
    m.apply({"op": "modify", "feature": "hole", "params": {"depth": 8}})
    edited = canonical(m.document())
    cells1 = m.cells()
    assert cells1 != cells0
    assert m.undo() and m.revision == 0
    assert canonical(m.document()) == start and m.cells() == cells0
    assert not m.undo()
    assert m.redo() and m.revision == 1
    assert canonical(m.document()) == edited and m.cells() == cells1
    assert not m.redo()
    # A new edit after an undo clears the redo stack.
    m.undo()
    m.apply({"op": "modify", "feature": "hole", "params": {"depth": 6}})
    assert not m.can_redo and m.revision == 1


# --- voxel data as numpy arrays ------------------------------------------------------------------

def test_labels_count_the_cells_volumes():
    m = semform.Model.load(BOSS)
    lab = m.labels()
    h = lab["voxel_size"]
    grid = lab["grid"]
    assert grid.dtype == np.int32 and grid.ndim == 3
    cells = m.cells()
    counts = np.bincount(grid.ravel(), minlength=len(lab["owner_lists"]))
    # Every cell's owner list, its volume summed over the cells sharing it.
    by_list = {}
    for c in cells["cells"]:
        by_list[tuple(c["owners"])] = by_list.get(tuple(c["owners"]), 0.0) + c["volume"]
    assert len(by_list) >= 3
    for lid, owners in enumerate(lab["owner_lists"]):
        if lid == 0:
            continue
        assert counts[lid] * h ** 3 == pytest.approx(by_list.get(tuple(owners), 0.0), rel=1e-12, abs=1e-9)
    # A known voxel: world (10, 10, 10) lies in the base alone.
    o = lab["origin_index"]
    i, j, k = (int(math.floor(10 / h)) - o[a] for a in range(3))
    assert lab["owner_lists"][grid[i, j, k]] == ["base"]


def test_level_set_matches_the_cylinder_and_pyopenvdb(tmp_path):
    m = semform.Model.from_dict(rod_model())
    ls = m.level_set("rod")
    h, o, d = ls["voxel_size"], ls["origin_index"], ls["distance"]
    assert d.dtype == np.float32 and ls["face"].dtype == np.int32 and d.shape == ls["face"].shape
    assert set(ls["faces"]) >= {"top", "side"}
    # Voxel centres near the side, away from the caps: the signed distance is
    # r_xy - 5. Within two voxels of the surface OpenVDB's distances are
    # exact to the tessellation (error 5e-4 here; 1e-4 measured); its outer
    # band layer is an approximation (0.012 measured: 0.05 h allowed).
    idx = np.indices(d.shape)
    centre = [(idx[a] + o[a] + 0.5) * h for a in range(3)]
    r = np.hypot(centre[0], centre[1])
    band = 3 * h
    near = (np.abs(r - 5) < 2 * h) & (centre[2] > 5) & (centre[2] < 15)
    side = (np.abs(r - 5) < band * 0.9) & (centre[2] > 5) & (centre[2] < 15)
    assert near.sum() > 1000
    assert np.max(np.abs(d[near] - (r[near] - 5))) < 1e-3
    assert np.max(np.abs(d[side] - (r[side] - 5))) < 0.05 * h
    top = (np.abs(centre[2] - 20) < 2 * h) & (r < 3)
    assert np.max(np.abs(d[top] - (centre[2][top] - 20))) < 1e-3
    # Far inside: the negative background; faces -1 outside the band.
    deep = (r < 2) & (np.abs(centre[2] - 10) < 2)
    assert np.all(d[deep] == pytest.approx(-ls["background"]))
    assert np.all(ls["face"][deep] == -1)
    # pyopenvdb reads the same values from the export.
    vdb = pytest.importorskip("pyopenvdb")
    m.export(tmp_path)
    grid = vdb.read(str(tmp_path / "model.vdb"), "rod")
    acc = grid.getConstAccessor()
    rng = random.Random(3)
    for _ in range(500):
        i, j, k = (rng.randrange(d.shape[a]) for a in range(3))
        assert acc.getValue((i + o[0], j + o[1], k + o[2])) == d[i, j, k]


def torus_model(R=10.0, r=3.0):
    """An exact torus about the z axis (a circle revolved), tube radius r."""
    return {
        "semform": 1,
        "sampling": {"voxel_size": 0.5},
        "classes": {"Torus": {
            "nature": "additive",
            "parameters": {"unused": {"default": 1, "range": [0, 2]}},
            "points": {"o": [0, 0, 0], "c": [R, 0, 0], "p": [R + r, 0, 0]},
            "point_constraints": [{"id": "fo", "fix": "o"}, {"id": "fc", "fix": "c"}, {"id": "fp", "fix": "p"}],
            "curves": {"tube": {"circle": {"center": "c", "through": "p", "normal": [0, 1, 0]}}},
            "shape": {"revolve": {"profile": "tube", "axis": {"point": "o", "direction": [0, 0, 1]}}},
            "faces": {"surface": "lateral"}}},
        "features": [{"id": "ring", "class": "Torus", "params": {},
                      "placement": {"origin": [0, 0, 0], "rotation": [0, 0, 0]}}],
    }


def test_level_set_matches_the_torus():
    """A doubly curved closed form (no sphere class exists before meridian
    revolves): the distance to the torus is |(r_xy - R, z)| - r. OpenVDB's
    mesh-to-volume takes each voxel's closest triangle from its neighbours,
    so on a doubly curved surface it is exact only to about 0.01 h near the
    surface (measured 0.0049 mm within 1.5 voxels at h = 0.5); the volume
    is the exact 2 pi^2 R r^2."""
    m = semform.Model.from_dict(torus_model())
    assert m.solve()["features"][0]["volume"] == pytest.approx(2 * math.pi ** 2 * 10 * 9, rel=1e-9)
    ls = m.level_set("ring")
    h, o, d = ls["voxel_size"], ls["origin_index"], ls["distance"]
    idx = np.indices(d.shape)
    c = [(idx[a] + o[a] + 0.5) * h for a in range(3)]
    exact = np.sqrt((np.hypot(c[0], c[1]) - 10) ** 2 + c[2] ** 2) - 3
    near = np.abs(exact) < 1.5 * h
    assert near.sum() > 10000
    assert np.max(np.abs(d[near] - exact[near])) < 0.012 * h
    assert np.all(np.sign(d[np.abs(exact) > 0.1 * h]) == np.sign(exact[np.abs(exact) > 0.1 * h]))


def test_unknown_level_set_is_an_input_error():
    m = semform.Model.load(BOSS)
    with pytest.raises(semform.InputError, match="no feature 'nope'"):
        m.level_set("nope")


# --- exports every client opens ------------------------------------------------------------------

@pytest.mark.parametrize("name", ["freeform_boss.json", "bracket.json", "lofted_and_swept.json",
                                  "perforated_plate.json", "revolved_knob.json"])
def test_every_example_export_opens_in_pyopenvdb(name, tmp_path):
    vdb = pytest.importorskip("pyopenvdb")
    m = semform.Model.load(os.path.join(EXAMPLES, name))
    summary = m.export(tmp_path)
    heads = vdb.readAllGridMetadata(str(tmp_path / "model.vdb"))
    assert sorted(g.name for g in heads) == sorted(summary["grids"])
    assert set(summary["grids"]) == set(m.features) | {"model"}
    meta = vdb.readMetadata(str(tmp_path / "labels.vdb"))
    listed = json.loads(meta["grids"])
    assert [g["name"] for g in listed] == summary["label_grids"]
    assert all(g["type"] == "int32" for g in listed)
    assert json.loads(meta["owner_lists"]) == m.labels()["owner_lists"]


def test_mesh_writes_what_the_cli_reports(tmp_path):
    m = semform.Model.load(os.path.join(EXAMPLES, "blind_hole.json"))
    rep = m.mesh(tmp_path / "part.vtu", size=np.float64(3))  # numpy scalars are numbers
    assert rep["format"] == "vtu" and rep["size"] == 3
    assert (tmp_path / "part.vtu").stat().st_size > 0
    # The blind hole: a 60 x 40 x 20 block less a radius-4 hole 10 deep.
    exact = 60 * 40 * 20 - math.pi * 16 * 10
    [sub] = rep["subdomains"]
    assert sub["owners"] == ["block"]
    assert abs(sub["volume"] - exact) <= 0.01 * exact
    cli = subprocess.run([os.environ["SEMFORM_BIN"], "mesh", os.path.join(EXAMPLES, "blind_hole.json"), "--size", "3",
                          "--out", str(tmp_path / "cli.vtu"), "--json"], capture_output=True, text=True, check=True)
    out = json.loads(cli.stdout)
    out.pop("mesh"), rep.pop("mesh")
    assert out == rep
    assert (tmp_path / "cli.vtu").read_bytes() == (tmp_path / "part.vtu").read_bytes()
    with pytest.raises(semform.InputError, match="min_angle"):
        m.mesh(tmp_path / "x.msh", min_angle=40)
    with pytest.raises(semform.InputError, match="size"):
        m.mesh(tmp_path / "x.msh", size=0)
    with pytest.raises(semform.InputError, match="x.stl"):
        m.mesh(tmp_path / "x.stl")
    assert not (tmp_path / "x.msh").exists()


# --- errors --------------------------------------------------------------------------------------

def test_broken_documents_name_the_pointer(tmp_path):
    doc = rod_model()
    doc["features"][0]["params"]["radius"] = "five"
    with pytest.raises(semform.InputError, match=r"<dict>#/features/0/params/radius"):
        semform.Model.from_dict(doc)
    bad = tmp_path / "bad.json"
    bad.write_text('{"semform": 1, "features": [}')
    with pytest.raises(semform.InputError, match=r"bad\.json"):
        semform.Model.load(bad)
    # A byte that is not UTF-8 is escaped in the message, which still names the file.
    broken = tmp_path / "not_utf8.json"
    broken.write_bytes(b'{"semform": 1, "units": "\xff\xfe"}')
    with pytest.raises(semform.InputError, match=r"not_utf8\.json#/units.*\\xFF"):
        semform.Model.load(broken)
    with pytest.raises(semform.FileNotFoundInputError, match="missing.json") as e:
        semform.Model.load(tmp_path / "missing.json")
    assert isinstance(e.value, FileNotFoundError) and isinstance(e.value, ValueError)
    with pytest.raises(semform.InputError):
        semform.Model.from_dict([1, 2])
    with pytest.raises(semform.InputError, match=r"<dict>#/x: nan is not a finite number"):
        semform.Model.from_dict({"semform": 1, "x": float("nan")})
    with pytest.raises(semform.InputError, match=r"<dict>#/x/1: a object is not a JSON value"):
        semform.Model.from_dict({"semform": 1, "x": [1, object()]})
    with pytest.raises(semform.InputError, match="positive"):
        semform.Model.load(BOSS, voxel_size=-1)


def test_bad_operations_name_the_operation_and_change_nothing():
    m = semform.Model.load(BOSS)
    before = canonical(m.document())
    with pytest.raises(semform.InputError, match=r"<operations>#/0/params/depthx: class BlindHole has no parameter"):
        m.apply([{"op": "modify", "feature": "hole", "params": {"depthx": 8}}])
    with pytest.raises(semform.InputError, match=r"<operations>#/1/op"):
        m.apply([{"op": "modify", "feature": "hole", "params": {"depth": 8}}, {"op": "paint"}])
    with pytest.raises(semform.InputError, match="unknown feature 'ghost'"):
        m.apply({"op": "remove", "feature": "ghost"})
    assert canonical(m.document()) == before and m.revision == 0


def test_random_operations_never_break_the_session():
    """A few hundred operations, valid and invalid, with a fixed seed: every
    one either commits, is refused with the model unchanged, or raises
    InputError with the model unchanged."""
    rng = random.Random(20261215)
    m = semform.Model.load(BOSS, hints=False)
    params = {"base": ["length", "width", "height"], "boss": ["height"], "hole": ["radius", "depth"]}
    outcomes = {"committed": 0, "refused": 0, "error": 0}
    for step in range(300):
        before, rev = canonical(m.document()), m.revision
        kind = rng.random()
        if kind < 0.6:
            f = rng.choice(list(params))
            p = rng.choice(params[f] + ["bogus"])
            value = rng.choice([rng.uniform(0.5, 120), -rng.uniform(0, 10), 0, 1e9])
            op = {"op": "modify", "feature": f, "params": {p: value}}
        elif kind < 0.7:
            op = {"op": "remove", "feature": rng.choice(["hole", "boss", "base", "ghost"])}
        elif kind < 0.8:
            op = {"op": rng.choice(["modify", "add", "frobnicate"]), "feature": rng.choice([3, None, "hole", {}])}
        elif kind < 0.9:
            if m.undo():
                continue
            op = {"op": "modify", "feature": "hole", "params": {"depth": rng.uniform(2, 9)}}
        else:
            if m.redo():
                continue
            op = {"op": "modify", "feature": "boss", "params": {"height": rng.uniform(5, 15)}}
        try:
            r = m.apply(op)
        except semform.InputError:
            outcomes["error"] += 1
            assert canonical(m.document()) == before and m.revision == rev
            continue
        if r["committed"]:
            outcomes["committed"] += 1
            assert m.revision == rev + 1
        else:
            outcomes["refused"] += 1
            assert canonical(m.document()) == before and m.revision == rev
        if step % 50 == 0:
            assert m.check()["valid"] is True  # refusals keep the model valid
    assert all(n > 10 for n in outcomes.values()), outcomes
    assert m.cells()["cells"]


def test_the_gil_is_released_while_the_session_works():
    """A check from nothing (~0.6 s: the plate at a finer voxel size than
    its document's, so that the call stays long however fast checks get)
    runs in a thread while this one keeps looping: had the call kept the
    GIL, the loop would stall for the whole call; released, its longest
    pause is a scheduling hiccup."""
    m = semform.Model.load(os.path.join(EXAMPLES, "perforated_plate.json"), voxel_size=0.15)
    box = {}

    def work():
        t = time.perf_counter()
        m._s.check()  # the binding itself: no Python work inside the timing
        box["elapsed"] = time.perf_counter() - t

    th = threading.Thread(target=work)
    last, gap = time.perf_counter(), 0.0
    th.start()
    while th.is_alive():
        now = time.perf_counter()
        gap, last = max(gap, now - last), now
    th.join()
    assert box["elapsed"] > 0.2
    assert gap < 0.5 * box["elapsed"], (gap, box["elapsed"])


def test_numpy_scalars_and_arrays_are_numbers():
    # Issue 29: a script computes its dimensions with numpy.
    np = pytest.importorskip("numpy")
    m = semform.Model.load(BOSS)
    r = m.apply({"op": "modify", "feature": "hole", "params": {"radius": np.float64(2.5)}})
    assert r["committed"] == 1, r
    r = m.apply([{"op": "modify", "feature": "hole", "params": {"radius": np.int64(2)}}])
    assert r["committed"] == 1, r
    assert m.document()["features"][2]["params"]["radius"] == 2
    doc = m.document()
    doc["features"][0]["placement"]["origin"] = np.array([0.0, 0.0, 0.0])
    assert semform.Model.from_dict(doc, path=BOSS).document()["features"] == m.document()["features"]
    # A NaN (and an infinity) names the value, not the list.
    before = m.document()
    for bad in (np.float64("nan"), float("inf")):
        with pytest.raises(semform.InputError, match=r"<operations>#/0/params/radius: (nan|inf) is not a finite number"):
            m.apply([{"op": "modify", "feature": "hole", "params": {"radius": bad}}])
    assert m.document() == before


def test_tied_parameters_change_together_atomically():
    # Issue 29: the bracket's holes are tied (same_holes); apply(atomic=True)
    # checks the list once, at its end.
    m = semform.Model.load(os.path.join(EXAMPLES, "bracket.json"))
    ops = [{"op": "modify", "feature": "hole_left", "params": {"radius": 6}},
           {"op": "modify", "feature": "hole_right", "params": {"radius": 6}}]
    r = m.apply(ops)
    assert r["committed"] == 0 and r["violations"][0]["kind"] == "model_constraint", r
    assert r["violations"][0]["hints"][0] == {"action": "set_together", "feature": "hole_right",
                                              "parameter": "radius", "interval": [6.0, 6.0]}
    assert m.revision == 0
    r = m.apply(ops, atomic=True)
    assert r["committed"] == 1 and r["valid"], r
    assert m.revision == 1
    radii = {f["id"]: f["params"]["radius"] for f in m.document()["features"] if f["id"].startswith("hole")}
    assert radii == {"hole_left": 6, "hole_right": 6}
    assert m.undo() and m.revision == 0  # one step back undoes the whole group


# Model.sweep (PYTHON.md): the CLI's answer, the model left where it was,
# a share of the samples, errors with pointers.
def test_sweep_answers_as_the_cli_and_leaves_the_model_alone():
    model_path = os.path.join(EXAMPLES, "blind_hole.json")
    sweep_path = os.path.join(EXAMPLES, "sweeps", "blind_hole_depths.json")
    m = semform.Model.load(model_path)
    with open(sweep_path) as f:
        spec = json.load(f)
    before = canonical(m.document())
    got = m.sweep(spec)
    assert canonical(m.document()) == before and m.revision == 0
    cli = cli_json("sweep", model_path, sweep_path)
    strip = lambda a: [{k: v for k, v in s.items() if k != "seconds"} for s in a["samples"]]
    assert strip(got) == strip(cli)
    assert got["valid_fraction"] == cli["valid_fraction"] == 18 / 24
    assert [s["valid"] for s in got["samples"]] == [s["params"]["hole.depth"] < 20 for s in got["samples"]]
    assert m.sweep_size(spec) == 24
    part = m.sweep(spec, indices=[np.int64(17), 18])
    assert [s["index"] for s in part["samples"]] == [17, 18]
    assert [s["valid"] for s in part["samples"]] == [True, False]
    # The sweep reads the model as it stands now: a 30 mm block takes every depth up to 25.
    m.apply({"op": "modify", "feature": "block", "params": {"height": 30}})
    assert all(s["valid"] for s in m.sweep(spec)["samples"])
    with pytest.raises(semform.InputError, match=r"<sweep>#/parameters/hole\.dpth.*did you mean 'depth'"):
        m.sweep({"parameters": {"hole.dpth": {"values": [3]}}})
    with pytest.raises(semform.InputError, match=r"<sweep>#/parameters/hole\.depth/values/1.*finite"):
        m.sweep({"parameters": {"hole.depth": {"values": [3, float("nan")]}}})
    with pytest.raises(semform.InputError, match=r"indices\[0\]"):
        m.sweep(spec, indices=[-1])
    with pytest.raises(semform.InputError, match=r"indices\[1\].*increasing"):
        m.sweep(spec, indices=[4, 2])


def test_cells_gap_gives_contacts_and_clearances_as_the_cli():
    path = os.path.join(EXAMPLES, "clearance.json")
    m = semform.Model.load(path)
    out = m.cells(gap=np.float64(2.0))  # numpy scalars are numbers
    cli = json.loads(subprocess.run([BIN, "cells", path, "--json", "--gap", "2"], check=True,
                                    capture_output=True, text=True).stdout)
    assert out["contacts"] == cli["contacts"] and out["clearances"] == cli["clearances"]
    assert [c["features"] for c in out["clearances"]] == [["post1", "post2"], ["base", "rod"]]
    assert abs(out["clearances"][0]["distance"] - 0.4) < 1e-9
    assert all(abs(c["area"] - 25 * math.pi) <= c["area_bound"] for c in out["contacts"])
    assert "contacts" not in m.cells()
    for bad in (-1, 0, float("inf")):
        with pytest.raises(semform.InputError, match="gap"):
            m.cells(gap=bad)
    with pytest.raises(semform.InputError, match="gap"):
        m.cells(gap="1")
    with pytest.raises(semform.InputError, match="gap"):
        m.cells(gap=1, voxel_only=True)
