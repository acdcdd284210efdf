"""`semform mesh` (CLI.md, issue 27): the volume mesh read back by Gmsh's own
Python API (python3-gmsh) and by meshio (python3-meshio), its volumes against
closed forms and its patch areas against the exact face areas.

Tolerances: subdomain volumes and patch areas within 1 % of the exact values
(the issue's target) and within the error the report states; the report's
own sums equal what the readers compute from the files to 1e-9 relative.
"""
import json
import math
import os
import subprocess

import gmsh
import meshio
import numpy as np
import pytest

BIN = os.environ["SEMFORM_BIN"]
SRC = os.environ["SEMFORM_SOURCE_DIR"]
STANDARD = os.path.join(SRC, "examples", "classes", "standard.json")

R = 3.0  # the crossing rods' radius
L = 20.0  # and length

POCKETED = {
    "semform": 1, "units": "mm", "include": [STANDARD],
    "sampling": {"voxel_size": 0.5},
    "features": [
        {"id": "block", "class": "Block", "params": {"length": 30, "width": 20, "height": 10},
         "placement": {"origin": [0, 0, 0], "rotation": [0, 0, 0]}},
        {"id": "hole", "class": "BlindHole", "params": {"radius": 4, "depth": 5},
         "attach": {"to": "block.top", "at": [15, 10, 10]}},
    ],
}
POCKETED_VOLUME = 30 * 20 * 10 - math.pi * 16 * 5
POCKETED_AREAS = {
    "block.bottom": 600.0, "block.top": 600 - math.pi * 16, "block.side": 2 * (30 + 20) * 10,
    "hole.bottom": math.pi * 16, "hole.side": 2 * math.pi * 4 * 5,
}

# Two equal rods crossing at right angles: the cell they share is a
# Steinmetz solid, 16 r^3 / 3.
STEINMETZ = {
    "semform": 1, "units": "mm", "include": [STANDARD],
    "sampling": {"voxel_size": 0.25},
    "features": [
        {"id": "rx", "class": "CylindricalBoss", "params": {"radius": R, "height": L},
         "placement": {"origin": [-L / 2, 0, 0], "rotation": [0, 90, 0]}},
        {"id": "ry", "class": "CylindricalBoss", "params": {"radius": R, "height": L},
         "placement": {"origin": [0, -L / 2, 0], "rotation": [-90, 0, 0]}},
    ],
}
STEINMETZ_SHARED = 16 * R ** 3 / 3
ROD_VOLUME = math.pi * R * R * L
ROD_AREAS = {"side": 2 * math.pi * R * L, "top": math.pi * R * R, "bottom": math.pi * R * R}


def mesh(tmp_path, model, out, *args):
    path = tmp_path / "model.json"
    path.write_text(json.dumps(model))
    r = subprocess.run([BIN, "mesh", str(path), "--out", str(tmp_path / out), "--json", *args],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


@pytest.fixture(scope="module")
def pocketed(tmp_path_factory):
    d = tmp_path_factory.mktemp("pocketed")
    return d, mesh(d, POCKETED, "part.msh", "--size", "1.5")


@pytest.fixture(scope="module")
def steinmetz(tmp_path_factory):
    d = tmp_path_factory.mktemp("steinmetz")
    return d, mesh(d, STEINMETZ, "rods.vtu", "--size", "1")


def tet_volumes(points, tets):
    a, b, c, d = (points[tets[:, k]] for k in range(4))
    return np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a) / 6


def tri_areas(points, tris):
    a, b, c = (points[tris[:, k]] for k in range(3))
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)


def test_pocketed_block_report_matches_the_closed_forms(pocketed):
    _, rep = pocketed
    assert [s["owners"] for s in rep["subdomains"]] == [["block"]]
    s = rep["subdomains"][0]
    assert abs(s["volume"] - POCKETED_VOLUME) <= 0.01 * POCKETED_VOLUME
    assert abs(s["volume"] - POCKETED_VOLUME) <= s["volume_error"]
    areas = {p["name"]: p for p in rep["patches"]}
    assert set(areas) == set(POCKETED_AREAS)
    for name, exact in POCKETED_AREAS.items():
        assert abs(areas[name]["area"] - exact) <= 0.01 * exact, name
        assert abs(areas[name]["area"] - exact) <= areas[name]["area_error"], name
    q = rep["quality"]
    assert q["min_dihedral_angle"] >= 5
    assert 0 < q["max_radius_edge_ratio"] < 10
    assert rep["interfaces"] == []


