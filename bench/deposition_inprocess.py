#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-2.0-or-later
"""One deposition run in this process, for side-by-side comparisons of two checkouts.

    python bench/deposition_inprocess.py [--particles 20000] [--study seed-blend]

Prints the run's CPU and wall time [s], LAMMPS' loop time [s] (the "Loop time" lines of
log.lammps summed: wall time inside LAMMPS' runs), checks, neighbour builds, contacts, late
contacts, splats, atoms left in LAMMPS, DE, and md5 sums of the fates and splat positions (equal
sums: the same computation to the bit). Run it alternately with two venvs on one seed.
"""
import argparse
import hashlib
import tempfile
from pathlib import Path

import numpy as np

from coldspray import api
from coldspray.workflow.deposition_runner import COATING, run_deposition


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--study", default="seed-blend")
    ap.add_argument("--particles", type=int, default=20000)
    a = ap.parse_args()
    study = api.load_deposition(a.study, particles=a.particles)
    table = api.study_outcome_table(study)
    with tempfile.TemporaryDirectory() as tmp:
        r = run_deposition(study, table, Path(tmp), progress=False, isolate=False)
        log = (Path(tmp) / "log.lammps").read_text()
    loop = sum(float(line.split()[3]) for line in log.splitlines() if line.startswith("Loop time of"))
    de = r.feed.mass[r.fate == COATING].sum() / r.feed.mass.sum()
    md5 = lambda arr: hashlib.md5(np.ascontiguousarray(arr).tobytes()).hexdigest()[:10]  # noqa: E731
    print(f"{a.particles} particles: {r.cpu_time:.1f} s CPU, {r.wall_time:.1f} s wall, LAMMPS loop "
          f"{loop:.1f} s; {r.checks} checks, {r.neighbour_builds} builds, {r.contacts} contacts, "
          f"{r.late_contacts} late; {int(np.sum(r.fate == COATING))} splats, "
          f"{int(r.series['in_lammps'][-1])} atoms left in LAMMPS; DE {de:.4f}; md5 fate "
          f"{md5(r.fate)} position {md5(np.nan_to_num(r.position))}")


if __name__ == "__main__":
    main()
