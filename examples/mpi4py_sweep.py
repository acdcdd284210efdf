#!/usr/bin/env python3
"""A sweep spread over MPI ranks from Python, with mpi4py (Debian's
python3-mpi4py): each rank evaluates its share of the samples in one
semform session, rank 0 gathers them and prints the answer `semform sweep
--json` prints. The CLI does the same itself, with dynamic scheduling:
`mpirun -np 4 semform sweep MODEL SWEEP.json`.

    mpirun -np 4 python3 examples/mpi4py_sweep.py examples/blind_hole.json \\
        examples/sweeps/blind_hole_depths.json

(with PYTHONPATH naming the semform package: build/python in a build tree).
"""

import json
import sys

from mpi4py import MPI

import semform


def main(model_path, sweep_path):
    comm = MPI.COMM_WORLD
    rank, size = comm.Get_rank(), comm.Get_size()
    model = semform.Model.load(model_path)
    with open(sweep_path) as f:
        spec = json.load(f)
    n = model.sweep_size(spec)
    mine = list(range(rank, n, size))  # round robin: neighbouring samples on every rank
    part = model.sweep(spec, indices=mine)["samples"] if mine else []
    parts = comm.gather(part, root=0)
    if rank == 0:
        samples = sorted((s for p in parts for s in p), key=lambda s: s["index"])
        valid = sum(1 for s in samples if s["valid"])
        json.dump({"samples": samples, "valid_fraction": valid / len(samples)}, sys.stdout, indent=2)
        sys.stdout.write("\n")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: mpirun -np K python3 mpi4py_sweep.py MODEL SWEEP.json")
    main(sys.argv[1], sys.argv[2])
