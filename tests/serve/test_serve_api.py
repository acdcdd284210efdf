"""The JSON API of `semform serve` (SERVE.md), against a server started by
the test on a free port: revisions, rollback, undo / redo, the error
statuses, concurrent clients, dropped and slow clients, the glTF scene,
saving, tokens and shutdown."""

import http.client
import json
import os
import shutil
import signal
import socket
import struct
import subprocess
import threading
import time
import urllib.error
import urllib.request

import pytest

BIN = os.environ.get("SEMFORM_BIN", "build/apps/semform")
SRC = os.environ.get("SEMFORM_SOURCE_DIR", ".")


class Server:
    def __init__(self, model, *args):
        self.proc = subprocess.Popen([BIN, "serve", model, "--port", "0", *args], stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True)
        line = self.proc.stdout.readline()
        assert line.startswith("serving http://"), (line, self.proc.stderr.read() if self.proc.poll() else "")
        self.url = line.split()[1]
        self.host, port = self.url[len("http://"):].rstrip("/").rsplit(":", 1)
        self.port = int(port)

    def request(self, method, path, body=None, headers=None, raw=False):
        data = body if isinstance(body, (bytes, type(None))) else json.dumps(body).encode()
        headers = dict(headers or {})
        if method == "POST":  # as the page sends them (a POST of another type is refused)
            headers.setdefault("Content-Type", "application/json")
        req = urllib.request.Request(self.url.rstrip("/") + path, data=data, method=method, headers=headers)
        if method == "POST" and data is None:
            req.data = b""
        try:
            with urllib.request.urlopen(req, timeout=120) as r:
                payload = r.read()
                return r.status, payload if raw else json.loads(payload)
        except urllib.error.HTTPError as e:
            payload = e.read()
            return e.code, json.loads(payload) if payload.startswith(b"{") else payload

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                raise
        return self.proc.returncode


@pytest.fixture()
def model_dir(tmp_path):
    shutil.copy(os.path.join(SRC, "examples", "freeform_boss.json"), tmp_path / "model.json")
    shutil.copytree(os.path.join(SRC, "examples", "classes"), tmp_path / "classes")
    return tmp_path


@pytest.fixture()
def server(model_dir):
    s = Server(str(model_dir / "model.json"), "--save", str(model_dir / "saved.json"))
    yield s
    assert s.stop() == 0


def modify(feature, **params):
    return [{"op": "modify", "feature": feature, "params": params}]


def test_model_and_check(server):
    st, m = server.request("GET", "/api/model")
    assert st == 200 and m["revision"] == 0
    assert [f["id"] for f in m["document"]["features"]] == ["base", "boss", "hole"]
    hole = next(f for f in m["features"] if f["id"] == "hole")
    assert hole["nature"] == "subtractive"
    assert {p["name"]: p["value"] for p in hole["parameters"]} == {"depth": 12, "radius": 4}
    assert "BlindHole" in m["classes"]
    st, c = server.request("GET", "/api/check")
    assert st == 200 and c["revision"] == 0 and c["valid"] is True and c["violations"] == []
    st, cells = server.request("GET", "/api/cells")
    assert st == 200 and cells["revision"] == 0 and len(cells["cells"]) > 0
    assert "contacts" not in cells


def test_cells_with_a_gap_lists_contacts_and_clearances(server):
    st, cells = server.request("GET", "/api/cells?gap=1")
    assert st == 200 and cells["revision"] == 0
    assert [c["features"] for c in cells["contacts"]] == [["base", "boss"]]
    assert cells["contacts"][0]["faces"] == ["base.top", "boss.bottom"]
    assert cells["clearances"] == []
    for bad in ("0", "-2", "abc", "", "nan"):
        st, err = server.request("GET", "/api/cells?gap=" + bad)
        assert st == 400 and "gap" in err["error"], (bad, err)


