# SPDX-License-Identifier: GPL-2.0-or-later
"""What pushes and pulls a single particle during its rebound (docs/validation.md, "What holds the
rebound back").

For one case of a finished 3D single-particle run (layout "single"; the penalty contact law), per dump
frame: the particle's vertical centre-of-mass velocity and e = v / v0, its total contact force
M dV/dt (centred difference of the stored velocity over +-0.5 ns; between bodies only
coldspray/contact acts), the normal penalty part rebuilt from the frame's positions
(analysis.contact_forces) split into pairs pushing up and pairs pushing down and by height on the
particle, and friction = total - normal against its Coulomb bound mu sum |F_n|. Then the energy
channels' change from the turn-around (V = 0) to the rebound's peak, as % of E0: where the
elastic energy released in unloading went. Reads the store and the dumps; runs nothing. SI units
(forces printed in mN, times in ns).

    python bench/rebound_forces.py RESULTS_DIR -v 600 [--from 40e-9] [--plot FILE.png] [--hooks 75e-9]

--hooks T describes the pairs pushing the particle down in the frame nearest T: how many, on how
many of its SPH particles, the mean elevation of the pair's line, how many substrate particles
lie within 1.2 spacings of each such particle (1 on top of a lattice surface's particle, 4 in
a hollow of its square face, 5 or more when it sits nested in it) and where they are on the particle.

A useful run has dense frames, e.g. a copy of cu-cu-3d with `numerics.frames = 90` and
`end_time = 90e-9`: `coldspray run COPY.toml --out DIR -v 600 -j 1`.
"""
from __future__ import annotations

import argparse

import numpy as np

import coldspray
from coldspray.analysis.connectivity import pairs_between
from coldspray.analysis.contact_forces import normal_force
from coldspray.analysis.dumps import read_frame
from coldspray.analysis.restitution import rebound_peak
from coldspray.workflow.store import case_key

HALF_WINDOW = 0.5e-9  # s, half the window of the centred velocity difference
CHANNELS = ("ALLSE", "ALLKE", "ALLPD", "ALLAE", "ALLVD", "ALLFD", "ALLCE", "ALLWK")


def describe_hooks(frame, spacing, modulus, stiffness):
    """Print the pairs whose normal force pushes molecule 1 down (its particle below the other's)."""
    x, mol = np.asarray(frame["x"], float), np.asarray(frame["mol"])
    mine = mol == 1
    xs, xo = x[mine], x[~mine]
    ii, jj = pairs_between(xs, xo, spacing)
    d = xo[jj] - xs[ii]
    r = np.linalg.norm(d, axis=1)
    down = d[:, -1] > 0.0
    if not down.any():
        print("no pair pushes the particle down")
        return
    hooked = np.unique(ii[down])
    around = np.array([int((np.linalg.norm(xo - xs[i], axis=1) < 1.2 * spacing).sum()) for i in hooked])
    radius = np.linalg.norm(xs[hooked, :-1] - xs[:, :-1].mean(axis=0), axis=1)
    height = (xs[hooked, -1] - xs[:, -1].min()) / spacing
    elev = np.degrees(np.arcsin(d[down, -1] / r[down]))
    push = normal_force(x, mol, 1, spacing, modulus, stiffness).pushing_down  # N, negative
    print(f"pairs pushing down: {int(down.sum())} on {len(hooked)} SPH particles, "
          f"{-1e3 * push:.2f} mN down; "
          f"pair line {elev.mean():.0f} deg above horizontal on average; overlap "
          f"{100 * (spacing - r[down]).mean() / spacing:.2f} % of the spacing on average")
    counts = {int(k): int(n) for k, n in zip(*np.unique(around, return_counts=True))}
    print(f"  substrate particles within 1.2 spacings of each: {counts} (count: particles; 5 or more, "
          f"nested: {int((around >= 5).sum())} of {len(hooked)}); at radius "
          f"{radius.min() * 1e6:.1f}-{radius.max() * 1e6:.1f} um, "
          f"{height.min():.1f}-{height.max():.1f} spacings above the particle's lowest SPH particle")


