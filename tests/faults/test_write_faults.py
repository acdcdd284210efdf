"""Writes under faults (issue: inputs that cannot break it, part 4).

Every file semform writes — `export`'s level sets, labels, boundary mesh and
EXR slices, `edit --out`'s model, `render`'s PNG, `solve --mesh`'s mesh — is
written to a temporary next to its target, synced and renamed over it. These
tests hold it to that:
- a full disk (a real small tmpfs where the machine lets us mount one, and
  an injected ENOSPC at many points of the write in any case) gives exit 2
  naming the file and the full disk, leaves the target as it was (the old
  file byte for byte, or nothing) and no temporary behind;
- SIGKILL at random points of the write itself (each write call slowed by
  the preload library) never leaves a partial file at a target: each is the
  old file or the whole new one.
Environment (from ctest): SEMFORM_BIN, SEMFORM_SOURCE_DIR, SEMFORM_FAULTS_PRELOAD.
"""

import json
import os
import random
import re
import shutil
import signal
import subprocess
import tempfile
import time
from pathlib import Path

import pytest

BIN = os.environ["SEMFORM_BIN"]
SRC = Path(os.environ["SEMFORM_SOURCE_DIR"])
PRELOAD = os.environ["SEMFORM_FAULTS_PRELOAD"]
EX = SRC / "examples"


def commands(out):
    """(name, argv, targets) of each writing command, targets relative to out."""
    return [
        ("export", [BIN, "export", str(EX / "bracket.json"), "--out", str(out / "exp"), "--slices", "z",
                    "--voxel-size", "2"], "exp"),
        ("edit --out", [BIN, "edit", str(EX / "freeform_boss.json"), str(SRC / "fuzz/seeds/ops/modify.json"),
                        "--out", str(out / "model.json"), "--no-hints", "--voxel-size", "2"], "model.json"),
        ("render", [BIN, "render", str(EX / "bracket.json"), "--out", str(out / "picture.png"),
                    "--voxel-size", "2"], "picture.png"),
        ("solve --mesh", [BIN, "solve", str(EX / "bracket.json"), "--mesh", str(out / "mesh.ply")], "mesh.ply"),
    ]


# The old contents every target starts from: another model's outputs.
def old_commands(out):
    return {
        "export": [BIN, "export", str(EX / "perforated_plate.json"), "--out", str(out / "exp"), "--voxel-size", "2"],
        "edit --out": None,  # a copy of the model itself (below)
        "render": [BIN, "render", str(EX / "perforated_plate.json"), "--out", str(out / "picture.png"),
                   "--voxel-size", "2"],
        "solve --mesh": [BIN, "solve", str(EX / "perforated_plate.json"), "--mesh", str(out / "mesh.ply")],
    }


def run(argv, env=None, check=True):
    p = subprocess.run(argv, capture_output=True, text=True, env=env)
    if check:
        assert p.returncode == 0, (argv, p.stderr)
    return p


