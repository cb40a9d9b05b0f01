#!/usr/bin/env python
# SPDX-License-Identifier: GPL-2.0-or-later
"""Where the hourglass work (ALLAE) of a finished case sits: powder or substrate, and whether
the particle has failed (JC damage D = 1) at the end time, and its plastic strain then.

Usage:
  python bench/hourglass_where.py CASE_DIR [CASE_DIR ...]

CASE_DIR is a case folder of `coldspray run` or bench/numerical_dissipation.py (DIR/<study>/v0700):
its in.lammps is re-run in a scratch folder inside it (one LAMMPS process, one thread; the same
deck on one rank gives the same run) with a final write_dump of the per-particle columns of
`compute coldspray/energy` (ALLAE [J], D, plastic strain). Printed: each class's share of the
case's ALLAE, its share of the particles, and ALLAE over E0 (the initial kinetic energy, ALLKE at
t = 0 of the case's log). About the CPU time of the case itself.
"""
from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

DUMP = "where.lammpstrj"
# compute coldspray/energy columns (1-based): 4 ALLAE [J], 10 D, 11 plastic strain
COLUMNS = "id type mol c_en[4] c_en[10] c_en[11]"
# plastic strain classes: below 1e-3 a particle's pairs are elastic (spring hg) unless the partner
# yielded (HG_PLASTIC_STRAIN of the plugin)
EP_BINS = ((0.0, 1e-3), (1e-3, 0.3), (0.3, 1.0), (1.0, np.inf))


def rerun_with_dump(case: Path) -> Path:
    from coldspray.workflow.runner import lmp_command, lmp_environment
    scratch = case / "where"
    shutil.rmtree(scratch, ignore_errors=True)
    scratch.mkdir()
    deck = (case / "in.lammps").read_text()
    deck += f"\nwrite_dump      all custom {DUMP} {COLUMNS} modify sort id format float %20.15g\n"
    (scratch / "in.lammps").write_text(deck)
    subprocess.run(lmp_command(1) + ["-log", "log.lammps"], cwd=scratch, env=lmp_environment(1), check=True)
    return scratch


def read_dump(path: Path) -> np.ndarray:
    lines = path.read_text().splitlines()
    start = next(k for k, s in enumerate(lines) if s.startswith("ITEM: ATOMS")) + 1
    return np.loadtxt(lines[start:])


def substrate_types(deck: str) -> set[int]:
    m = re.search(r"^group\s+substrate\s+type\s+([\d ]+)", deck, re.M)
    if not m:
        raise SystemExit("in.lammps defines no `group substrate type ...`")
    return {int(t) for t in m.group(1).split()}


def initial_kinetic_energy(case: Path) -> float:
    from coldspray.workflow.thermo import read_log
    t = read_log(case / "log.lammps")
    return float(t["ALLKE_total"][0])


def table(case: Path, scratch: Path) -> str:
    a = read_dump(scratch / DUMP)
    sub = np.isin(a[:, 1].astype(int), list(substrate_types((case / "in.lammps").read_text())))
    ae, dmg = a[:, 3], a[:, 4]
    failed = dmg >= 1.0
    total = ae.sum()
    e0 = initial_kinetic_energy(case)
    out = [f"{case}: ALLAE {total:.4g} J/m, {total / e0:.2%} of E0",
           f"{'body':<10} {'D at end':<8} {'particles':>9} {'ALLAE share':>11} {'ALLAE/E0':>9}"]
    for body, bmask in (("powder", ~sub), ("substrate", sub)):
        for label, fmask in (("D = 1", failed), ("D < 1", ~failed)):
            m = bmask & fmask
            out.append(f"{body:<10} {label:<8} {m.mean():9.2%} {ae[m].sum() / total:11.1%} {ae[m].sum() / e0:9.2%}")
    ep = a[:, 5]
    out.append(f"{'body':<10} {'ep at end':<11} {'particles':>9} {'ALLAE share':>11} {'ALLAE/E0':>9}")
    for body, bmask in (("powder", ~sub), ("substrate", sub)):
        for lo, hi in EP_BINS:
            m = bmask & (ep >= lo) & (ep < hi)
            label = f"{lo:g}-{hi:g}" if np.isfinite(hi) else f">= {lo:g}"
            out.append(f"{body:<10} {label:<11} {m.mean():9.2%} {ae[m].sum() / total:11.1%} {ae[m].sum() / e0:9.2%}")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("cases", nargs="+", type=Path)
    args = ap.parse_args(argv)
    for case in args.cases:
        scratch = case / "where"
        if not (scratch / DUMP).is_file():
            scratch = rerun_with_dump(case)
        print(table(case, scratch))
    return 0


if __name__ == "__main__":
    sys.exit(main())
