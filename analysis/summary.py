# SPDX-License-Identifier: GPL-2.0-or-later
"""DIR/summary.json: the numbers of a study in one machine-readable file (`coldspray analyse`).

Keys, units and definitions are documented in docs/results-format.md ("summary.json"); the
file carries its own `units` map and `schema_version`. Values that are not defined (NaN, e.g.
the peak temperature on the stock engine) are written as null, so that the file is strict JSON.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from coldspray.workflow.store import case_key

from . import damage_cutoff, erosion, review, windows
from .critical import find_window
from .energy import (INTERNAL, channel_sum, channels, energy_balance_error, hourglass_ratio, internal_energy,
                     numerical_share_failed)
from .particles import REBOUND_FRACTION, case_outcome
from .recovery import DEFAULT_WINDOW, recovery_curve, recovery_table
from .sources import Results
from .strict_json import clean, num

SCHEMA_VERSION = 1
FILENAME = "summary.json"


def units_map(energy_unit: str) -> dict[str, str]:
    """Unit of every numeric key of summary.json (by key name, wherever it occurs)."""
    mass = "kg/m" if energy_unit == "J/m" else "kg"
    return {
        "velocity": "m/s", "end_time": "s", "wall_time": "s", "recovery_window": "s",
        "t_start": "s", "t_end": "s",
        "energy": energy_unit, "ETOTAL": energy_unit, "channel_sum": energy_unit, "E0": energy_unit,
        "ALLIE": energy_unit,
        "recovery": "1", "end": "1", "mean": "1", "min": "1", "max": "1",
        "ALLVD_over_E0": "1", "ALLAE_over_E0": "1", "ALLAE_over_ALLIE": "1", "numerical_share": "1",
        "numerical_share_failed": "1", "energy_balance_error": "1", "ALLSE_share": "1",
        "restitution": "1", "final_velocity": "m/s", "impact_speed": "m/s",
        "attached_restitution": "1", "attached_velocity": "m/s", "attached_fraction": "1",
        "crater_depth": "m", "flattening": "1", "peak_temperature": "K", "peak_plastic_strain": "1",
        "lower": "m/s", "upper": "m/s", "v_min": "m/s", "r_min": "1", "threshold": "1", "rise": "1",
        "substrate_failed": "substrate SPH particles [1]",
        "strain_share": "1", "particles": "SPH particles [1]", "particles_cut": "SPH particles [1]",
        "would_fail": "SPH particles [1]",
        # erosion (analysis.erosion): masses per metre of thickness in 2D
        "substrate_removed": mass, "substrate_failed_mass": mass, "powder_mass": mass, "deposited": mass,
        "mass": mass, "target_loss": mass, "substrate_removed_particles": "SPH particles [1]",
        "removed_fraction": "1", "outside_fraction": "1", "failed_fraction": "1", "fragments": "1",
        "erosion_velocity": "m/s", "erosion_bracket": "m/s", "v_cr": "m/s", "v_er": "m/s", "studied_max": "m/s",
        "sigma_TS": "Pa",
    }


def build_summary(res: Results, *, window: float = DEFAULT_WINDOW, rise: float = 0.5,
                  outcomes: dict | None = None, damage: dict | None = None) -> dict:
    """The summary.json content of a loaded study (analysis.sources.Results) as a dict."""
    ok = [c for c in res.cases if c.status == "ok" and "total" in c.energy]
    if outcomes is None:
        outcomes = {c.velocity: case_outcome(c, res.folder / case_key(c.velocity), res.dimension)
                    for c in ok}
    if damage is None:
        damage = review.study_damage(res, ok)
    v, r = recovery_curve(ok, statistic="mean", window=window)
    try:
        w = find_window(v, r, rise)
    except ValueError:
        w = None
    study = windows.study_of(res)
    if study is not None:
        ero, states, crit, v_er = windows.study_tables(res, study, outcomes)
    else:
        ero, states, crit, v_er = {}, {}, {}, {}
    cutoffs = damage_cutoff.study_cutoff(res, ok, study)
    cases = []
    for c in sorted(res.cases, key=lambda c: c.velocity):
        entry = {"velocity": c.velocity, "status": c.status, "cause": c.cause or "",
                 "end_time": num(c.end_time), "wall_time": num(c.wall_time),
                 "engine_build": getattr(c, "engine_build", "") or None}
        if c in ok:
            entry.update(_case_numbers(c, window))
            o = outcomes.get(c.velocity)
            entry["crater_depth"] = num(o.crater_depth) if o else None
            entry["particles"] = [_particle(p) for p in o.particles] if o else []
            d = damage.get(c.velocity)
            entry["substrate_failed"] = None if d is None else {
                "total": d.failed, "near_held_layers": d.near_bottom, "near_sides": d.near_sides,
                "substrate_particles": d.substrate}
            entry["erosion"] = clean(windows.case_entry(ero.get(c.velocity), states.get(c.velocity)))
            entry["damage_cutoff"] = clean(damage_cutoff.summary_entry(cutoffs.get(c.velocity)))
        cases.append(entry)
    flags = (review.window_flags(w, v) + review.boundary_flags(damage)
             + review.approaching_flags(ok) + review.dominance_flags(ok)
             + review.coverage_flags(ok, window) + damage_cutoff.cutoff_flags(cutoffs))
    return {
        "schema_version": SCHEMA_VERSION,
        "study": res.name,
        "engine": res.attrs.get("engine"),
        "coldspray_version": res.attrs.get("coldspray_version"),
        "lammps_version": res.attrs.get("lammps_version"),
        "dimension": res.dimension,
        "energy_unit": res.energy_unit,
        "units": units_map(res.energy_unit),
        "definitions": {
            "E0": "initial kinetic energy of the whole system, ALLKE(total) at t = 0",
            "ALLIE": " + ".join(INTERNAL) + ", the channels present: the engine's stored ALLIE channel; "
                     "ALLFD and ALLCE are terms of ETOTAL of their own (docs/abaqus.md)",
            "channel_sum": "sum of every stored channel except ETOTAL and ALLIE, ALLWK with a minus "
                           "sign; equals ETOTAL when no channel is missing",
            "recovery": "R = ALLSE / (ALLPD + ALLFD) per body group: at the end time (end) and the "
                        "time mean, minimum and maximum over the last recovery_window seconds",
            "energy_balance_error": "max over time of |ETOTAL(t) - ETOTAL(0)| / ETOTAL(0)",
            "outcome": f"rebounded / approaching: final centre-of-mass velocity away from / towards the "
                       f"substrate faster than {REBOUND_FRACTION:.0%} of the impact speed; else stuck",
            "substrate_failed": "substrate SPH particles with JC damage D >= 1 in the last dump frame: all, "
                                "those that started within 25 % of the block depth above the held "
                                "bottom layers, and those near the sides",
            "window": "critical-velocity window from the mean R (total) with the rule of the README; "
                      "null with fewer than 3 finished velocities",
            "erosion": "substrate_removed: failed or detached substrate SPH particles above the original "
                       "surface or moving away faster than 2 % of the impact speed; fragments of a powder "
                       "particle: connected pieces of its unfailed SPH particles (1.5 spacings); shattered: "
                       f"largest fragment below {erosion.SHATTER_FRACTION:.0%} of its mass; deposited: mass of "
                       "the bonded particles (0 with bonding off); see docs/erosion.md",
            "damage_cutoff": "per material: strain_share, the plastic strain gathered where the "
                             "triaxiality was below numerics.damage_cutoff (JC damage not grown) over all "
                             "its plastic strain; particles_cut, SPH particles the cut-off held back at "
                             "least once; would_fail, SPH particles with D < 1 that the withheld damage "
                             "would have failed; from the last dump frame, null without it",
            "erosion_velocity": "lowest studied speed at which the pair's target loses more mass than "
                                "the pair deposits, or one of its particles shatters; null: not in the range",
            "windows": "[v_cr, v_er] from the simulation per (material, target), the energy-criterion "
                       "window, and Schmidt et al. (2006) per powder material",
        },
        "recovery_window": window,
        "window": None if w is None else {
            "lower": num(w.lower), "upper": num(w.upper), "open_low": bool(w.open_low),
            "open_high": bool(w.open_high), "flat": bool(w.flat), "v_min": num(w.v_min),
            "r_min": num(w.r_min), "threshold": num(w.threshold), "rise": num(w.rise),
            "statistic": "mean", "points_inside": review.points_inside(w, v), "notes": list(w.notes)},
        "erosion_velocity": windows.nested(v_er),
        "windows": clean(windows.window_section(crit, v_er, w, study, max(v) if len(v) else float("nan"))),
        "flags": flags,
        "cases": cases,
    }


def _case_numbers(c, window: float) -> dict:
    e = c.energy["total"]
    e0 = float(e["ALLKE"][0]) if "ALLKE" in e else float("nan")
    allie = float(internal_energy(c)[-1])
    end = {g: {ch: num(c.energy[g][ch][-1]) for ch in channels(c, g)}
           for g in sorted(c.energy, key=lambda g: (g != "total", g))}

    def last(ch):
        return float(e[ch][-1]) if ch in e else 0.0

    shares = review.alse_shares(c)
    return {
        "E0": num(e0),
        "energy": end,
        "channel_sum": num(channel_sum(c)[-1]),
        "ETOTAL": num(last("ETOTAL")) if "ETOTAL" in e else None,
        "ALLIE": num(allie),
        "recovery": {g: {"end": num(s.end), "mean": num(s.mean), "min": num(s.min), "max": num(s.max),
                         "t_start": num(s.t_start), "t_end": num(s.t_end)}
                     for g, s in recovery_table(c, window).items()},
        "ALLVD_over_E0": num(last("ALLVD") / e0) if e0 > 0 else None,
        "ALLAE_over_E0": num(last("ALLAE") / e0) if e0 > 0 else None,
        "ALLAE_over_ALLIE": num(hourglass_ratio(c)),
        "numerical_share": num((last("ALLVD") + last("ALLAE")) / e0) if e0 > 0 else None,
        # the part of it in failed material (ALLVDF + ALLAEF); None for stores without them
        "numerical_share_failed": num(numerical_share_failed(c)),
        "ALLSE_share": {g: num(s) for g, s in shares.items()},
        "energy_balance_error": num(energy_balance_error(c)),
    }


def _particle(p) -> dict:
    return {"label": p.label, "outcome": p.outcome, "restitution": num(p.restitution),
            "final_velocity": num(p.final_velocity), "impact_speed": num(p.impact_speed),
            "attached_restitution": num(p.attached_restitution), "attached_velocity": num(p.attached_velocity),
            "attached_fraction": num(p.attached_fraction),
            "crater_depth": num(p.crater_depth), "flattening": num(p.flattening),
            "peak_temperature": num(p.peak_temperature),
            "peak_plastic_strain": num(p.peak_plastic_strain)}


def write_summary(res: Results, path: str | Path | None = None, **kwargs) -> Path:
    """Write summary.json (default: into the study folder); returns its path."""
    path = Path(path) if path else res.folder / FILENAME
    data = build_summary(res, **kwargs)
    _keep_critical(path, data)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=1, allow_nan=False, default=_default) + "\n", encoding="utf-8")
    tmp.replace(path)
    return path


# written by `coldspray critical`, which also counts the bisection speeds under DIR/critical/
# that this folder's store does not hold: a later `coldspray analyse` keeps them
CRITICAL_KEYS = ("critical_velocity", "bond_outcomes", "erosion_velocity", "erosion_bracket")


def _keep_critical(path: Path, data: dict) -> None:
    try:
        old = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return
    if not isinstance(old, dict) or "critical_velocity" not in old:
        return
    for key in CRITICAL_KEYS:
        if key in old:
            data[key] = old[key]
    sim = (old.get("windows") or {}).get("simulation")
    if sim is not None and isinstance(data.get("windows"), dict):
        data["windows"]["simulation"] = sim
        data["windows"]["studied_max"] = old["windows"].get("studied_max", data["windows"].get("studied_max"))


def _default(x):
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")