def files(root):
    """Relative path -> bytes of every file under root (root itself when a file)."""
    root = Path(root)
    if root.is_file():
        return {root.name: root.read_bytes()}
    if not root.exists():
        return {}
    return {str(p.relative_to(root.parent)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def comparable(name, data):
    # OpenVDB writes a random UUID into each file's header (bytes 21..57).
    if name.endswith(".vdb"):
        return data[:21] + data[57:]
    # A STEP file's header holds the time it was written (to the second):
    # a whole new file written a second later than the reference is still whole.
    if name.endswith(".step"):
        return re.sub(rb"'\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d'", b"'(time)'", data, count=1)
    return data


def same(name, a, b):
    return a is not None and b is not None and comparable(name, a) == comparable(name, b)


def temporaries(folder):
    return [p for p in Path(folder).rglob("*") if ".tmp" in p.name]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The new and the old outputs of every command, made without faults."""
    base = tmp_path_factory.mktemp("reference")
    new, old = {}, {}
    for name, argv, target in commands(base / "new"):
        (base / "new").mkdir(exist_ok=True)
        run(argv)
        new[name] = files(base / "new" / target)
        assert new[name], name
    for name, argv in old_commands(base / "old").items():
        (base / "old").mkdir(exist_ok=True)
        if argv is None:
            shutil.copy(EX / "freeform_boss.json", base / "old" / "model.json")
        else:
            run(argv)
    for name, _, target in commands(base / "old"):
        old[name] = files(base / "old" / target)
    return base, new, old


def start_from_old(ref_base, out, target):
    src = ref_base / "old" / target
    if src.is_dir():
        shutil.copytree(src, out / target)
    else:
        shutil.copy(src, out / target)


def check_target(name, out, target, new, old):
    """Every file at the target is the old one or the whole new one; none is partial."""
    now = {f: d for f, d in files(out / target).items() if ".tmp" not in Path(f).name}  # counted apart
    outcome = {"old": 0, "new": 0, "absent": 0}
    for f in sorted(set(now) | set(old) | set(new)):
        data = now.get(f)
        if data is None:
            assert f not in old, f"{name}: the old {f} is gone"
            outcome["absent"] += 1
        elif same(f, data, old.get(f)):
            outcome["old"] += 1
        elif same(f, data, new.get(f)):
            outcome["new"] += 1
        else:
            pytest.fail(f"{name}: {f} is neither the old file nor the whole new one ({len(data)} bytes)")
    return outcome


def can_mount_tmpfs():
    if os.geteuid() != 0 or not shutil.which("mount"):
        return False
    d = tempfile.mkdtemp()
    try:
        ok = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", d], capture_output=True).returncode == 0
        if ok:
            subprocess.run(["umount", d], check=True)
        return ok
    finally:
        os.rmdir(d)


def fill(mnt, free):
    """Fills the file system at mnt until at most `free` bytes are left."""
    st = os.statvfs(mnt)
    size = max(st.f_bavail * st.f_frsize - free, 0)
    try:
        with open(mnt / "filler", "wb") as f:
            f.write(b"\0" * size)
    except OSError:
        pass  # full before `size`: fine


def test_full_disk_tmpfs(reference, tmp_path):
    """A real full disk: each command into a small tmpfs with no room, and with room for half its output."""
    if not can_mount_tmpfs():
        pytest.skip("no tmpfs can be mounted here (not root): the injected ENOSPC test covers it")
    ref_base, new, old = reference
    for name, argv_t, target in commands(tmp_path):
        total = sum(len(d) for d in new[name].values())
        # No room; and room for about half the output (when that is a page or more).
        for free in [0] + ([total // 2 // 4096 * 4096] if total >= 8192 else []):
            mnt = tmp_path / f"mnt-{name.split()[0]}-{free}"
            mnt.mkdir()
            subprocess.run(["mount", "-t", "tmpfs", "-o", "size=4m", "tmpfs", str(mnt)], check=True)
            try:
                fill(mnt, free)
                argv = [a.replace(str(tmp_path), str(mnt)) for a in argv_t]
                p = run(argv, check=False)
                assert p.returncode == 2, (name, free, p.returncode, p.stderr)
                assert "disk is full" in p.stderr and str(mnt) in p.stderr, (name, free, p.stderr)
                assert not temporaries(mnt), (name, free, temporaries(mnt))
                for f, data in files(mnt / target).items():
                    assert same(f, data, new[name].get(f)), f"{name}: partial {f} on the full disk"
            finally:
                subprocess.run(["umount", str(mnt)], check=True)


def test_injected_enospc(reference, tmp_path):
    """ENOSPC after 0 bytes, a few bytes, and at many points through each command's output."""
    ref_base, new, old = reference
    rng = random.Random(14)
    trials = 0
    for name, argv_t, target in commands(tmp_path / "x"):
        total = sum(len(d) for d in new[name].values())
        points = sorted({0, 1, 100, total // 2, max(total - 1, 0)} | {rng.randrange(total) for _ in range(6)})
        for budget in points:
            out = tmp_path / f"{name.split()[0]}-{budget}"
            out.mkdir()
            start_from_old(ref_base, out, target)
            argv = [a.replace(str(tmp_path / "x"), str(out)) for a in argv_t]
            env = dict(os.environ, LD_PRELOAD=PRELOAD, SEMFORM_FAULT_ENOSPC_AFTER=str(budget))
            p = run(argv, env=env, check=False)
            trials += 1
            assert p.returncode == 2, (name, budget, p.returncode, p.stderr)
            assert "disk is full" in p.stderr, (name, budget, p.stderr)
            assert not temporaries(out), (name, budget, temporaries(out))
            # Files written before the disk filled are whole new ones; the rest are old.
            check_target(name, out, target, new[name], old[name])
    assert trials >= 40


def test_sigkill_during_write(reference, tmp_path):
    """SIGKILL at random points of the (slowed) write: every target file is old or whole, never partial."""
    ref_base, new, old = reference
    rng = random.Random(2026)
    # Per command, short writes and a delay per write that make the write
    # itself take a few tenths of a second (export writes MBs, edit a KiB).
    faults_of = {
        "export": {"SEMFORM_FAULT_WRITE_CHUNK": "4096", "SEMFORM_FAULT_WRITE_DELAY_US": "3000"},
        "edit --out": {"SEMFORM_FAULT_WRITE_CHUNK": "64", "SEMFORM_FAULT_WRITE_DELAY_US": "20000"},
        "render": {"SEMFORM_FAULT_WRITE_CHUNK": "512", "SEMFORM_FAULT_WRITE_DELAY_US": "15000"},
        "solve --mesh": {"SEMFORM_FAULT_WRITE_CHUNK": "1024", "SEMFORM_FAULT_WRITE_DELAY_US": "10000"},
    }
    summary = {}
    for name, argv_t, target in commands(tmp_path / "x"):
        env = dict(os.environ, LD_PRELOAD=PRELOAD, **faults_of[name])
        # How long the command takes with and without the slowed writes: the
        # difference is the write itself, where the kills land.
        timing = {}
        for label, e in (("fast", None), ("slow", env)):
            out = tmp_path / f"time-{label}-{name.split()[0]}"
            out.mkdir()
            argv = [a.replace(str(tmp_path / "x"), str(out)) for a in argv_t]
            t0 = time.monotonic()
            run(argv, env=e)
            timing[label] = time.monotonic() - t0
        lo = 0.8 * timing["fast"]
        hi = max(timing["slow"], lo + 0.05)
        counts = {"old": 0, "new": 0, "absent": 0, "killed": 0, "finished": 0, "temporaries": 0}
        for k in range(12):
            out = tmp_path / f"kill-{name.split()[0]}-{k}"
            out.mkdir()
            start_from_old(ref_base, out, target)
            argv = [a.replace(str(tmp_path / "x"), str(out)) for a in argv_t]
            p = subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            time.sleep(rng.uniform(lo, hi))
            p.send_signal(signal.SIGKILL)
            rc = p.wait()
            counts["killed" if rc == -signal.SIGKILL else "finished"] += 1
            for key, v in check_target(name, out, target, new[name], old[name]).items():
                counts[key] += v
            counts["temporaries"] += len(temporaries(out))
            if rc == 0:
                assert not temporaries(out), (name, temporaries(out))
        summary[name] = counts
        assert counts["killed"] >= 4, (name, counts, timing)
    print("\nSIGKILL trials (per command: runs killed / finished; target files old / new / absent; temporaries left):")
    for name, c in summary.items():
        print(f"  {name}: {c['killed']} / {c['finished']}; {c['old']} / {c['new']} / {c['absent']}; {c['temporaries']}")
    out = os.environ.get("SEMFORM_FAULTS_SUMMARY")
    if out:
        Path(out).write_text(json.dumps(summary, indent=2))