def test_gmsh_reads_the_physical_groups_and_their_measures(pocketed):
    d, rep = pocketed
    gmsh.initialize(["-noenv"])
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(str(d / "part.msh"))
        groups = {gmsh.model.getPhysicalName(dim, tag): (dim, tag) for dim, tag in gmsh.model.getPhysicalGroups()}
        assert set(groups) == {"cell:block"} | set(POCKETED_AREAS)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        points = np.zeros((int(tags.max()) + 1, 3))
        points[tags.astype(int)] = coords.reshape(-1, 3)
        def elements(name, etype):
            dim, tag = groups[name]
            out = []
            for e in gmsh.model.getEntitiesForPhysicalGroup(dim, tag):
                types, _, nodes = gmsh.model.mesh.getElements(dim, e)
                for t, n in zip(types, nodes):
                    assert t == etype
                    out.append(n.astype(int).reshape(-1, 4 if etype == 4 else 3))
            return np.concatenate(out)
        tets = elements("cell:block", 4)
        vols = tet_volumes(points, tets)
        assert (vols > 0).all()  # positively oriented
        assert len(tets) == rep["tetrahedra"]
        assert vols.sum() == pytest.approx(rep["subdomains"][0]["volume"], rel=1e-9)
        for p in rep["patches"]:
            tris = elements(p["name"], 2)
            assert len(tris) == p["triangles"]
            assert tri_areas(points, tris).sum() == pytest.approx(p["area"], rel=1e-9)
        # The boundary triangles face out of the material: their signed
        # volumes (the divergence theorem) add up to the tetrahedra's.
        allt = np.concatenate([elements(n, 2) for n in POCKETED_AREAS])
        a, b, c = (points[allt[:, k]] for k in range(3))
        assert np.einsum("ij,ij->i", np.cross(a, b), c).sum() / 6 == pytest.approx(vols.sum(), rel=1e-9)
    finally:
        gmsh.finalize()


def test_meshio_reads_the_gmsh_file(pocketed):
    d, rep = pocketed
    m = meshio.read(d / "part.msh")
    tets = m.cells_dict["tetra"]
    assert tet_volumes(m.points, tets).sum() == pytest.approx(rep["subdomains"][0]["volume"], rel=1e-9)
    assert len(m.cells_dict["triangle"]) == rep["triangles"]


def test_steinmetz_cells_and_interfaces(steinmetz):
    d, rep = steinmetz
    # Each rod outside the other is two cells (one each side).
    cells = {}
    for s in rep["subdomains"]:
        c = cells.setdefault("+".join(s["owners"]), {"volume": 0, "volume_error": 0, "pieces": 0})
        c["volume"] += s["volume"]
        c["volume_error"] += s["volume_error"]
        c["pieces"] += 1
    assert {k: c["pieces"] for k, c in cells.items()} == {"rx": 2, "ry": 2, "rx+ry": 1}
    shared = cells["rx+ry"]["volume"]
    assert abs(shared - STEINMETZ_SHARED) <= 0.01 * STEINMETZ_SHARED
    assert abs(shared - STEINMETZ_SHARED) <= cells["rx+ry"]["volume_error"]
    for rod in ("rx", "ry"):
        only = ROD_VOLUME - STEINMETZ_SHARED
        assert abs(cells[rod]["volume"] - only) <= 0.01 * only, rod
        assert abs(cells[rod]["volume"] - only) <= cells[rod]["volume_error"], rod
    areas = {p["name"]: p["area"] for p in rep["patches"]}
    for rod in ("rx", "ry"):
        for face, exact in ROD_AREAS.items():
            assert abs(areas[f"{rod}.{face}"] - exact) <= 0.01 * exact, (rod, face)
    # Each rod's side inside the other is an interface: between the shared
    # cell and each of the four pieces (two pieces of different rods meet
    # only along the crossing curve: at most a sliver of triangles there).
    shared_id = next(s["cell"] for s in rep["subdomains"] if len(s["owners"]) == 2)
    big = [i for i in rep["interfaces"] if i["area"] > 1]
    assert len(big) == 4 and all(shared_id in i["cells"] for i in big)
    assert sum(i["area"] for i in rep["interfaces"]) - sum(i["area"] for i in big) < 0.01 * sum(i["area"] for i in big)
    # Equal rods' surfaces are tangent where their creases cross (0, 0, ±r):
    # the tetrahedra there are flat; a degenerate one would be 0.
    assert rep["quality"]["min_dihedral_angle"] > 1