def test_refused_edit_leaves_the_session_unchanged(server):
    _, before = server.request("GET", "/api/model")
    st, r = server.request("POST", "/api/ops", modify("hole", depth=40))
    assert st == 200
    assert r["valid"] is False and r["committed"] == 0 and r["revision"] == 0
    v = r["violations"][0]
    assert v["kind"] == "transmutation" and v["feature"] == "hole"
    assert {h["action"] for h in v["hints"]} >= {"set_parameter", "replace_class"}
    _, after = server.request("GET", "/api/model")
    assert json.dumps(after, sort_keys=True) == json.dumps(before, sort_keys=True)


def test_commits_undo_redo(server):
    st, r = server.request("POST", "/api/ops", modify("boss", height=9))
    assert st == 200 and r["valid"] and r["committed"] == 1 and r["revision"] == 1
    _, m = server.request("GET", "/api/model")
    assert m["revision"] == 1 and m["can_undo"] and not m["can_redo"]
    assert next(f for f in m["document"]["features"] if f["id"] == "boss")["params"]["height"] == 9
    assert server.request("POST", "/api/redo")[0] == 409
    st, u = server.request("POST", "/api/undo")
    assert st == 200 and u["revision"] == 0 and u["can_redo"]
    assert server.request("POST", "/api/undo")[0] == 409
    _, m0 = server.request("GET", "/api/model")
    assert next(f for f in m0["document"]["features"] if f["id"] == "boss")["params"]["height"] == 10
    st, r2 = server.request("POST", "/api/redo")
    assert st == 200 and r2["revision"] == 1
    # The interval hint of a refused edit, applied, commits a valid model.
    _, refused = server.request("POST", "/api/ops", modify("hole", depth=40))
    lo, hi = next(h for h in refused["violations"][0]["hints"] if h["action"] == "set_parameter")["interval"]
    st, fixed = server.request("POST", "/api/ops", modify("hole", depth=hi))
    assert st == 200 and fixed["valid"] and fixed["revision"] == 2
    assert server.request("GET", "/api/check")[1]["valid"] is True


def test_a_group_commits_as_one_revision(server):
    # MODEL_FORMAT.md's group over the API: one transaction, one revision,
    # one undo step; a feature unknown inside it is a 404 naming its pointer.
    group = [{"op": "group", "ops": [{"op": "modify", "feature": "hole", "params": {"radius": 3}},
                                     {"op": "modify", "feature": "boss", "params": {"height": 9}}]}]
    st, r = server.request("POST", "/api/ops", group)
    assert st == 200 and r["valid"] and r["committed"] == 1 and r["revision"] == 1, r
    _, m = server.request("GET", "/api/model")
    params = {f["id"]: f.get("params", {}) for f in m["document"]["features"]}
    assert params["hole"]["radius"] == 3 and params["boss"]["height"] == 9
    st, u = server.request("POST", "/api/undo")
    assert st == 200 and u["revision"] == 0
    _, m0 = server.request("GET", "/api/model")
    params = {f["id"]: f.get("params", {}) for f in m0["document"]["features"]}
    assert params["hole"]["radius"] == 4 and params["boss"]["height"] == 10
    # ?atomic=1: the list as one group, as edit --atomic.
    st, r = server.request("POST", "/api/ops?atomic=1", group[0]["ops"])
    assert st == 200 and r["committed"] == 1 and r["operations"] == 1 and r["revision"] == 1, r
    assert server.request("POST", "/api/undo")[1]["revision"] == 0
    st, e = server.request("POST", "/api/ops", [{"op": "group", "ops": [{"op": "modify", "feature": "hoel",
                                                                         "params": {"radius": 3}}]}])
    assert st == 404 and "/0/ops/0/feature" in json.dumps(e), e