def plot(path, rows, t, e, title, command):
    """e against time (top) and the force split on the particle [mN] per frame (bottom)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(7.0, 6.0))
    keep = t >= rows[0, 0]
    ax1.plot(t[keep] * 1e9, e[keep], "k-")
    ax1.axhline(0.0, color="0.6", lw=0.8)
    ax1.set_ylabel("e = V_z / V_0 [1]")
    ax1.set_title(title)
    ns, mn = rows[:, 0] * 1e9, 1e3
    for col, label, style in ((2, "total, M dV/dt", "k-"), (3, "normal (penalty)", "b-"),
                              (4, "normal, pairs pushing up", "b:"), (5, "normal, pairs pushing down", "b--"),
                              (6, "friction = total - normal", "r-")):
        ax2.plot(ns, rows[:, col] * mn, style, label=label)
    ax2.axhline(0.0, color="0.6", lw=0.8)
    ax2.set_ylim(-60.0, 160.0)
    ax2.set_xlabel("time [ns]")
    ax2.set_ylabel("contact force on the particle, up + [mN]")
    ax2.legend(fontsize=8, loc="upper right")
    fig.text(0.01, 0.005, command, fontsize=6, color="0.4")
    fig.tight_layout(rect=(0, 0.02, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("results", help="folder of a finished run (study.h5 and the case folders)")
    p.add_argument("-v", "--velocity", type=float, required=True, help="impact speed of the case [m/s]")
    p.add_argument("--from", dest="t_from", type=float, default=0.0, help="first frame time [s]")
    p.add_argument("--hooks", type=float, default=0.0, help="describe the pushing-down pairs at this time [s]")
    p.add_argument("--plot", default="", help="also draw e and the force split against time into this file")
    a = p.parse_args(argv)
    res = coldspray.open_results(a.results)
    study, case = res.study, res.case(a.velocity)
    if study is None or study.layout != "single" or study.dimension != 3:
        raise SystemExit(f"rebound_forces: {a.results} is not a run of a 3D study with layout = 'single'")
    folder = res.folder / case_key(a.velocity)
    group = study.particles[0].material.replace("-", "_")
    t, vz = case.time, case.velocity_of["1"][:, -1]
    e0 = case.energy[group]["ALLKE"][0]
    mass = 2.0 * e0 / a.velocity ** 2  # kg
    modulus = min(study.materials[p.material].youngs_modulus for p in study.particles)
    modulus = min(modulus, study.materials[study.substrate.material].youngs_modulus)
    mu = study.contact.friction
    print(f"{study.name} at {a.velocity:g} m/s: particle mass {mass:.4e} kg, E0 {e0:.4e} J, mu {mu:g}; "
          "forces on the particle along the impact axis [mN], positive away from the substrate")
    print(f"{'t [ns]':>7} {'e':>8} {'pairs':>5} {'total':>8} {'normal':>8} {'friction':>8} {'mu|Fn|':>7} "
          f"{'n up':>8} {'n down':>8} {'#down':>5} {'bottom':>8} {'wall':>8} {'rim':>8}")
    rows = []
    for _, _, tf, name in case.frames:
        if tf < a.t_from:
            continue
        fr = read_frame(folder / name)
        nf = normal_force(fr["x"], fr["mol"], 1, study.spacing, modulus, study.contact.stiffness)
        e = float(np.interp(tf, t, vz)) / a.velocity
        total = float("nan")
        if t[0] <= tf - HALF_WINDOW and tf + HALF_WINDOW <= t[-1]:
            va, vb = np.interp([tf - HALF_WINDOW, tf + HALF_WINDOW], t, vz)
            total = mass * (vb - va) / (2 * HALF_WINDOW)
        mn = 1e3
        rows.append((tf, e, total, nf.total[-1], nf.pushing_up, nf.pushing_down, total - nf.total[-1]))
        print(f"{tf * 1e9:7.2f} {e:8.4f} {nf.pairs:5d} {total * mn:8.3f} {nf.total[-1] * mn:8.3f} "
              f"{(total - nf.total[-1]) * mn:8.3f} {mu * nf.magnitude * mn:7.3f} {nf.pushing_up * mn:8.3f} "
              f"{nf.pushing_down * mn:8.3f} {nf.pairs_down:5d} {nf.bottom * mn:8.3f} {nf.wall * mn:8.3f} "
              f"{nf.rim * mn:8.3f}")
    if a.hooks:
        _, _, tf, name = min(case.frames, key=lambda f: abs(f[2] - a.hooks))
        print(f"frame at {tf * 1e9:.2f} ns:", end=" ")
        describe_hooks(read_frame(folder / name), study.spacing, modulus, study.contact.stiffness)
    t_turn, e_peak, t_peak = rebound_peak(t, vz)
    if a.plot:
        plot(a.plot, np.array(rows), t, vz / a.velocity, f"{study.name}, {a.velocity:g} m/s, mu {mu:g}",
             f"python bench/rebound_forces.py {a.results} -v {a.velocity:g} --from {a.t_from:g} --plot {a.plot}")
    if not np.isfinite(t_turn):
        print("the particle never moves back up: no rebound")
        return 0
    print(f"turn-around at {t_turn * 1e9:.2f} ns; peak e {e_peak:.4f} at {t_peak * 1e9:.2f} ns; "
          f"e {vz[-1] / a.velocity:.4f} at the end ({t[-1] * 1e9:.2f} ns)")
    print("energy channels from the turn-around to the peak [% of E0] (KEcom: the particle's "
          "centre-of-mass kinetic energy, part of its ALLKE):")
    groups = [g for g in case.energy if g != "total"]
    head = ["KEcom"] + [f"{g[:4]}:{c[3:]}" for g in groups for c in CHANNELS]
    print("  ".join(f"{h:>9}" for h in ["", *head]))
    rows = {}
    for label, when in (("turn", t_turn), ("peak", t_peak)):
        rows[label] = np.array([0.5 * mass * np.interp(when, t, vz) ** 2] + [
            np.interp(when, t, case.energy[g][c]) for g in groups for c in CHANNELS])
    rows["change"] = rows["peak"] - rows["turn"]
    for label, vals in rows.items():
        print(f"{label:>9}  " + "  ".join(f"{100 * x / e0:9.3f}" for x in vals))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
