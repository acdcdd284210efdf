"""The memory budget holds (issue: inputs that cannot break it, part 3).

Models at shrinking voxel sizes under `--memory 1024`: every run of `cells`,
`check`, `render` and `export` is either refused up front (exit 2 naming the
voxel size, the estimate and the budget, having used little memory) or
stays within the budget — the peak RSS measured from outside the process
(wait4). Prints the table voxel size → estimate → measured peak.
"""

import json
import os
import re
import subprocess
from pathlib import Path

BIN = os.environ["SEMFORM_BIN"]
SRC = Path(os.environ["SEMFORM_SOURCE_DIR"])
BUDGET_MIB = 1024
MODELS = ["bracket.json", "perforated_plate.json", "lofted_and_swept.json"]
SIZES = [0.3, 0.2, 0.15, 0.1, 0.07, 0.05, 0.03]


def argv(cmd, model, h, out, memory):
    a = [BIN, cmd, str(SRC / "examples" / model), "--voxel-size", str(h), "--memory", str(memory), "--quiet"]
    if cmd == "export":
        a += ["--out", str(out / "export")]
    if cmd == "render":
        a += ["--out", str(out / "picture.png")]
    return a


def peak_run(args):
    """(exit code, stderr, peak RSS in MiB) of one run."""
    p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    err = p.stderr.read()
    _, status, usage = os.wait4(p.pid, 0)
    p.returncode = os.waitstatus_to_exitcode(status)
    return p.returncode, err, usage.ru_maxrss / 1024.0


def estimate(cmd, model, h, out):
    """The pre-flight's estimate in MiB (from a refusal under a 1 MiB budget)."""
    rc, err, _ = peak_run(argv(cmd, model, h, out, 1))
    assert rc == 2, (cmd, model, h, err)
    m = re.search(r"need about (\d+) MiB", err)
    assert m, err
    return int(m.group(1))


def test_every_run_is_refused_up_front_or_stays_within_the_budget(tmp_path):
    rows = []
    for model in MODELS:
        for cmd in ("cells", "check", "render", "export"):
            refused_at = None
            for h in SIZES:
                if refused_at is not None:
                    break  # finer sizes need more
                est = estimate(cmd, model, h, tmp_path)
                rc, err, peak = peak_run(argv(cmd, model, h, tmp_path, BUDGET_MIB))
                if rc == 2 and "budget" in err:
                    assert "voxel size" in err and "--voxel-size" in err and "MiB" in err, err
                    assert peak < 256, (model, cmd, h, peak, "refused only after allocating")
                    assert est > BUDGET_MIB, (model, cmd, h, est)
                    refused_at = h
                    rows.append((model, cmd, h, est, None))
                    continue
                assert rc in (0, 1), (model, cmd, h, rc, err)
                assert peak <= BUDGET_MIB, (model, cmd, h, est, peak)
                assert peak <= est, (model, cmd, h, "the estimate is below the measured peak", est, peak)
                rows.append((model, cmd, h, est, peak))
            assert refused_at is not None, (model, cmd, "never refused under the budget")
    print(f"\nmemory budget {BUDGET_MIB} MiB: model, command, voxel size, estimate MiB, measured peak MiB")
    for model, cmd, h, est, peak in rows:
        print(f"  {model} {cmd} {h}: {est} -> {'refused' if peak is None else f'{peak:.0f}'}")
    out = os.environ.get("SEMFORM_BUDGET_TABLE")
    if out:
        Path(out).write_text(json.dumps(rows, indent=1))
