#!/usr/bin/env python
# SPDX-License-Identifier: GPL-2.0-or-later
"""How much of the impact energy the numerics take: a table per study and velocity.

Usage:
  python bench/numerical_dissipation.py [STUDY ...] [-v 700 -v 1100] [--end-time 30e-9]
         [--set timestep_safety=0.05 ...] [--out DIR] [-j 2]
  python bench/numerical_dissipation.py --analyse DIR [DIR ...]   (folders of `coldspray run`)

STUDY is a shipped study name or a TOML file (default seed-2d). Each study runs into
DIR/<study>[-<set>] (default DIR /tmp/numdiss) and is resumed there like `coldspray run`.
`--set key=value` overrides a [numerics] or [substrate] key (e.g. for a sensitivity run).

Columns, all at the end time unless stated:
  ALLVD/E0, ALLAE/E0   artificial viscosity and hourglass work over the initial kinetic energy
  ALLAE/ALLIE          hourglass work over the internal energy (analysis.energy.internal_energy)
  failed/E0            the part of ALLVD + ALLAE held by SPH particles failed (JC D = 1) by the end
                       (ALLVDF + ALLAEF; "-" for runs made before those channels existed)
  balance              max |ETOTAL(t) - ETOTAL(0)| / ETOTAL(0) over the run
  R end                ALLSE / (ALLPD + ALLFD), total, at the end time
  R mean10             the mean of R(t) over the last 10 ns (uniform in time)
  Tmax                 hottest particle over the run [K] (TMAX)
  e                    restitution [1]: centre-of-mass velocity away from the target at the end
                       over towards it at the start (analysis.restitution; the mean over the
                       particles when there are several)
  de5                  e's change over the last 5 ns (analysis.restitution.restitution_drift):
                       far from 0 while the rebound is still under way at the end time
"""
from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import apply_sets  # noqa: E402

LAST = 10e-9  # s, window of the time-averaged R


def study_with(name: str, velocities, end_time, sets: list[str]):
    from coldspray import lammps_inputs
    from coldspray.workflow.config import load_study
    path = Path(name) if (name.endswith(".toml") or Path(name).exists()) else lammps_inputs.studies()[name]
    study = apply_sets(load_study(path), sets)
    if velocities:
        study = study.with_velocities(velocities)
    if end_time:
        study = dataclasses.replace(study, end_time=float(end_time))
    return study


def _peak_temperature(folder: Path, v: float) -> float:
    """Hottest particle over the run [K], from the case's log.lammps (TMAX_total is not stored
    in study.h5)."""
    from coldspray.workflow.store import case_key
    from coldspray.workflow.thermo import read_log
    log = Path(folder) / case_key(v) / "log.lammps"
    if not log.is_file():
        return float("nan")
    t = read_log(log)
    return float(np.max(t["TMAX_total"])) if "TMAX_total" in t else float("nan")


def rows_of(folder: Path) -> list[dict]:
    from coldspray.analysis.energy import hourglass_ratio, numerical_share_failed
    from coldspray.analysis.restitution import restitution, restitution_drift
    from coldspray.analysis.sources import load
    res = load(folder)
    rows = []
    for c in sorted(res.cases, key=lambda c: c.velocity):
        if c.status != "ok" or "total" not in c.energy:
            rows.append(dict(study=res.name, v=c.velocity, status=c.status, cause=c.cause))
            continue
        e = c.energy["total"]
        e0 = float(e["ALLKE"][0])
        bond = e["ALLPD"] + e["ALLFD"]
        with np.errstate(divide="ignore", invalid="ignore"):
            r_t = np.where(bond > 0, e["ALLSE"] / bond, np.nan)
        t = c.time
        late = t >= t[-1] - LAST
        r_late = r_t[late]
        if late.sum() > 1:
            tt = t[late]
            r_mean = float(np.trapezoid(r_late, tt) / (tt[-1] - tt[0]))
        else:
            r_mean = float(r_late[-1])
        rows.append(dict(
            study=res.name, v=c.velocity, status="ok",
            vd=float(e["ALLVD"][-1]) / e0, ae=float(e["ALLAE"][-1]) / e0,
            ae_ie=hourglass_ratio(c),
            failed=numerical_share_failed(c),
            pd=float(e["ALLPD"][-1]) / e0, fd=float(e["ALLFD"][-1]) / e0,
            balance=c.energy_error, r_end=float(r_t[-1]), r_mean=r_mean,
            r_min=float(np.nanmin(r_late)), r_max=float(np.nanmax(r_late)),
            tmax=_peak_temperature(res.folder, c.velocity),
            e=float(np.mean(list(restitution(c).values()))) if c.velocity_of else float("nan"),
            de=float(np.mean([restitution_drift(t, u[:, -1]) for u in c.velocity_of.values()]))
            if c.velocity_of else float("nan"),
            t_end=float(t[-1])))
    return rows


def _pct(x: float) -> str:
    return "-" if x != x else f"{x:.2%}"


def table(rows: list[dict], label: str = "") -> str:
    # the study column is as wide as its longest name (at least 22), so names are never cut
    w = max([22, len(label)] + [len(r["study"]) for r in rows])
    head = (f"{'study':<{w}} {'v [m/s]':>7} {'ALLVD/E0':>9} {'ALLAE/E0':>9} {'AE/ALLIE':>9} {'failed/E0':>9} "
            f"{'ALLPD/E0':>9} {'ALLFD/E0':>9} {'balance':>8} {'R end':>7} {'R mean10':>8} "
            f"{'R min10':>7} {'R max10':>7} {'Tmax [K]':>8} {'e [1]':>7} {'de5':>7}")
    out = [head, "-" * len(head)]
    for r in rows:
        name = label or r["study"]
        if r["status"] != "ok":
            out.append(f"{name:<{w}} {r['v']:7.0f} FAILED: {r['cause']}")
            continue
        out.append(f"{name:<{w}} {r['v']:7.0f} {r['vd']:9.2%} {r['ae']:9.2%} {r['ae_ie']:9.2%} "
                   f"{_pct(r.get('failed', float('nan'))):>9} {r['pd']:9.2%} {r['fd']:9.2%} "
                   f"{r['balance']:8.3%} {r['r_end']:7.4f} "
                   f"{r['r_mean']:8.4f} {r['r_min']:7.4f} {r['r_max']:7.4f} {r['tmax']:8.0f} "
                   f"{r['e']:7.4f} {r['de']:+7.4f}")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("studies", nargs="*", default=["seed-2d"])
    ap.add_argument("-v", "--velocity", type=float, action="append", help="a subset of velocities [m/s]")
    ap.add_argument("--end-time", type=float, help="end time override [s]")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a [numerics], [substrate] or [contact] key")
    ap.add_argument("--out", default="/tmp/numdiss", help="root folder of the runs")
    ap.add_argument("-j", "--jobs", type=int, default=2)
    ap.add_argument("--analyse", nargs="+", metavar="DIR", help="only tabulate finished folders")
    args = ap.parse_args(argv)

    if args.analyse:
        rows = [r for d in args.analyse for r in rows_of(Path(d))]
        print(table(rows))
        return 0
    from coldspray.workflow.sweep import run_study
    rows = []
    for name in args.studies:
        study = study_with(name, args.velocity, args.end_time, args.set)
        tag = study.name + "".join("-" + s.replace("=", "") for s in args.set)
        out = Path(args.out) / tag
        run_study(study, out, progress=False, jobs=args.jobs)
        rows += [dict(r, study=tag) for r in rows_of(out)]
    print(table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