def test_reads_answer_and_edits_are_refused_while_an_edit_is_checked(model_dir):
    # Issue 29: a server that never locks. While a slow edit is checked (a
    # refused depth with its interval search, at a fine voxel size), the
    # model and the last check are answered from the committed state, a read
    # never made before gets 503 with Retry-After, and a second edit (and an
    # undo) gets 409 instead of waiting.
    s = Server(str(model_dir / "model.json"), "--voxel-size", "0.25")
    try:
        assert s.request("GET", "/api/model")[0] == 200
        _, check0 = s.request("GET", "/api/check")
        answers = {}
        seen_busy = False
        for _ in range(3):  # the edit takes seconds: catch it while it runs
            edit = threading.Thread(target=lambda: answers.__setitem__("edit", s.request("POST", "/api/ops",
                                                                                       modify("hole", depth=40))))
            edit.start()
            deadline = time.time() + 30
            while not s.request("GET", "/api/status")[1]["busy"] and time.time() < deadline and edit.is_alive():
                time.sleep(0.005)
            st_m, m = s.request("GET", "/api/model")
            st_c, c = s.request("GET", "/api/check")
            st_cells, _ = s.request("GET", "/api/cells?voxel_only=1")
            st_ops, o = s.request("POST", "/api/ops", modify("boss", height=9))
            st_undo, _ = s.request("POST", "/api/undo")
            still = s.request("GET", "/api/status")[1]["busy"]
            edit.join()
            if still:
                seen_busy = True
                break
        assert seen_busy, "the edit ended before the reads: nothing was tested"
        assert st_m == 200 and m["revision"] == 0
        assert st_c == 200 and c == check0
        assert st_cells == 503
        assert st_ops == 409 and "busy" in o["error"], o
        assert st_undo == 409
        st, r = answers["edit"]
        assert st == 200 and r["committed"] == 0 and r["revision"] == 0
        # Afterwards everything is served again, the second edit included.
        assert s.request("POST", "/api/ops", modify("boss", height=9))[1]["revision"] == 1
        assert s.request("GET", "/api/model")[1]["revision"] == 1
    finally:
        assert s.stop() == 0


def test_one_long_edit_is_cancelled_during_its_hint_search(model_dir):
    # Issue 29: long geometric work is cancellable. One refused edit spends
    # most of its time searching the interval hint (each probe a whole
    # check); a cancel stops it between probes: 409 "cancelled", the model
    # as it was, the server free again.
    s = Server(str(model_dir / "model.json"), "--voxel-size", "0.1")
    try:
        answer = {}
        edit = threading.Thread(target=lambda: answer.__setitem__("r", s.request("POST", "/api/ops",
                                                                                modify("hole", depth=40))))
        t0 = time.time()
        edit.start()
        while not s.request("GET", "/api/status")[1]["busy"]:
            time.sleep(0.005)
        time.sleep(0.5)  # into the check and its hint search
        st, c = s.request("POST", "/api/cancel", {})
        assert st == 200 and c["cancelling"] is True
        edit.join(timeout=120)
        st, e = answer["r"]
        assert st == 409 and "cancelled" in e["error"] and "/0" in e["error"], (st, e)
        assert s.request("GET", "/api/model")[1]["revision"] == 0
        # The same edit run to its end is refused with its hints.
        t1 = time.time()
        st, r = s.request("POST", "/api/ops", modify("hole", depth=40))
        whole = time.time() - t1
        assert st == 200 and r["committed"] == 0 and r["violations"][0]["hints"], r
        print("cancelled after %.1f s; the whole edit takes %.1f s" % (time.time() - t0 - whole, whole))
    finally:
        assert s.stop() == 0


def test_error_statuses(server):
    st, e = server.request("POST", "/api/ops", b'[{"op": "modify", "feature": "hole", "params": {"depth": }]')
    assert st == 400 and "request body" in e["error"] and e["revision"] == 0
    st, e = server.request("POST", "/api/ops", [{"op": "modify", "feature": "hole", "params": {"depht": 3}}])
    assert st == 400 and e["pointer"].startswith("/0/params"), e
    st, e = server.request("POST", "/api/ops", [{"op": "twist", "feature": "hole"}])
    assert st == 400 and e["pointer"] == "/0/op"
    st, e = server.request("POST", "/api/ops", modify("hole", depth=11) + modify("nothere", depth=3))
    assert st == 404 and e["pointer"] == "/1/feature" and "nothere" in e["error"]
    assert server.request("GET", "/api/model")[1]["revision"] == 0  # nothing of that list was applied
    assert server.request("GET", "/api/nothing")[0] == 404
    assert server.request("GET", "/../../etc/passwd")[0] == 404
    assert server.request("GET", "/CMakeLists.txt")[0] == 404
    st, e = server.request("POST", "/api/validate-class", {"class": "BlindHol"})
    assert st == 404 and "BlindHole" in e["error"]
    st, e = server.request("POST", "/api/validate-class", {"class": "BlindHole", "samples": 10**7})
    assert st == 400 and e["pointer"] == "/samples"
    big = b"[" + b"1," * (9 << 20) + b"1]"
    st, e = server.request("POST", "/api/ops", big)
    assert st == 413 and "16 MiB" in e["error"]
    assert server.request("GET", "/api/model")[0] == 200


