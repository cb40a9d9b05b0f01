#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-2.0-or-later
"""Single-case MPI: one 3D seed case on 1 rank against 2 ranks (mpich wheel's mpiexec).

    python bench/mpi_speedup.py [--velocity 700] [--end-time 20e-9] [--repeats 5]

Prints median wall times, the speed-up (issue 15 item 2: >= 1.85 on 2 cores) as the ratio of the medians
and as the median of the ratios of back-to-back 1-rank / 2-rank runs, and the end-state energy
difference (target within 0.5 %).
"""
import argparse
import dataclasses
import tempfile
from pathlib import Path

from _common import atoms_and_steps, median, run_lmp

from coldspray import lammps_inputs
from coldspray.workflow.config import load_study
from coldspray.workflow.deck import build_deck
from coldspray.workflow.results import case_from_table
from coldspray.workflow.thermo import read_log


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--study", default="seed-3d")
    ap.add_argument("--velocity", type=float, default=700.0)
    ap.add_argument("--end-time", type=float, default=20e-9)
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    study = dataclasses.replace(load_study(lammps_inputs.studies()[a.study]), end_time=a.end_time)
    text = build_deck(study, a.velocity).render()
    times, final = {1: [], 2: []}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(a.repeats):
            for np in times:
                folder = Path(tmp) / f"np{np}-{i}"
                folder.mkdir()
                (folder / "in.lammps").write_text(text)
                times[np].append(run_lmp(folder, np)[0])
                case = case_from_table(read_log(folder / "log.lammps"), velocity=a.velocity, dimension=study.dimension)
                final[np] = case
                atoms, steps = atoms_and_steps(folder / "log.lammps")
    m1, m2 = median(times[1]), median(times[2])
    print(f"{a.study} at {a.velocity:g} m/s to {a.end_time:g} s: {atoms} SPH particles, {steps} steps")
    print(f"  1 rank:  median {m1:.2f} s  runs {[round(x, 2) for x in times[1]]}")
    print(f"  2 ranks: median {m2:.2f} s  runs {[round(x, 2) for x in times[2]]}")
    # the machine's speed drifts between minutes (shared host): the ratio of each 1-rank run to
    # the 2-rank run right after it cancels most of that drift
    paired = [t1 / t2 for t1, t2 in zip(times[1], times[2])]
    print(f"  speed-up {m1 / m2:.2f} (ratio of medians); paired runs {[round(x, 2) for x in paired]}, "
          f"median {median(paired):.2f} (issue 15 item 2: >= 1.85)")
    # stock smd/adjust_dt picks slightly different steps on 2 ranks, so the runs end at slightly
    # different times: compare at the same physical time (the earlier of the two end times)
    t_end = min(final[1].time[-1], final[2].time[-1])
    print(f"  end times {final[1].time[-1]:.6e} s (1 rank) and {final[2].time[-1]:.6e} s (2 ranks); "
          f"compared at {t_end:.6e} s")
    import numpy as _np
    for ch in ("ALLKE", "ALLIE", "ALLSE", "ETOTAL"):
        v1 = _np.interp(t_end, final[1].time, final[1].energy["total"][ch])
        v2 = _np.interp(t_end, final[2].time, final[2].energy["total"][ch])
        print(f"  {ch}: 1 rank {v1:.6e}, 2 ranks {v2:.6e}, difference {100 * abs(v2 - v1) / abs(v1):.3f} %")


if __name__ == "__main__":
    main()
