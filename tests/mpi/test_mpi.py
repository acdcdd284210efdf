"""Samples spread over MPI ranks (CLI.md §sweep): `semform sweep` and
`validate-class` under `mpirun -np 1, 2, 4` (oversubscribed on a 2-core
machine) give the answer of one process, sample for sample; errors are
named once; a process that cannot spread says so.

Run by ctest (tests/CMakeLists.txt) when the build has the MPI plugin:
    SEMFORM_BIN=build/apps/semform /usr/bin/python3 -m pytest tests/mpi
"""

import json
import os
import subprocess

import pytest

SRC = os.environ.get("SEMFORM_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
BIN = os.environ.get("SEMFORM_BIN", os.path.join(SRC, "build", "apps", "semform"))
EXAMPLES = os.path.join(SRC, "examples")
BLIND = os.path.join(EXAMPLES, "blind_hole.json")
DEPTHS = os.path.join(EXAMPLES, "sweeps", "blind_hole_depths.json")

# OpenMPI as root (CI) and more ranks than cores, as OpenMPI documents it;
# no single-copy shared-memory mechanism (containers often forbid ptrace).
MPI_ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1", OMPI_MCA_btl_vader_single_copy_mechanism="none")


def run(args, ranks=None, env=None, timeout=300):
    cmd = ([] if ranks is None else ["mpirun", "-np", str(ranks)]) + args
    return subprocess.run(cmd, capture_output=True, text=True, env=env or MPI_ENV, timeout=timeout)


def answer(args, ranks=None):
    r = run([BIN, *args, "--json"], ranks)
    assert r.returncode in (0, 1), r.stderr
    return json.loads(r.stdout)


def strip(a):
    """The answer without its timings (the one thing that differs between runs)."""
    return {**a, "samples": [{k: v for k, v in s.items() if k != "seconds"} for s in a["samples"]]}


def write(tmp_path, name, doc):
    p = tmp_path / name
    p.write_text(json.dumps(doc))
    return str(p)


@pytest.mark.parametrize("ranks", [1, 2, 4])
def test_blind_hole_depths_are_the_same_whatever_the_ranks(ranks):
    alone = answer(["sweep", BLIND, DEPTHS])
    assert [s["valid"] for s in alone["samples"]] == [s["params"]["hole.depth"] < 20 for s in alone["samples"]]
    assert strip(answer(["sweep", BLIND, DEPTHS], ranks)) == strip(alone)


def test_a_random_sweep_of_three_parameters_is_the_same_on_four_ranks(tmp_path):
    spec = write(tmp_path, "random.json", {
        "parameters": {"boss.height": {"range": [4, 30]}, "hole.depth": {"values": [6, 14, 40]},
                       "hole.radius": {"range": [1, 6]}},
        "method": "random", "samples": 30, "seed": 7})
    boss = os.path.join(EXAMPLES, "freeform_boss.json")
    alone = answer(["sweep", boss, spec])
    valid = [s["valid"] for s in alone["samples"]]
    assert any(valid) and not all(valid)  # both answers occur: the comparison can fail either way
    assert strip(answer(["sweep", boss, spec, "--threads", "1"], 4)) == strip(alone)


def test_validate_class_is_the_same_on_two_ranks():
    lib = os.path.join(EXAMPLES, "classes", "standard.json")
    args = ["validate-class", lib, "FreeformBoss", "--samples", "24", "--seed", "3"]
    assert answer(args, 2) == answer(args)


def test_the_answer_file_is_written_once_by_rank_zero(tmp_path):
    out = tmp_path / "answer.json"
    r = run([BIN, "sweep", BLIND, DEPTHS, "--out", str(out)], 2)
    assert r.returncode == 0, r.stderr
    assert r.stdout.count("samples valid") == 1  # the text account, once
    assert strip(json.loads(out.read_text())) == strip(answer(["sweep", BLIND, DEPTHS]))


def test_a_bad_sweep_is_named_once(tmp_path):
    spec = write(tmp_path, "bad.json", {"parameters": {"hole.dpeth": {"values": [3]}}})
    r = run([BIN, "sweep", BLIND, spec], 2)
    assert r.returncode != 0
    assert r.stderr.count("bad.json#/parameters/hole.dpeth") == 1, r.stderr
    assert "did you mean 'depth'" in r.stderr


def test_without_the_plugin_one_rank_runs_and_several_are_refused():
    env = dict(MPI_ENV, SEMFORM_MPI_PLUGIN="/nonexistent/libsemform_mpi.so")
    r = run([BIN, "sweep", BLIND, DEPTHS, "--json"], 1, env)
    assert r.returncode == 0, r.stderr
    assert strip(json.loads(r.stdout)) == strip(answer(["sweep", BLIND, DEPTHS]))
    r = run([BIN, "sweep", BLIND, DEPTHS], 2, env)
    assert r.returncode == 2
    assert r.stderr.count("cannot be spread") == 1, r.stderr
    assert "libsemform_mpi.so" in r.stderr and "run it without mpirun" in r.stderr


def test_the_mpi4py_example_gives_the_clis_answer():
    pytest.importorskip("mpi4py")
    env = dict(MPI_ENV, PYTHONPATH=os.environ.get("SEMFORM_PYTHON_DIR", os.path.join(SRC, "build", "python")))
    r = run(["/usr/bin/python3", os.path.join(EXAMPLES, "mpi4py_sweep.py"), BLIND, DEPTHS], 2, env)
    assert r.returncode == 0, r.stderr
    assert strip(json.loads(r.stdout)) == strip(answer(["sweep", BLIND, DEPTHS]))


@pytest.mark.parametrize("ranks", [2, 4])
def test_every_rank_takes_a_share_and_no_sample_is_computed_twice(ranks):
    r = run([BIN, "sweep", BLIND, DEPTHS, "--json"], ranks, dict(MPI_ENV, SEMFORM_MPI_TRACE="1"))
    assert r.returncode == 0, r.stderr
    counts = {}
    for line in r.stderr.splitlines():
        if " computed " in line:  # "semform: rank R of K computed N samples in C chunks"
            w = line.split()
            counts[int(w[2])] = int(w[6])
    assert sorted(counts) == list(range(ranks)), r.stderr
    assert sum(counts.values()) == 24
    assert all(n > 0 for n in counts.values()), counts
