"""The Python module under input and use built to break it (issue 31):
threads racing on first calls, operation lists whose later operations are
bad, paths with NUL bytes, dense arrays past the memory budget, and
refusals found deep in the geometry."""

import json
import os
import subprocess
import sys
import textwrap

import pytest

import semform

SRC = os.environ.get("SEMFORM_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
EXAMPLES = os.path.join(SRC, "examples")
STANDARD = os.path.join(EXAMPLES, "classes", "standard.json")
BOSS = os.path.join(EXAMPLES, "freeform_boss.json")


def run_python(script, env=None, timeout=240):
    """The script in a fresh interpreter (nothing imported yet), under a timeout."""
    e = dict(os.environ)
    e.update(env or {})
    return subprocess.run([sys.executable, "-c", textwrap.dedent(script)], capture_output=True, text=True,
                          timeout=timeout, env=e)


def test_several_models_in_several_threads_through_every_call_that_releases_the_gil(tmp_path):
    # Two threads calling labels() first on their own models hung forever
    # (numpy's C API looked up under a C++ static by both at once). A fresh
    # interpreter, so that nothing has imported numpy before the race.
    script = f"""
        import json, os, threading, semform
        out = {str(tmp_path)!r}
        results, errors = {{}}, []
        def work(k):
            try:
                m = semform.Model.load({BOSS!r}, voxel_size=2)
                r = {{}}
                r["labels"] = int((m.labels()["grid"] > 0).sum())
                r["level_set"] = m.level_set("boss")["distance"].shape
                r["cells"] = len(m.cells()["cells"])
                r["check"] = m.check()["valid"]
                r["apply"] = m.apply([{{"op": "modify", "feature": "boss", "params": {{"height": [9, 9.05, 9.1, 9.2][k]}}}}])["committed"]
                r["export"] = os.path.basename(m.export(os.path.join(out, "e%d" % k))["vdb"])
                results[k] = r
            except Exception as e:
                errors.append(repr(e))
        threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
        for t in threads: t.start()
        for t in threads: t.join()
        print(json.dumps({{"errors": errors, "results": {{str(k): v for k, v in results.items()}}}}, default=list))
    """
    r = run_python(script)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["errors"] == []
    results = list(doc["results"].values())
    assert len(results) == 4
    for res in results:  # every thread saw the same model (the edit differs, not what was asked before it)
        assert res["labels"] == results[0]["labels"] > 0
        assert res["level_set"] == results[0]["level_set"]
        assert res["check"] is True and res["apply"] == 1 and res["export"] == "model.vdb"


BAD_SECOND_OPERATIONS = [
    ({"op": "modify", "feature": "boss", "params": {"hieght": 9}}, "#/1/params/hieght"),
    ({"op": "modify", "feature": "bos", "params": {"height": 9}}, "#/1/feature"),
    ({"op": "remove", "feature": "nope"}, "#/1/feature"),
    ({"op": "add", "feature": {"id": "r", "class": "Ribb", "attach": {"to": "base.top", "at": [1, 1, 20]}}},
     "#/1/feature/class"),
    ({"op": "add", "feature": {"id": "r", "class": "Rib", "attach": {"to": "base.tpo", "at": [1, 1, 20]}}},
     "#/1/feature/attach/to"),
    ({"op": "add", "feature": {"id": "boss", "class": "Rib", "attach": {"to": "base.top", "at": [1, 1, 20]}}},
     "#/1/feature/id"),
    ({"op": "add_constraint", "constraint": {"id": "c", "relation": "boss.hieght == 3"}}, "#/1/constraint"),
    ({"op": "add_constraint", "constraint": {"id": "c", "relation": "(" * 20000 + "boss.height" + ")" * 20000
                                             + " == 3"}}, "#/1/constraint"),
    ({"op": "remove_constraint", "constraint": "none"}, "#/1/constraint"),
]


@pytest.mark.parametrize("bad,pointer", BAD_SECOND_OPERATIONS, ids=[p for _, p in BAD_SECOND_OPERATIONS])
def test_a_refused_list_leaves_the_model_exactly_as_it_was(bad, pointer):
    m = semform.Model.load(BOSS)
    before = m.document()
    with pytest.raises(semform.InputError) as e:
        m.apply([{"op": "modify", "feature": "boss", "params": {"height": 9.5}}, bad])
    assert pointer in str(e.value)
    assert m.revision == 0 and not m.can_undo
    assert m.document() == before


def test_an_out_of_range_value_is_refused_before_any_geometry():
    # A height of 1e-300 (range [2, 15]) degenerated the geometry deep in
    # sampling; the range is checked first now: a refusal naming the range,
    # the model exactly as it was.
    m = semform.Model.load(BOSS)
    before = m.document()
    r = m.apply([{"op": "modify", "feature": "boss", "params": {"height": 1e-300}}])
    assert r["valid"] is False and r["committed"] == 0, r
    assert {v["kind"] for v in r["violations"]} <= {"dimension", "algebraic"}, r
    assert any("outside its range [2, 15]" in v["message"] for v in r["violations"]), r
    assert m.revision == 0 and m.document() == before


def test_paths_with_a_nul_byte_are_refused(tmp_path):
    with pytest.raises(semform.InputError, match="NUL byte"):
        semform.Model.load(BOSS + "\0.does-not-exist")
    m = semform.Model.load(BOSS)
    with pytest.raises(semform.InputError, match="NUL byte"):
        m.save(str(tmp_path / "out.json") + "\0.bak")
    assert not (tmp_path / "out.json").exists()
    with pytest.raises(semform.InputError, match="NUL byte"):
        m.export(str(tmp_path / "dir") + "\0x")
    assert list(tmp_path.iterdir()) == []


def test_dense_arrays_are_held_to_the_memory_budget():
    # A 100 mm cube at voxel size 0.15 fits the budget as sparse voxels, but
    # its dense label array alone is 1.2 GB: refused before it is made.
    script = f"""
        import semform
        doc = {{"semform": 1, "include": [{STANDARD!r}], "sampling": {{"voxel_size": 0.15}},
               "features": [{{"id": "cube", "class": "Block", "params": {{"length": 100, "width": 100, "height": 100}},
                             "placement": {{"origin": [0, 0, 0], "rotation": [0, 0, 0]}}}}]}}
        m = semform.Model.from_dict(doc)
        for call in (m.labels, lambda: m.level_set("cube")):
            try:
                call()
                print("accepted")
            except semform.InputError as e:
                print("refused", "dense array" in str(e), "/sampling/voxel_size" in str(e))
    """
    r = run_python(script, env={"SEMFORM_MEMORY_MIB": "1024"})
    assert r.returncode == 0, r.stderr
    assert r.stdout.split("\n")[:2] == ["refused True True", "refused True True"], r.stdout


def test_the_edit_history_is_bounded():
    m = semform.Model.from_dict({
        "semform": 1, "include": [STANDARD], "sampling": {"voxel_size": 2},
        "features": [{"id": "b", "class": "Block", "params": {"length": 10, "width": 10, "height": 10},
                      "placement": {"origin": [0, 0, 0], "rotation": [0, 0, 0]}}]})
    # 1 005 commits: the oldest five undo states are dropped, the rest walk back.
    for k in range(201):
        m.apply([{"op": "modify", "feature": "b", "params": {"length": 10 + (k % 7) * 0.5}}] * 5)
    assert m.revision == 1005
    undone = 0
    while m.undo():
        undone += 1
    assert undone == 1000 and m.revision == 5
