# SPDX-License-Identifier: GPL-2.0-or-later
"""What a reviewer would catch, found from the results and said in words (report and summary).

- window_flags: a window that rests on one studied velocity or none, an edge open at the end
  of the studied range, a flat curve;
- boundary_damage / boundary_flags: substrate particles that failed (JC damage D >= 1) near
  the held bottom layers (spall of a wave reflected at a held boundary) or near the block's
  sides, read from the last dump frame (positions of the first frame tell where a particle
  started);
- approaching_flags: particles still moving towards the substrate at the end time;
- dominance_flags: a headline R whose ALLSE sits (> 90 %) in one body group.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from coldspray.workflow.store import CaseData

from .critical import EDGE_TOLERANCE, edge_bracket
from .dumps import first_and_last_frames
from .particles import lattice_spacing

DOMINANCE = 0.9  # share of ALLSE in one body group above which the headline R is flagged
NEAR_BOUNDARY = 0.25  # fraction of the block depth (and width) counted as "near" a boundary
FAILED = 1.0  # JC damage at failure


def points_inside(window, velocities) -> int:
    """Studied velocities that lie inside the window (edges included)."""
    if window is None or window.flat:
        return 0
    v = np.asarray(velocities, dtype=float)
    return int(np.sum((v >= window.lower - 1e-9) & (v <= window.upper + 1e-9)))


def window_label(window) -> str:
    """Short label of a window, for a legend: open edges shown as such."""
    if window is None or window.flat:
        return "no window (flat R)"
    lo = f"<= {window.lower:.0f}" if window.open_low else f"{window.lower:.0f}"
    hi = f">= {window.upper:.0f}" if window.open_high else f"{window.upper:.0f}"
    if window.open_high and not window.open_low:
        return f"window from {window.lower:.0f} m/s to at least {window.upper:.0f} m/s (open above)"
    if window.open_low and not window.open_high:
        return f"window from at most {window.lower:.0f} m/s (open below) to {window.upper:.0f} m/s"
    if window.open_low and window.open_high:
        return f"window open at both ends of {window.lower:.0f}-{window.upper:.0f} m/s"
    return f"window {lo}-{hi} m/s"


def window_flags(window, velocities) -> list[str]:
    if window is None:
        return ["fewer than 3 finished velocities: no window can be found"]
    if window.flat:
        return [f"R stays within {window.rise:.0%} of its minimum over the whole range: no window is claimed"]
    out = []
    n = points_inside(window, velocities)
    v = np.sort(np.asarray(velocities, dtype=float))
    if n <= 1:
        which = "no studied velocity" if n == 0 else f"one studied velocity ({window.v_min:.0f} m/s)"
        out.append(f"the window rests on {which}: its edges are interpolated crossings, not "
                   "measured points; add velocities inside and around it before quoting it")
    if window.open_high:
        out.append(f"the window is open above: R had not risen again at the highest studied velocity "
                   f"({v[-1]:.0f} m/s), so its upper edge is unknown (only 'at least {window.upper:.0f} m/s')")
    if window.open_low:
        out.append(f"the window is open below: R had not risen at the lowest studied velocity "
                   f"({v[0]:.0f} m/s), so its lower edge is unknown (only 'at most {window.lower:.0f} m/s')")
    for edge, is_open in (("lower", window.open_low), ("upper", window.open_high)):
        value = getattr(window, edge)
        b = None if is_open else edge_bracket(v, value)
        if b and b[1] - b[0] > EDGE_TOLERANCE:
            out.append(f"the {edge} edge ({value:.0f} m/s) is a linear interpolation of R between the "
                       f"studied {b[0]:.0f} and {b[1]:.0f} m/s: it is known to that {b[1] - b[0]:.0f} m/s "
                       "gap; add velocities inside it to place the edge")
    return out


@dataclass(frozen=True)
class BoundaryDamage:
    velocity: float
    failed: int  # substrate particles with D >= 1 at the end
    near_bottom: int  # of those, started within NEAR_BOUNDARY * depth of the block's bottom
    near_sides: int  # started within NEAR_BOUNDARY * depth of a side (and not near the bottom)
    substrate: int  # substrate particles
    bottom: float  # m, vertical position of the lowest substrate particle centres
    held_top: float  # m, vertical position of the top held layer's centres
    near_limit: float  # m, particles that started below this are "near the held layers"
    lowest_failed: float  # m, initial vertical position of the lowest failed particle (NaN if none)


def boundary_damage(case: CaseData, folder: Path, dimension: int, fixed_layers: int = 2,
                    n_particles: int | None = None) -> BoundaryDamage | None:
    """Failed substrate particles near the held bottom layers and near the sides, from the first
    and last dump frames; None without dumps or without a damage column."""
    frames = first_and_last_frames(case, folder)
    if frames is None:
        return None
    f0, f1 = frames
    vert = dimension - 1
    n_part = len(case.velocity_of) if n_particles is None else n_particles
    sub_type = n_part + 1
    o0, o1 = np.argsort(f0["id"]), np.argsort(f1["id"])
    types = f0["type"][o0]
    sub = types == sub_type
    if not np.any(sub):
        return None
    x0 = f0["x"][o0][sub]
    dmg = f1["c_dmg"][o1][sub]
    spacing = lattice_spacing(x0) or 1.0
    bottom = float(np.min(x0[:, vert]))
    top = float(np.max(x0[:, vert]))
    depth = top - bottom + spacing
    held_top = bottom + (max(fixed_layers, 1) - 1) * spacing
    near_limit = held_top + NEAR_BOUNDARY * depth
    failed = dmg >= FAILED - 1e-12
    low = failed & (x0[:, vert] <= near_limit)
    lateral = [a for a in range(dimension) if a != vert]
    side = np.zeros(len(x0), bool)
    for a in lateral:
        lo, hi = np.min(x0[:, a]), np.max(x0[:, a])
        side |= (x0[:, a] <= lo + NEAR_BOUNDARY * depth) | (x0[:, a] >= hi - NEAR_BOUNDARY * depth)
    sides = failed & side & ~low
    lowest = float(np.min(x0[failed, vert])) if np.any(failed) else float("nan")
    return BoundaryDamage(case.velocity, int(failed.sum()), int(low.sum()), int(sides.sum()),
                          int(sub.sum()), bottom, held_top, near_limit, lowest)


def fixed_layers(res) -> int:
    """[substrate] fixed_layers of the study (held SPH layers at the bottom), default 2."""
    import tomllib
    h5 = res.folder / "study.h5"
    if not h5.is_file():
        return 2
    from coldspray.workflow.store import Store
    try:
        return int(tomllib.loads(Store(h5).config_text()).get("substrate", {}).get("fixed_layers", 2))
    except (tomllib.TOMLDecodeError, OSError, KeyError, ValueError, TypeError):
        return 2


def study_damage(res, cases=None) -> dict:
    """BoundaryDamage of every finished case of a study (velocity -> BoundaryDamage or None)."""
    from coldspray.workflow.store import case_key
    layers = fixed_layers(res)
    cases = [c for c in (cases if cases is not None else res.cases) if c.status == "ok"]
    return {c.velocity: boundary_damage(c, res.folder / case_key(c.velocity), res.dimension, layers)
            for c in cases}


def boundary_flags(damage: dict, boundary: str = "held bottom layers") -> list[str]:
    out = []
    for v, d in sorted(damage.items()):
        if d is None:
            continue
        if d.near_bottom:
            out.append(f"{v:g} m/s: {d.near_bottom} substrate particles failed (D >= 1) near the "
                       f"{boundary} (started below {d.near_limit * 1e6:.1f} um; the held layers end at "
                       f"{d.held_top * 1e6:.1f} um): spall of the wave reflected at the boundary, so the "
                       "block does not behave as a half-space at this velocity")
        if d.near_sides:
            out.append(f"{v:g} m/s: {d.near_sides} substrate particles failed (D >= 1) near the block's "
                       "free sides: waves reflected at the sides reach the failure strain")
    return out


def approaching_flags(cases) -> list[str]:
    """Particles still moving towards the substrate at the end time (from the stored centre-of-
    mass velocities, so no dumps are needed)."""
    from .particles import outcome_of_velocity
    out = []
    for c in sorted(cases, key=lambda c: c.velocity):
        if c.status != "ok":
            continue
        ps = [(lab, float(vel[-1, -1])) for lab, vel in sorted(c.velocity_of.items())
              if outcome_of_velocity(vel[0, -1], vel[-1, -1]) == "approaching"]
        if ps:
            out.append(f"{c.velocity:g} m/s: particle{'s' if len(ps) > 1 else ''} "
                       + ", ".join(f"{lab} ({v:+.1f} m/s)" for lab, v in ps)
                       + " still approaching the substrate at the end time: the impact is not over, "
                       "R and the outcome at this velocity are not final")
    return out


def outcome_word(p) -> str:
    """'rebounded', 'approaching' or 'stuck' (analysis.particles.ParticleOutcome.outcome)."""
    return p.outcome


def coverage_flags(cases, r_window: float) -> list[str]:
    """Cases shorter than the averaging window: their R mean covers less time than asked."""
    short = [c for c in cases if c.status == "ok" and len(c.time) and c.time[-1] - c.time[0] < r_window * (1 - 1e-9)]
    if not short:
        return []
    return [f"{', '.join(f'{c.velocity:g}' for c in sorted(short, key=lambda c: c.velocity))} m/s: each case "
            f"is shorter ({min(c.time[-1] for c in short) * 1e9:.3g} ns) than the {r_window * 1e9:g} ns over which R "
            "is averaged: the R mean covers the whole case, including the impact itself"]


def alse_shares(case: CaseData) -> dict[str, float]:
    """Share of the end-time ALLSE of each body group (not 'total')."""
    tot = case.energy.get("total", {}).get("ALLSE")
    if tot is None or tot[-1] <= 0:
        return {}
    return {g: float(ch["ALLSE"][-1] / tot[-1]) for g, ch in case.energy.items()
            if g != "total" and "ALLSE" in ch}


def dominance_flags(cases) -> list[str]:
    dominated = {}
    for c in cases:
        if c.status != "ok":
            continue
        for g, s in alse_shares(c).items():
            if s > DOMINANCE:
                dominated.setdefault(g, []).append((c.velocity, s))
    out = []
    for g, pts in dominated.items():
        lo, hi = min(s for _, s in pts), max(s for _, s in pts)
        vs = ", ".join(f"{v:g}" for v, _ in sorted(pts))
        out.append(f"the headline R is dominated by one body: {100 * lo:.0f}-{100 * hi:.0f} % of ALLSE "
                   f"is in the {g} at {vs} m/s, so total R measures the {g}'s elastic ringing more "
                   "than the particles' rebound energy; see R per body group")
    return out