def test_validate_class_and_drafts(server):
    st, v = server.request("POST", "/api/validate-class", {"class": "BlindHole", "samples": 16})
    assert st == 200 and v["class"] == "BlindHole" and v["samples"] == 16
    assert [h["parameter"] for h in v["histograms"]] == ["radius", "depth"] or len(v["histograms"]) == 2
    for h in v["histograms"]:
        assert sum(h["samples"]) == v["samples"] and sum(h["failures"]) <= sum(h["samples"])
    _, m = server.request("GET", "/api/model")
    draft = m["classes"]["BlindHole"]
    draft["parameters"]["radius"]["range"] = [2.0, 6.0]
    st, d = server.request("POST", "/api/validate-class", {"class": "BlindHole", "samples": 16, "definition": draft})
    assert st == 200
    r = next(h for h in d["histograms"] if h["parameter"] == "radius")
    assert 2.0 <= r["range"][0] <= r["range"][1] <= 6.0
    # A draft the reader refuses is a 400 naming the pointer inside the definition.
    draft["parameters"]["radius"]["range"] = [0.5, 1.0]
    st, e = server.request("POST", "/api/validate-class", {"class": "BlindHole", "definition": draft})
    assert st == 400 and e["pointer"] == "/definition/parameters/radius/default", e
    # The session's class is unchanged by a draft.
    assert server.request("GET", "/api/model")[1]["classes"]["BlindHole"]["parameters"]["radius"]["range"] == [0.2, 100]
    bad = dict(draft, parameters={"radius": {"default": "four"}})
    st, e = server.request("POST", "/api/validate-class", {"class": "BlindHole", "definition": bad})
    assert st == 400 and e["pointer"].startswith("/definition"), e


def test_scene_is_binary_gltf(server):
    st, glb = server.request("GET", "/api/scene.glb", raw=True)
    assert st == 200
    magic, version, length = struct.unpack_from("<III", glb, 0)
    assert magic == 0x46546C67 and version == 2 and length == len(glb)
    jlen, jtype = struct.unpack_from("<II", glb, 12)
    assert jtype == 0x4E4F534A
    doc = json.loads(glb[20:20 + jlen])
    assert [n["name"] for n in doc["nodes"]] == ["base", "boss", "hole"]
    blen, btype = struct.unpack_from("<II", glb, 20 + jlen)
    assert btype == 0x004E4942 and blen == doc["buffers"][0]["byteLength"]
    for acc in doc["accessors"]:
        view = doc["bufferViews"][acc["bufferView"]]
        assert view["byteOffset"] + view["byteLength"] <= blen
        assert view["byteLength"] == acc["count"] * 12
    hole = next(n for n in doc["nodes"] if n["name"] == "hole")
    assert hole["extras"]["additive"] is False
    # The hole's walls on the part, then its volume (the page's toggle).
    materials = [doc["materials"][p["material"]]["name"] for p in doc["meshes"][hole["mesh"]]["primitives"]]
    assert materials == ["part", "void"], materials
    lists = doc["scenes"][0]["extras"]["owner_lists"]
    assert ["base"] in [l["owners"] for l in lists]


def glb_chunks(glb):
    """A binary glTF's JSON document and its binary chunk."""
    jlen = struct.unpack_from("<I", glb, 12)[0]
    return json.loads(glb[20:20 + jlen]), glb[20 + jlen + 8:]


