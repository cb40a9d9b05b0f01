# SPDX-License-Identifier: GPL-2.0-or-later
"""One row of the impact-outcome table (workflow/outcome_table.py) from the project's own impact
runs of one (particle, target) pair: the cases `coldspray critical` ran for the pair's studies
(workflow/outcome_spec.py), read as one ImpactRecord per speed. Pure functions, no LAMMPS.

- v_cr: the bonded end of the final bracket (analysis.bonding.critical_bracket) at each studied
  diameter; vcr_F = v_cr(d) (d / 1 um)^n with n fitted over 2+ diameters (Dowding's law form,
  analysis.validation.fit_size_law) or taken from the spec, labelled; a diameter whose bracket
  is open high (no bond up to the fastest speed) gives no v_cr to fit, and the row says n is not
  fitted and why. A pair that bonds at no studied speed at the smallest diameter gets
  vcr_open_high = true and v_cr = the largest speed run there (a lower bound);
- erosion: the lowest speed at which the target loses more mass than the particle deposits, or
  the particle shatters (analysis.erosion): ver_ratio = v_er / v_cr, or 0 when none erodes;
- restitution: of the speeds where the particle did not bond and left (e above
  analysis.particles.REBOUND_FRACTION, 0.02: the rebound rule of the bond outcome): fitted as
  e = e_ref (v / v_ref)^-k by least squares in log-log over 2+ of them, v_ref their geometric
  mean; with one, e_ref is its value and k the spec's, labelled assumed;
- flattening: splat width / particle width (analysis.particles) of the bonded case nearest v_cr;
  with no bonded case, that of the fastest case that does not erode (else the fastest), labelled
  as unused (the pair never bonds).
Units: m/s, m, 1.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from coldspray.workflow.outcome_table import D_UNIT, PairOutcome

from .bonding import critical_bracket
from .particles import REBOUND_FRACTION

# fitted exponents outside the table's allowed range are clamped, and the source says so
N_RANGE = (0.0, 1.0)
K_RANGE = (-2.0, 2.0)


@dataclass(frozen=True)
class ImpactRecord:
    """What one simulated impact of the pair did at the end time."""
    velocity: float  # m/s
    bonded: bool
    restitution: float  # 1, centre-of-mass velocity away from the target after / towards it before
    flattening: float  # 1, final lateral extent / initial
    eroding: bool  # the target lost more than the particle deposits, or the particle shattered


@dataclass(frozen=True)
class StudyRuns:
    """The runs of one generated study: its name, digest, resolution text and records."""
    name: str
    digest: str
    resolution: str
    diameter: float  # m
    records: tuple  # ImpactRecord, one per speed


def bracket(records) -> tuple[float, float]:
    """(highest non-bonded speed below, bonded end) [m/s]; (v, nan) when none bonds."""
    return critical_bracket({r.velocity: r.bonded for r in records})


def _label(runs: StudyRuns) -> str:
    return f"study {runs.name} {runs.digest} at {runs.resolution}"


def speeds_text(records) -> str:
    """'600 -, 800 B, ...': each speed [m/s], B bonded, - not."""
    return ", ".join(f"{r.velocity:g}{' B' if r.bonded else ' -'}" for r in sorted(records, key=lambda r: r.velocity))


def pair_row(particle: str, target: str, studies, size_law: dict, restitution_law: dict,
             schmidt_vcr: float = 0.0) -> PairOutcome:
    """The table row of one pair from its studies (StudyRuns, one per diameter). size_law and
    restitution_law: {"exponent", "source"} used where the runs cannot give the exponent."""
    studies = sorted(studies, key=lambda s: s.diameter)
    where = "; ".join(_label(s) for s in studies)
    brackets = {s.diameter: bracket(s.records) for s in studies}
    closed = {d: hi for d, (lo, hi) in brackets.items() if not math.isnan(hi)}
    vmax = {s.diameter: max(r.velocity for r in s.records) for s in studies}
    ref = studies[0]  # the smallest diameter carries v_cr, erosion, restitution, flattening
    d_ref = ref.diameter
    open_high = d_ref not in closed
    vcr = closed.get(d_ref, vmax[d_ref])
    text = []
    for s in studies:
        lo, hi = brackets[s.diameter]
        if math.isnan(hi):
            text.append(f"no bond at any speed up to {vmax[s.diameter]:g} m/s at {s.diameter * 1e6:g} um "
                        f"(speeds {speeds_text(s.records)})")
        else:
            low = "below the slowest speed" if math.isnan(lo) else f"{lo:g}"
            text.append(f"v_cr {hi:g} m/s at {s.diameter * 1e6:g} um, bracket {low}-{hi:g} m/s "
                        f"(speeds {speeds_text(s.records)}; B bonded)")
    if len(closed) >= 2:
        from .validation import fit_size_law
        ds = sorted(closed)
        F, n = fit_size_law(ds, [closed[d] for d in ds])
        n += 0.0  # equal v_cr fit to -0.0
        n_used = min(max(n, N_RANGE[0]), N_RANGE[1])
        n_text = f"n = {n:.3f} fitted over {len(ds)} diameters" + (
            f", clamped to {n_used:g}" if n_used != n else "")
        (lo_s, hi_s), (lo_l, hi_l) = brackets[ds[0]], brackets[ds[-1]]
        if not (math.isnan(lo_s) or math.isnan(lo_l)):  # the brackets' own uncertainty of n
            span = math.log(ds[-1] / ds[0])
            n_text += (f" (the brackets allow n = {math.log(lo_s / hi_l) / span:.3f} to "
                       f"{math.log(hi_s / lo_l) / span:.3f})")
    else:
        n_used = float(size_law["exponent"])
        n_text = f"n = {n_used:g} taken from {size_law['source']}"
        open_ds = [s.diameter for s in studies if s.diameter not in closed]
        if len(studies) >= 2:
            n_text = (f"n NOT fitted: the bracket is open high at "
                      f"{', '.join(f'{d * 1e6:g} um' for d in open_ds)} (no bond up to the fastest speed "
                      f"run there), so fewer than 2 diameters give a v_cr to fit; {n_text}")
    if len(closed) >= 2 and n_used == n:
        vcr_F = F  # the fitted law itself
    else:
        vcr_F = vcr * (d_ref / D_UNIT) ** n_used
    bound = "; v_cr is ABOVE the stored value (vcr_open_high: the DEM never bonds it)" if open_high else ""
    if open_high and closed:  # bonds at a larger diameter only: the DEM's never-bond is conservative there
        bound += (" although the runs bond at "
                  + ", ".join(f"{d * 1e6:g} um from {v:g} m/s" for d, v in sorted(closed.items())))
    vcr_source = f"simulated: {where}: {'; '.join(text)}; {n_text}{bound}; sharp step (spread 0)"

    recs = sorted(ref.records, key=lambda r: r.velocity)
    top = recs[-1].velocity
    eroding = [r.velocity for r in recs if r.eroding]
    if eroding:
        v_er = min(eroding)
        ver_ratio = v_er / vcr
        ver_source = (f"simulated: {_label(ref)}: v_er {v_er:g} m/s (speeds eroding: "
                      f"{', '.join(f'{v:g}' for v in eroding)}), ratio to v_cr {vcr:g} m/s"
                      + (" (a lower bound of v_cr)" if open_high else "")
                      + (f"; v_er is at most {v_er:g} m/s: the slowest speed run already erodes"
                         if v_er == recs[0].velocity else ""))
    else:
        ver_ratio = 0.0
        ver_source = f"simulated: no erosion up to {top:g} m/s ({_label(ref)})"

    e_ref, v_ref, k, e_source = _restitution(recs, restitution_law, ref)
    flat, flat_source = _flattening(recs, vcr, open_high, ref)
    return PairOutcome(
        particle=particle, target=target, vcr_F=round(float(vcr_F), 6), vcr_n=round(float(n_used), 6),
        vcr_spread=0.0, vcr_source=vcr_source, ver_ratio=round(float(ver_ratio), 6), ver_source=ver_source,
        restitution=round(float(e_ref), 5), restitution_velocity=round(float(v_ref), 1),
        restitution_exponent=round(float(k), 4), restitution_source=e_source,
        flattening=round(float(flat), 4), flattening_source=flat_source,
        schmidt_vcr=schmidt_vcr, vcr_open_high=open_high)


def _restitution(recs, law: dict, runs: StudyRuns):
    rebounds = [r for r in recs if not r.bonded and r.restitution > REBOUND_FRACTION]
    resting = [r.velocity for r in recs if not r.bonded and not r.restitution > REBOUND_FRACTION]
    rest = (f"; not bonded but at rest (e <= {REBOUND_FRACTION:g}, left out): "
            f"{', '.join(f'{v:g}' for v in resting)} m/s" if resting else "")
    if len(rebounds) >= 2:
        v = np.array([r.velocity for r in rebounds])
        e = np.array([r.restitution for r in rebounds])
        slope, icpt = np.polyfit(np.log(v), np.log(e), 1)
        v_ref = float(np.exp(np.mean(np.log(v))))
        k = -float(slope)
        k_used = min(max(k, K_RANGE[0]), K_RANGE[1])
        e_ref = float(np.exp(icpt + slope * math.log(v_ref)))
        pts = ", ".join(f"{r.restitution:.4f} at {r.velocity:g}" for r in rebounds)
        return e_ref, v_ref, k_used, (f"simulated: {_label(runs)}: e = e_ref (v/v_ref)^-k fitted over "
                                      f"{len(rebounds)} rebounds ({pts} m/s): k = {k:.3f}"
                                      + (f", clamped to {k_used:g}" if k_used != k else "") + rest)
    k = float(law["exponent"])
    if len(rebounds) == 1:
        r = rebounds[0]
        return r.restitution, r.velocity, k, (f"simulated: {_label(runs)}: e {r.restitution:.4f} of the one "
                                              f"rebound at {r.velocity:g} m/s; exponent k = {k:g} {law['source']}"
                                              + rest)
    v_ref = recs[0].velocity
    return 0.0, v_ref, k, (f"simulated: {_label(runs)}: no rebound leaves at any studied speed "
                           f"({speeds_text(recs)}), e = 0 stands for that; exponent k = {k:g} {law['source']}" + rest)


def _flattening(recs, vcr: float, open_high: bool, runs: StudyRuns):
    bonded = [r for r in recs if r.bonded and math.isfinite(r.flattening)]
    if bonded and not open_high:
        r = min(bonded, key=lambda r: (abs(r.velocity - vcr), r.velocity))
        what = f"simulated: {_label(runs)}: splat of the bonded case at {r.velocity:g} m/s, nearest v_cr"
    else:
        finite = [r for r in recs if math.isfinite(r.flattening)]
        if not finite:
            return 1.0, f"assumed: 1 (no case of {_label(runs)} gives a flattening)"
        intact = [r for r in finite if not r.eroding]  # a shattered particle's debris is no splat
        r = (intact or finite)[-1]
        what = (f"simulated: {_label(runs)}: no bonded case; the non-bonded particle at {r.velocity:g} m/s"
                + ("" if intact else " (eroding: every case erodes)")
                + " (unused: the DEM never bonds this pair)")
    value = min(max(r.flattening, 1.0), 10.0)
    if value != r.flattening:
        what += f"; measured {r.flattening:.4f}, clamped to {value:g}"
    return value, what