def test_meshio_reads_the_vtu_cell_data(steinmetz):
    d, rep = steinmetz
    m = meshio.read(d / "rods.vtu")
    names = bytes(m.field_data["face_names"]).decode().split("\n")[:-1]
    lists = bytes(m.field_data["owner_lists"]).decode().split("\n")[:-1]
    assert sorted(names) == sorted(p["name"] for p in rep["patches"])
    cell = m.cell_data_dict["cell"]
    owners = m.cell_data_dict["owners"]
    face = m.cell_data_dict["face"]
    vols = tet_volumes(m.points, m.cells_dict["tetra"])
    assert (face["tetra"] == -1).all()
    for s in rep["subdomains"]:
        sel = cell["tetra"] == s["cell"]
        assert vols[sel].sum() == pytest.approx(s["volume"], rel=1e-9)
        assert {lists[o] for o in owners["tetra"][sel]} == {"+".join(s["owners"])}
    areas = tri_areas(m.points, m.cells_dict["triangle"])
    for p in rep["patches"]:
        sel = face["triangle"] == names.index(p["name"])
        assert areas[sel].sum() == pytest.approx(p["area"], rel=1e-9)


def test_the_same_mesh_whatever_the_thread_count(tmp_path):
    one = mesh(tmp_path, POCKETED, "one.msh", "--size", "3", "--threads", "1")
    two = mesh(tmp_path, POCKETED, "two.msh", "--size", "3", "--threads", "2")
    one.pop("mesh"), two.pop("mesh")
    assert one == two
    assert (tmp_path / "one.msh").read_bytes() == (tmp_path / "two.msh").read_bytes()


@pytest.mark.parametrize("args, message", [
    (["--size", "-1"], "--size"),
    (["--min-angle", "45"], "min_angle"),
    (["--min-angle", "0"], "--min-angle"),
])
def test_bad_options_are_refused(tmp_path, args, message):
    path = tmp_path / "model.json"
    path.write_text(json.dumps(POCKETED))
    r = subprocess.run([BIN, "mesh", str(path), "--out", str(tmp_path / "x.msh"), *args],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert message in r.stderr
    assert not (tmp_path / "x.msh").exists()


def test_an_unknown_extension_is_refused_before_meshing(tmp_path):
    path = tmp_path / "model.json"
    path.write_text(json.dumps(POCKETED))
    r = subprocess.run([BIN, "mesh", str(path), "--out", str(tmp_path / "x.stl")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert "x.stl" in r.stderr and ".msh" in r.stderr


@pytest.mark.parametrize("name", ["freeform_boss.json", "lofted_and_swept.json"])
def test_freeform_examples_mesh(tmp_path, name):
    # freeform_boss: a crease traced twice between the same two corners once
    # stalled CGAL's edge protection (it never ended); lofted_and_swept: 55
    # cells of crossing freeform features.
    r = subprocess.run([BIN, "mesh", os.path.join(SRC, "examples", name), "--size", "3",
                        "--out", str(tmp_path / "m.msh"), "--json"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert rep["subdomains"] and all(s["volume"] > 0 for s in rep["subdomains"])
    assert all(p["name"] != "unnamed" for p in rep["patches"])
    assert rep["quality"]["min_dihedral_angle"] > 1