def example_scene(tmp_path, example):
    """The scene of an example served from a copy of it: its JSON document and binary chunk."""
    shutil.copy(os.path.join(SRC, "examples", example), tmp_path / "model.json")
    shutil.copytree(os.path.join(SRC, "examples", "classes"), tmp_path / "classes")
    s = Server(str(tmp_path / "model.json"))
    try:
        st, glb = s.request("GET", "/api/scene.glb", raw=True)
    finally:
        assert s.stop() == 0
    assert st == 200
    return glb_chunks(glb)


@pytest.mark.parametrize("example", ["lofted_and_swept.json", "revolved_knob.json", "heat_sink.json"])
def test_every_face_in_the_scene_shows_a_list_its_feature_is_in(tmp_path, example):
    # A feature's triangle is coloured by the owner list of a cell just
    # inside it that the feature owns; where it owns no voxel (a blend's thin
    # edge), by the list it shows most: never a list without it, never a
    # grey "no cell" wedge.
    doc, blob = example_scene(tmp_path, example)
    colour = lambda hexc: tuple(int(hexc[i:i + 2], 16) for i in (1, 3, 5))
    lists = [(colour(l["colour"]), set(l["owners"])) for l in doc["scenes"][0]["extras"]["owner_lists"]]
    checked = 0
    for node in doc["nodes"]:
        if "mesh" not in node:
            continue
        for prim in doc["meshes"][node["mesh"]]["primitives"]:
            acc = doc["accessors"][prim["attributes"]["COLOR_0"]]
            view = doc["bufferViews"][acc["bufferView"]]
            vals = struct.unpack_from("<%df" % (3 * acc["count"]), blob, view["byteOffset"])
            # A solid's faces and a void's volume show a list with the
            # feature; a void's walls on the part, the material around it.
            within = node["extras"]["additive"] or doc["materials"][prim["material"]]["name"] == "void"
            allowed = {c for c, owners in lists if (node["name"] in owners) == within}
            for t in range(0, acc["count"], 3):
                rgb = tuple(round(255 * v) for v in vals[3 * t:3 * t + 3])
                assert rgb in allowed, (node["name"], rgb)
                checked += 1
    assert checked > 100


def scene_colours(server):
    """Owner list (its features' ids joined by +) -> colour, from the scene."""
    st, glb = server.request("GET", "/api/scene.glb", raw=True)
    assert st == 200
    lists = glb_chunks(glb)[0]["scenes"][0]["extras"]["owner_lists"]
    return {"+".join(l["owners"]): l["colour"] for l in lists}


def test_owner_lists_keep_their_colour_across_edits(server):
    # Issue 29: colours follow the features, not the lists' numbering, and
    # none is near the violation red.
    before = scene_colours(server)
    hole2 = {"id": "hole2", "class": "BlindHole", "params": {"radius": 3, "depth": 5},
             "attach": {"to": "base.top", "at": [15, 15, 20]}}
    st, r = server.request("POST", "/api/ops", [{"op": "add", "feature": hole2}])
    assert st == 200 and r["committed"] == 1, r
    after = scene_colours(server)
    assert any(k not in before for k in after), (before, after)  # the edit made a new owner list
    for owners, colour in before.items():
        if owners in after:
            assert after[owners] == colour, owners
    for colour in list(before.values()) + list(after.values()):
        r_, g_, b_ = (int(colour[i:i + 2], 16) for i in (1, 3, 5))
        assert not (r_ > 150 and g_ < 90 and b_ < 90), colour  # no red owner colour
    assert len(set(after.values())) == len(after)  # distinct lists, distinct colours


