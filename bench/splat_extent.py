#!/usr/bin/env python
# SPDX-License-Identifier: GPL-2.0-or-later
"""How wide a splat is, and how much of that width a few SPH particles decide.

The flattening ratio of `analysis.particles` (and of `bench/validation.py`) is the particle's
largest lateral extent at the end over its initial extent: one rim-tip SPH particle that
slid or jetted out sets it. This prints, per powder particle of each case folder, the lateral
radius of its SPH particles about their median centre at the end (percentiles, metres shown as
um), the flattening from the largest extent and from the 99th percentile radius, and how many
SPH particles lie beyond 12 and 16 um of the centre (with how many of them failed, D = 1).

    python bench/splat_extent.py CASE_DIR [CASE_DIR ...]    # e.g. results/x/cu-cu-3d/v0605
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from coldspray.analysis.dumps import read_frame

PERCENTILES = (50, 90, 99, 100)


def lateral_radii(x: np.ndarray, vert: int) -> np.ndarray:
    """Lateral distance [m] of each point of x (n, dim) from the points' median lateral centre."""
    lat = [a for a in range(x.shape[1]) if a != vert]
    c = np.median(x[:, lat], axis=0)
    return np.sqrt(np.sum((x[:, lat] - c) ** 2, axis=1))


def splat_extent(x0: np.ndarray, x1: np.ndarray, vert: int) -> dict:
    """Radius percentiles [m] at the end and two flattening ratios [1] of one particle's SPH
    particles, x0 at the start and x1 at the end (same order): 'max' = largest end radius over
    largest start radius, 'p99' = 99th percentile end radius over largest start radius."""
    r0, r1 = lateral_radii(x0, vert), lateral_radii(x1, vert)
    pct = {q: float(np.percentile(r1, q)) for q in PERCENTILES}
    return {"radius": pct, "flat_max": pct[100] / r0.max(), "flat_p99": pct[99] / r0.max(), "r_end": r1}


def case_frames(case_dir: Path):
    frames = sorted(case_dir.glob("dump.*.lammpstrj"), key=lambda p: int(p.name.split(".")[1]))
    if len(frames) < 2:
        raise SystemExit(f"{case_dir}: needs at least two dump frames (dump.N.lammpstrj), found {len(frames)}")
    return read_frame(frames[0]), read_frame(frames[-1])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("cases", nargs="+", type=Path, help="case folders with dump.N.lammpstrj frames")
    a = p.parse_args(argv)
    head = ("case", "body", "SPH", *(f"r{q} [um]" for q in PERCENTILES), "flat max", "flat p99",
            ">12 um (failed)", ">16 um (failed)")
    print(" | ".join(head))
    for case in a.cases:
        f0, f1 = case_frames(case)
        o0, o1 = np.argsort(f0["id"]), np.argsort(f1["id"])
        types = f0["type"][o0]
        x0, x1, dmg = f0["x"][o0], f1["x"][o1], f1["c_dmg"][o1]
        vert = x0.shape[1] - 1 if np.ptp(x0[:, 2]) > 0 else 1
        sub = types.max()  # the substrate is the last type (workflow.geometry)
        for k in sorted(set(types.tolist()) - {sub}):
            mine = types == k
            s = splat_extent(x0[mine], x1[mine], vert)
            far = [(int(np.sum(s["r_end"] > R)), int(np.sum((s["r_end"] > R) & (dmg[mine] >= 1.0))))
                   for R in (12e-6, 16e-6)]
            print(" | ".join([str(case), str(k), str(int(mine.sum())),
                              *(f"{s['radius'][q] * 1e6:.2f}" for q in PERCENTILES),
                              f"{s['flat_max']:.3f}", f"{s['flat_p99']:.3f}",
                              *(f"{n} ({nf})" for n, nf in far)]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