def scene_triangles(doc, blob, node_name, material):
    """The node's triangles of the given material: (centroid, unit normal) each."""
    node = next(n for n in doc["nodes"] if n["name"] == node_name)
    out = []
    for prim in doc["meshes"][node["mesh"]]["primitives"]:
        if doc["materials"][prim["material"]]["name"] != material:
            continue
        read = lambda k: struct.unpack_from("<%df" % (3 * doc["accessors"][k]["count"]), blob,
                                            doc["bufferViews"][doc["accessors"][k]["bufferView"]]["byteOffset"])
        pos, nor = read(prim["attributes"]["POSITION"]), read(prim["attributes"]["NORMAL"])
        for t in range(0, len(pos) // 9):
            c = [sum(pos[9 * t + 3 * k + d] for k in range(3)) / 3 for d in range(3)]
            out.append((c, nor[9 * t:9 * t + 3]))
    return out


def test_the_scene_shows_the_part_as_made(tmp_path):
    # Issue 29: holes as holes. A 60 x 40 x 20 block with a blind hole of
    # radius 4 and depth 10 at (30, 20) in its top: the block's top is open
    # over the hole, the hole's walls face into it and its floor faces up,
    # nothing of the hole closes it at the top; its whole volume is the
    # "void" primitive (the page's toggle).
    doc, blob = example_scene(tmp_path, "blind_hole.json")
    h = 0.5
    radial = lambda c: ((c[0] - 30) ** 2 + (c[1] - 20) ** 2) ** 0.5
    block = scene_triangles(doc, blob, "block", "part")
    top = [c for c, n in block if abs(c[2] - 20) < 1e-6]
    assert top and all(n[2] > 0.99 for c, n in block if abs(c[2] - 20) < 1e-6)
    assert not [c for c in top if radial(c) < 4 - 2 * h], "the block's top covers the hole"
    assert [c for c in top if radial(c) < 4 + 2 * h], "the block's top is trimmed near the rim"
    walls = scene_triangles(doc, blob, "hole", "part")
    side = [(c, n) for c, n in walls if 10 + 1e-6 < c[2] < 20 - 1e-6]
    floor = [(c, n) for c, n in walls if abs(c[2] - 10) < 1e-6]
    assert side and floor, (len(side), len(floor))
    for c, n in side:  # into the hole, towards its axis (chords within the display tolerance h / 2)
        assert abs(radial(c) - 4) < h / 2 + 1e-3 and (n[0] * (30 - c[0]) + n[1] * (20 - c[1])) > 0, (c, n)
    assert all(n[2] > 0.99 for c, n in floor)
    assert not [c for c, n in walls if c[2] > 20 - 1e-6], "the hole's cap closes it"
    void = scene_triangles(doc, blob, "hole", "void")
    assert [c for c, n in void if abs(c[2] - 20) < 1e-6], "the void's volume has its cap"
    # The hole's own cells (block + hole: no material) are seen only on its volume.
    on_part = {"+".join(l["owners"]): l["on_part"] for l in doc["scenes"][0]["extras"]["owner_lists"]}
    assert on_part == {"block": True, "block+hole": False}, on_part


def scene_parts(glb):
    """The scene's nodes, accessors and binary chunk: all of it but the revision."""
    doc, blob = glb_chunks(glb)
    return doc["nodes"], doc["accessors"], blob


def test_scene_meshes_kept_between_edits_are_the_current_ones(server):
    # The server keeps each feature's display mesh while its B-rep is
    # unchanged: after an edit the changed boss is drawn at its new height
    # (the top of its positions moves down 1 mm with it), and after undo the
    # scene is again the first one, byte for byte but for the revision.
    first = scene_parts(server.request("GET", "/api/scene.glb", raw=True)[1])
    nodes, accessors, _ = first
    boss = lambda nodes: next(n for n in nodes if n["name"] == "boss")
    top = lambda nodes, accessors: accessors[3 * boss(nodes)["mesh"]]["max"][2]  # POSITION comes first per mesh
    assert server.request("POST", "/api/ops", modify("boss", height=9))[0] == 200
    edited = scene_parts(server.request("GET", "/api/scene.glb", raw=True)[1])
    assert abs(top(*edited[:2]) - (top(nodes, accessors) - 1)) < 1e-3
    assert edited[2] != first[2]
    assert server.request("POST", "/api/undo")[0] == 200
    assert scene_parts(server.request("GET", "/api/scene.glb", raw=True)[1]) == first


def test_save(server, model_dir):
    server.request("POST", "/api/ops", modify("boss", height=9))
    st, s = server.request("POST", "/api/save")
    assert st == 200 and s["revision"] == 1
    saved = json.loads((model_dir / "saved.json").read_text())
    assert next(f for f in saved["features"] if f["id"] == "boss")["params"]["height"] == 9
    assert sorted(os.listdir(model_dir)) == ["classes", "model.json", "saved.json"]


def test_no_save_without_the_option_and_tokens(model_dir):
    s = Server(str(model_dir / "model.json"), "--token", "s3cret")
    try:
        assert s.request("GET", "/api/model")[0] == 401
        assert s.request("GET", "/api/model", headers={"Authorization": "Bearer wrong"})[0] == 401
        auth = {"Authorization": "Bearer s3cret"}
        assert s.request("GET", "/api/model", headers=auth)[0] == 200
        st, e = s.request("POST", "/api/save", headers=auth)
        assert st == 403 and "--save" in e["error"]
        assert s.request("GET", "/", raw=True)[0] == 200  # the page itself needs no token
    finally:
        assert s.stop() == 0
    assert sorted(os.listdir(model_dir)) == ["classes", "model.json"]
    r = subprocess.run([BIN, "serve", str(model_dir / "model.json"), "--host", "0.0.0.0", "--port", "0"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "--token" in r.stderr


def test_concurrent_clients_end_in_a_consistent_revision(server):
    heights = [9 + 0.1 * k for k in range(20)]
    results = [None] * len(heights)

    def client(k):
        results[k] = server.request("POST", "/api/ops", modify("boss", height=heights[k]))

    threads = [threading.Thread(target=client, args=(k,)) for k in range(len(heights))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    # Each edit was applied, or refused with 409 because another was being
    # checked (issue 29: never queued behind it); the busy ones changed nothing.
    assert all(st in (200, 409) for st, _ in results), [st for st, _ in results]
    assert all("busy" in r["error"] for st, r in results if st == 409)
    applied = [r for st, r in results if st == 200]
    assert applied
    committed = sum(r["committed"] for r in applied)
    revisions = sorted(r["revision"] for r in applied if r["committed"])
    assert revisions == list(range(1, committed + 1))  # each commit saw its own revision
    _, m = server.request("GET", "/api/model")
    assert m["revision"] == committed and committed >= 1
    # The document is that of the last commit: its height, no mixture.
    last = next(k for k, (st, r) in enumerate(results) if st == 200 and r["committed"] and r["revision"] == committed)
    boss = next(f for f in m["document"]["features"] if f["id"] == "boss")
    assert boss["params"]["height"] == pytest.approx(heights[last])
    refused = [r for r in applied if not r["committed"]]
    assert all(not r["valid"] and r["violations"] for r in refused)


def test_dropped_and_slow_clients_do_not_wedge_the_server(server):
    # A client that announces a body and disconnects half way.
    s = socket.create_connection((server.host, server.port))
    s.sendall(b"POST /api/ops HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 1000\r\n\r\n[{\"op\"")
    s.close()
    # Clients that connect and say nothing, holding their connections.
    idle = [socket.create_connection((server.host, server.port)) for _ in range(10)]
    # A client that sends its request and never reads the (large) answer.
    lazy = socket.create_connection((server.host, server.port))
    lazy.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    lazy.sendall(b"GET /api/scene.glb HTTP/1.1\r\nHost: x\r\n\r\n")
    try:
        t0 = time.time()
        st, m = server.request("GET", "/api/model")
        assert st == 200 and m["revision"] == 0
        st, r = server.request("POST", "/api/ops", modify("boss", height=9))
        assert st == 200 and r["revision"] == 1
        assert time.time() - t0 < 30
    finally:
        for c in idle:
            c.close()
        lazy.close()
    assert server.request("GET", "/api/check")[0] == 200


def test_sigint_finishes_and_exits_zero(model_dir):
    s = Server(str(model_dir / "model.json"))
    assert s.request("GET", "/api/model")[0] == 200
    s.proc.send_signal(signal.SIGINT)
    assert s.proc.wait(timeout=20) == 0
