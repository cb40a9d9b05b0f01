# SPDX-License-Identifier: GPL-2.0-or-later
"""`coldspray report DIR`: one self-contained report.html (figures embedded, readable offline).

It holds the study config, the engine and versions, energy-balance errors, the energy table,
what each particle did, the critical-velocity window and how it was found, the Schmidt et al.
(2006) estimate, and where the result agrees with the seed's 500-900 m/s and where not.
"""
from __future__ import annotations

import base64
import datetime as _dt
import html
from pathlib import Path

from coldspray.workflow import engines
from coldspray.workflow.store import case_key

from . import damage_cutoff, plots, review, seed_figures, sensitivity, windows
from .critical import find_window, schmidt_critical_velocity
from .energy import (INTERNAL, NOT_ADDED, channel_sum, energy_balance_error, hourglass_ratio, numerical_share,
                     numerical_share_failed)
from .particles import REBOUND_FRACTION, case_outcome
from .recovery import DEFAULT_WINDOW, recovery_curve, recovery_stats
from .sources import Results, load
from .table import all_channels, sum_expression

SEED_WINDOW = (500.0, 900.0)  # m/s, the seed's recommended critical-velocity window


def build_report(path: str | Path, rise: float = 0.5, r_window: float = DEFAULT_WINDOW):
    """Write report.html; returns (its path, the Window or None). The window is found from the
    time mean of R over the last `r_window` s of each case."""
    res = load(path)
    figs = res.folder / "figures"
    ok = [c for c in res.cases if c.status == "ok" and "total" in c.energy]
    v, r = recovery_curve(ok, statistic="mean", window=r_window)
    window = find_window(v, r, rise) if len(v) >= 3 else None
    outcomes = {c.velocity: case_outcome(c, res.folder / case_key(c.velocity), res.dimension) for c in ok}
    damage = review.study_damage(res, ok)
    cutoffs = damage_cutoff.study_cutoff(res, ok, windows.study_of(res))
    figures = (seed_figures.fig2_cross_sections(res, figs) + seed_figures.fig2_time_sequence(res, figs)
               + seed_figures.fig3_time(res, figs) + seed_figures.fig3_velocity(res, figs, window, r_window)
               + [seed_figures.Figure("recovery_coefficient", plots.recovery_vs_velocity(res, figs, r_window),
                                      plots.recovery_caption(res, r_window))]
               + seed_figures.energy_balance(res, figs))
    erosion_html, erosion_figs = _erosion_section(res, figs, window, outcomes)
    figures += erosion_figs
    flags = (review.window_flags(window, v) + review.boundary_flags(damage)
             + review.approaching_flags(ok) + review.dominance_flags(ok)
             + review.coverage_flags(ok, r_window) + damage_cutoff.cutoff_flags(cutoffs))
    parts = [_head(res), _summary(res, ok, window, flags, r_window),
             _window_section(res, ok, window, rise, r_window), _energy_section(res),
             _particles_section(outcomes, window), _boundary_section(damage), _cutoff_section(cutoffs), _schmidt_section(res, window),
             erosion_html, _sensitivity_section(res.folder),
             _agreement_section(res, window), _figures_section(figures), _config_section(res)]
    out = res.folder / "report.html"
    out.write_text("\n".join(parts) + "\n</body></html>\n", encoding="utf-8")
    return out, window


def _pct(x: float) -> str:
    """A share in percent, "-" where it is not known (NaN)."""
    return "-" if x != x else f"{100 * x:.1f}"


def _e(x) -> str:
    return html.escape(str(x))


def _table(headers, rows, caption="") -> str:
    cap = f"<caption>{_e(caption)}</caption>" if caption else ""
    head = "".join(f"<th>{_e(h)}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{_e(c)}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table>{cap}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _head(res: Results) -> str:
    a = res.attrs
    return f"""<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">
<title>coldspray-smd report: {_e(res.name)}</title>
<style>body{{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.4}}
table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #aaa;padding:3px 8px;text-align:right}}
th{{background:#eee}}caption{{text-align:left;font-weight:bold}}img{{max-width:100%}}
pre{{background:#f6f6f6;padding:1em;overflow:auto}}.flag{{color:#a00}}</style></head><body>
<h1>Critical-velocity report: {_e(res.name)}</h1>
<p>Engine <b>{_e(a.get('engine'))}</b>, coldspray-smd {_e(a.get('coldspray_version'))},
LAMMPS wheel {_e(a.get('lammps_version'))}, {_e(res.dimension)}D, energies in {_e(res.energy_unit)}.
Configuration digest {_e(a.get('digest'))}. Written {_dt.datetime.now(_dt.timezone.utc):%Y-%m-%d %H:%M} UTC.</p>"""


def _summary(res, ok, window, flags, r_window) -> str:
    text = window.describe() if window else "not enough finished velocities (need 3)"
    num = [numerical_share(c) for c in ok]
    num = [x for x in num if x == x]
    share = (f"Numerical share of the impact energy at the end time, (ALLVD + ALLAE) / E0 (artificial "
             f"viscosity and hourglass control; E0 the initial kinetic energy): "
             f"<b>{100 * min(num):.1f}-{100 * max(num):.1f} %</b> over the velocities; it is not in ALLPD, "
             "so it is not part of the bonding energy R is computed from." if num else "")
    hg = [hourglass_ratio(c) for c in ok if "ALLAE" in c.energy["total"]]
    hg = [x for x in hg if x == x]
    if hg:  # the stock engine has no ALLAE channel (its hourglass work is inside ALLPD)
        share += (f" Hourglass energy over the internal energy, ALLAE / ALLIE (ALLIE = {' + '.join(INTERNAL)}): "
                  f"<b>{100 * min(hg):.1f}-{100 * max(hg):.1f} %</b>.")
    flag_html = "".join(f'<li class="flag">{_e(f)}</li>' for f in flags) or "<li>none</li>"
    return f"""<h2>Result</h2><p>Critical-velocity window from the recovery coefficient (time mean of R over
the last {r_window * 1e9:g} ns of each case): <b>{_e(text)}</b>.</p>
<p>{share}</p>
<p>What a reviewer would check (flagged, not hidden):</p><ul>{flag_html}</ul>"""


def _window_section(res, ok, window, rise, r_window) -> str:
    rows = []
    groups = [g for g in ok[0].energy if g != "total"] if ok else []
    win = f"{r_window * 1e9:g} ns"
    for c in sorted(ok, key=lambda c: c.velocity):
        s = recovery_stats(c, "total", r_window)
        rows.append([f"{c.velocity:g}", f"{s.end:.4g}", f"{s.mean:.4g}", f"{s.min:.4g}", f"{s.max:.4g}"]
                    + [f"{recovery_stats(c, g, r_window).mean:.4g} / {recovery_stats(c, g, r_window).end:.4g}"
                       for g in groups])
    per_group = []
    for g in groups:
        vg, rg = recovery_curve(ok, g, "mean", r_window)
        try:
            per_group.append(f"<li>{_e(g)}: {_e(find_window(vg, rg, rise).describe())}</li>")
        except ValueError as exc:
            per_group.append(f"<li>{_e(g)}: {_e(exc)}</li>")
    notes = "".join(f"<li>{_e(n)}</li>" for n in (window.notes if window else ()))
    return f"""<h2>Critical window: rule and inputs</h2>
<p>R = ALLSE / (ALLPD + ALLFD). At the end time R is a snapshot of waves still ringing in the
block, so the window uses the time mean of R over the last {win} of each case; the table gives the
end-time value and the minimum and maximum over the same {win} beside it. The threshold is
R<sub>min</sub> &times; (1 + rise) with rise = {rise:g}; the window is the contiguous interval
around the minimum where the piecewise-linear interpolation of the mean R stays at or below it, its
edges the interpolated crossings. An edge with no crossing inside the studied range is
reported as open. A curve that never exceeds the threshold is flat: no window is claimed.</p>
{_table(["v [m/s]", "R end [1]", f"R mean {win} [1]", f"R min {win} [1]", f"R max {win} [1]"]
        + [f"R {g}: mean / end [1]" for g in groups], rows, "Recovery coefficient, whole system and per body group")}
<p>Window per body group (from its mean R):</p><ul>{''.join(per_group)}</ul>{f'<ul>{notes}</ul>' if notes else ''}"""


def _energy_section(res) -> str:
    u = res.energy_unit
    chans = all_channels(res)
    rows = []
    for c in sorted(res.cases, key=lambda c: c.velocity):
        if c.status != "ok" or "total" not in c.energy:
            rows.append([f"{c.velocity:g}", f"{c.status.upper()}: {c.cause}"] + [""] * (len(chans) + 5))
            continue
        e = c.energy["total"]
        total = float(channel_sum(c)[-1])
        et = float(e["ETOTAL"][-1]) if "ETOTAL" in e else float("nan")
        rows.append([f"{c.velocity:g}", "ok"] + [f"{e[ch][-1]:.4e}" if ch in e else "-" for ch in chans]
                    + [f"{total:.4e}", f"{total - et:+.1e}", f"{100 * numerical_share(c):.1f}",
                       _pct(numerical_share_failed(c)), f"{100 * energy_balance_error(c):.3f}"])
    notes = next((c.energy_notes for c in res.cases if c.energy_notes), {})
    lst = "".join(f"<li><b>{_e(k)}</b>: {_e(v)}</li>" for k, v in notes.items())
    agg = ", ".join(c for c in chans if c in NOT_ADDED)
    return f"""<h2>Energy partition at the end time</h2>
<p>Every channel the store holds, whole system. sum = {_e(sum_expression(chans))}
(not added: {_e(agg)}, totals or parts of the others); the column sum - ETOTAL shows that nothing is left out.</p>
{_table(["v [m/s]", "status"] + [f"{ch} [{u}]" for ch in chans]
        + [f"sum [{u}]", f"sum - ETOTAL [{u}]", "(ALLVD + ALLAE) / E0 [%]",
           "of it in failed material, (ALLVDF + ALLAEF) / E0 [%]", "energy balance error [%]"],
        rows, "Whole system")}
<p>Energy balance error: max over time of |ETOTAL(t) - ETOTAL(0)| / ETOTAL(0).</p>
<p>How the channels are obtained on this engine:</p><ul>{lst}</ul>"""


def _particles_section(outcomes, window) -> str:
    rows, flags = [], []
    for v, o in sorted(outcomes.items()):
        if o is None:
            continue
        for p in o.particles:
            rows.append([f"{v:g}", p.label, f"{p.restitution:+.3f}",
                         f"{p.attached_restitution:+.3f} ({p.attached_fraction:.0%})", f"{p.final_velocity:+.1f}",
                         p.outcome, f"{p.flattening:.3f}", f"{p.peak_plastic_strain:.3f}",
                         "n/a" if p.peak_temperature != p.peak_temperature else f"{p.peak_temperature:.0f}",
                         f"{p.crater_depth * 1e6:.3f}", f"{o.crater_depth * 1e6:.3f}"])
        if window and not window.flat:
            inside = window.lower <= v <= window.upper
            if inside and o.rebound_fraction >= 0.5:
                flags.append(f"{v:g} m/s is inside the energy window but {o.rebound_fraction:.0%} of "
                             "the particles rebound")
            if not inside and o.rebound_fraction == 0.0:
                flags.append(f"{v:g} m/s is outside the energy window but no particle rebounds")
    flag_html = "".join(f'<li class="flag">{_e(f)}</li>' for f in flags) or "<li>none</li>"
    return f"""<h2>What each particle did</h2>
<p>Outcome at the end time: <i>rebounded</i> (final centre-of-mass velocity away from the substrate
faster than {REBOUND_FRACTION:.0%} of the impact speed), <i>approaching</i> (still moving towards it
that fast: the impact is not over), <i>stuck</i> (at rest on the target; the engine has no adhesion
model, so this is not a bond). Crater depth: deepest point of the substrate's top layer below its
original level, under the particle's final footprint and anywhere in the case. Flattening: final over
initial lateral extent of the attached body. Attached body: the particle's largest cluster of SPH
particles (linked within the kernel's reach), its rebound speed over the impact speed and its share of
the particle; it differs from the centre-of-mass restitution where debris leaves the particle. Peak T:
hottest SPH particle over the dump frames.</p>
{_table(["v [m/s]", "particle", "restitution [1]", "attached body: e [1] (share)", "final v [m/s]", "outcome", "flattening [1]",
         "peak plastic strain [1]", "peak T [K]", "crater under it [um]", "crater depth, case [um]"], rows)}
<p>Energy criterion against rebound behaviour (flagged, not hidden):</p><ul>{flag_html}</ul>"""


def _boundary_section(damage) -> str:
    rows = []
    for v, d in sorted(damage.items()):
        if d is None:
            rows.append([f"{v:g}", "no dumps or no damage column", "", "", ""])
            continue
        rows.append([f"{v:g}", f"{d.failed} of {d.substrate}", str(d.near_bottom), str(d.near_sides),
                     "n/a" if d.lowest_failed != d.lowest_failed else f"{d.lowest_failed * 1e6:.1f}"])
    near = next((d for d in damage.values() if d is not None), None)
    where = (f" (held layers' centres up to {near.held_top * 1e6:.1f} um; near: started below "
             f"{near.near_limit * 1e6:.1f} um)") if near else ""
    return f"""<h2>Substrate failure near the boundaries</h2>
<p>Substrate SPH particles with JC damage D &ge; 1 in the last dump frame, and how many of them
started within {review.NEAR_BOUNDARY:.0%} of the block depth above the held bottom layers{_e(where)} or
as close to the free sides. Failure there is spall of waves reflected at the boundary: the block
does not behave as a half-space.</p>
{_table(["v [m/s]", "failed substrate particles", "near the held layers", "near the sides",
         "lowest failed, initial height [um]"], rows)}"""


def _cutoff_section(cutoffs) -> str:
    lines = [damage_cutoff.describe(v, sh) for v, sh in sorted(cutoffs.items())]
    lines = [x for x in lines if x]
    if not lines:
        return ""
    items = "".join(f"<li>{_e(x)}</li>" for x in lines)
    return f"""<h2>Where the damage cut-off acts</h2>
<p>JC damage does not grow where the stress triaxiality is below numerics.damage_cutoff. Per material:
the share of its plastic strain gathered there, the SPH particles it held back at least once, and
those that would have failed (D + withheld damage &ge; 1) without it (last dump frame).</p>
<ul>{items}</ul>"""


def _sensitivity_section(folder: Path) -> str:
    """The numerical sensitivity (`coldspray sensitivity`, issue 12 item 3) when this folder is
    one: its sensitivity.json, or its parent's when this is that run's `base`."""
    path = folder / "sensitivity.json"
    if not path.is_file() and folder.name == "base":
        path = folder.parent / "sensitivity.json"
    if not path.is_file():
        return ""
    result = sensitivity.read(path)
    return f"""<h2>Numerical sensitivity</h2>
<p>The study run with each numerical parameter scaled (`coldspray sensitivity`, {_e(path)}). A result
that moves with the time step, the viscosity or the hourglass control is numerical.
{_e(sensitivity.verdict(result))}</p>
{_table(["variant", "window [m/s] (edge change)", "largest |change of R|",
         "critical velocity v_cr [m/s] (change)"], sensitivity.variant_rows(result))}"""


def _schmidt_section(res, window) -> str:
    from coldspray.workflow.config import parse_study
    text = res.attrs and _config_text(res)
    mats = {}
    if text:
        try:
            study = parse_study(text, source="study.h5:/config")
            mats = {p.material: study.materials[p.material] for p in study.particles}
        except Exception:  # a config from an older version: leave the table out
            mats = {}
    rows = []
    for m in mats.values():
        est = schmidt_critical_velocity(m)
        if est is None:
            rows.append([m.name, "no tensile strength known", "", ""])
        else:
            rows.append([m.name, f"{est.v_crit:.0f}", f"{est.tensile_strength / 1e6:.0f}", est.tensile_source])
    return f"""<h2>Schmidt et al. (2006) estimate</h2>
<p>v<sub>crit</sub> = sqrt(F1 &middot; 4 &sigma;<sub>TS</sub> (1 - (T<sub>i</sub> - T<sub>R</sub>)/(T<sub>m</sub> - T<sub>R</sub>)) / &rho;
+ F2 &middot; c<sub>p</sub> (T<sub>m</sub> - T<sub>i</sub>)), F1 = 1.2, F2 = 0.3, T<sub>R</sub> = T<sub>i</sub> = 293 K
(T. Schmidt et al., Acta Mater. 54 (2006) 729; constants in lammps_inputs/schmidt2006.toml).</p>
{_table(["powder", "v_crit [m/s]", "sigma_TS [MPa]", "sigma_TS source"], rows)}"""


def _config_text(res) -> str:
    from coldspray.workflow.store import Store
    h5 = res.folder / "study.h5"
    return Store(h5).config_text() if h5.is_file() else ""


def _agreement_section(res, window) -> str:
    lo, hi = SEED_WINDOW
    if window is None or window.flat:
        verdict = "No window could be found, so there is nothing to compare with the seed's 500-900 m/s."
    else:
        ov_lo, ov_hi = max(lo, window.lower), min(hi, window.upper)
        if ov_hi > ov_lo:
            verdict = (f"The window overlaps the seed's {lo:.0f}-{hi:.0f} m/s between {ov_lo:.0f} and "
                       f"{ov_hi:.0f} m/s.")
        else:
            verdict = f"The window does not overlap the seed's {lo:.0f}-{hi:.0f} m/s."
        if window.lower > lo + 50:
            verdict += f" Its lower edge ({window.lower:.0f} m/s) is above the seed's {lo:.0f} m/s."
        if window.upper < hi - 50:
            verdict += f" Its upper edge ({window.upper:.0f} m/s) is below the seed's {hi:.0f} m/s."
        if window.open_high:
            verdict += " R had not risen again by the highest velocity, so no upper edge is found."
    # a bare log's attrs say e.g. "stock (read from log.lammps)"; no name reads as the default engine
    name = (str(res.attrs.get("engine") or "").split() or ["coldspray"])[0]
    engine = engines.get_engine(name if name in engines.ENGINE_NAMES else "coldspray")
    friction = _config_value(res, "contact", "friction", 0.0)
    reasons = ["resolution: R moves with particles per diameter (see coldspray convergence)",
               "friction: the seed has friction (ALLFD is part of its bonding energy); "
               + engine.friction_reason(friction),
               "2D plane strain discs against the seed's 3D spheres" if res.dimension == 2 else
               "3D at a coarser resolution than a converged FE mesh",
               engine.seed_difference(),
               "the seed gives no particle sizes, gaps or mesh size: ours are documented in the study file"]
    reasons += _measured_reasons(res)
    return (f"<h2>Against the seed's 500-900 m/s</h2><p>{_e(verdict)}</p><p>Likely reasons for "
            "differences:</p><ul>" + "".join(f"<li>{_e(r)}</li>" for r in reasons) + "</ul>")


def _config_value(res, table: str, key: str, default):
    import tomllib
    try:
        return tomllib.loads(_config_text(res)).get(table, {}).get(key, default)
    except (tomllib.TOMLDecodeError, OSError):
        return default


def _measured_reasons(res) -> list[str]:
    """Reasons read off this study's own energies: where ALLSE sits, and how much of the impact
    energy went to numerical dissipation instead of plastic work."""
    out = []
    ok = [c for c in res.cases if c.status == "ok" and "total" in c.energy]
    if not ok:
        return out
    sub = [c.energy["substrate"]["ALLSE"][-1] / c.energy["total"]["ALLSE"][-1] for c in ok
           if "substrate" in c.energy and c.energy["total"]["ALLSE"][-1] > 0]
    if sub:
        out.append(f"ALLSE is {100 * min(sub):.0f}-{100 * max(sub):.0f} % substrate elastic energy "
                   "(stress waves still travelling in the block at the end time): R measures the "
                   "substrate's ringing as much as the particles' rebound")
    num = [numerical_share(c) for c in ok if {"ALLVD", "ALLAE"} <= set(c.energy["total"])]
    num = [x for x in num if x == x]
    if num and max(num) > 0.01:
        out.append(f"numerical dissipation: artificial viscosity and hourglass control (ALLVD + ALLAE) "
                   f"take {100 * min(num):.0f}-{100 * max(num):.0f} % of the impact energy, which "
                   "therefore does not appear in ALLPD; the seed's Abaqus model has bulk viscosity only")
    return out


def _figures_section(figures) -> str:
    out = ["<h2>Figures</h2>"]
    for k, f in enumerate(figures, start=1):
        data = base64.b64encode(f.embedded.read_bytes()).decode()
        pdf = f.png.with_suffix(".pdf").name
        files = (f"PNG at 300 dpi: figures/{_e(f.png.name)}, PDF: figures/{_e(pdf)}" if f.embedded != f.png
                 else f"PDF: figures/{_e(pdf)}")
        out.append(f'<figure><img alt="{_e(f.stem)}" src="data:image/png;base64,{data}">'
                   f"<figcaption><b>Figure {k}</b> ({_e(f.stem)}; {files}). "
                   f"{_e(f.caption)}</figcaption></figure>")
    return "\n".join(out)


def _config_section(res) -> str:
    # the study text is stored at the first run; velocities added later (`run` into the same
    # folder with more speeds) are in the store only, so list what the store holds
    stored = ", ".join(f"{c.velocity:g}" for c in sorted(res.cases, key=lambda c: c.velocity))
    return (f"<h2>Study configuration</h2><p>Velocities in this results folder [m/s]: {stored}. "
            f"The study file as first run:</p><pre>{_e(_config_text(res))}</pre>")


# ---- bond outcome per particle (issue 13 item 3) ----
def _bond_table(res, study) -> str:
    """Per speed and particle: bonded (with its bonded area fraction) or rebounded, and why."""
    from .bonding import case_rings, floor_text, outcomes, ring_text
    rows = []
    for c in sorted((c for c in res.cases if c.status == "ok"), key=lambda c: c.velocity):
        folder = res.folder / case_key(c.velocity)
        rings = case_rings(c, folder, study, res.dimension)
        for o in outcomes(c, study, folder):
            ring = rings.get(o.label)
            rows.append([f"{c.velocity:g}", o.label, f"{o.material} on {o.target}", o.state, f"{o.bonds:.0f}",
                         f"{o.pairs:.0f}", f"{o.area_fraction:.2f}", f"{o.final_velocity:+.1f}",
                         f"{o.centre_velocity:+.1f}", f"{o.attached_fraction:.2f}", o.capacity_text,
                         ring_text(ring), floor_text(ring)])
    if not rows:
        return ""
    unit = "J/m" if study.dimension == 2 else "J"
    return (f"""<p>Bond outcome of each particle at the end time: <i>bonded</i> when it still holds a bond, does
not move away faster than {REBOUND_FRACTION:.0%} of the impact speed, and the bonds it holds can stop it (its
separation energy 1/2 m<sub>a</sub> v<sub>rel</sub><sup>2</sup>, m<sub>a</sub> and v<sub>rel</sub> the mass and
the vertical velocity away from what it landed on of its attached body, the largest cluster of its SPH particles
linked within the kernel support: fragments jetted off fly away without pulling on the bonds; attached v, centre
of mass v = vertical velocities of that body and of the whole particle, up; attached fraction = its share of the
particle's SPH particles; at most the held bonds' fracture capacity, bonds &times; G<sub>c</sub> &times; l<sub>0</sub><sup>dim-1</sup>,
both in {unit}); bonded area fraction = bonded SPH pairs / contact pairs; bonded ring = lateral distance of
the SPH particles holding bonds from the particle's axis over its initial radius R<sub>0</sub> (rim-only bonds:
inner near 1; '-' without bonds or without bond columns in the dumps); bonded floor / holders = mean vertical
velocity (up, away from the target) of the other bodies' bonded SPH particles within 1.5 spacings of this
particle's bond holders, and of those holders (the bonded interface opens when the holders move up faster than
their floor).</p>"""
            + _table(["v [m/s]", "particle", "pair", "outcome", "bonds", "contact pairs", "bonded area fraction [1]",
                      "attached v [m/s]", "centre of mass v [m/s]", "attached fraction [1]",
                      "separation energy / bond capacity [1]", "bonded ring r/R0 [1]",
                      "bonded floor / holders v [m/s]"], rows,
                     "Bond outcome per particle"))


# ---- erosion and the window [v_cr, v_er] (issue 13 items 4 and 5) ----
def _erosion_section(res, figs, window, outcomes) -> tuple[str, list]:
    """The erosion table, the three windows side by side and the outcome map figure."""
    from . import erosion, outcome_map, windows
    from .schmidt import schmidt_windows
    study = windows.study_of(res)
    if study is None:
        return "", []
    ero, states, crit, v_er = windows.study_tables(res, study, outcomes)
    cases = [(v, e) for v, e in sorted(ero.items()) if e is not None]
    if not cases:
        return "<h2>Erosion</h2><p>No dumps with a damage column: erosion is not measured.</p>", []
    unit = cases[0][1].mass_unit
    labels = [p.label for p in study.particles]
    rows = []
    for v, e in cases:
        frag = {p.label: p for p in e.particles}
        rows.append([f"{v:g}", f"{e.substrate_removed:.3e}", str(e.substrate_removed_particles),
                     f"{e.removed_fraction:.3f}", f"{e.deposited:.3e}"]
                    + [f"{frag[lab].fragments} / {frag[lab].outside_fraction:.2f} / {frag[lab].failed_fraction:.2f}"
                       f" {states[v].get(lab, '')}" for lab in labels])
    v_max = max(v for v, _ in cases)
    pairs = sorted(set(crit) | set(v_er))
    ew = ("no energy window" if window is None or window.flat else
          f"{'<=' if window.open_low else ''}{window.lower:.0f} - {'>=' if window.open_high else ''}{window.upper:.0f}")
    schmidt = schmidt_windows(study)
    win_rows = []
    for m, t in pairs:
        c = crit.get((m, t), float("nan"))
        e = v_er.get((m, t))
        est = schmidt.get(m)
        no_cr = "bonding off" if not study.bonding.enabled else "not bonded at any speed"
        win_rows.append([f"{m} on {t}", no_cr if c != c else f"{c:.0f}",
                         windows.describe_erosion_velocity(e, v_max), ew,
                         "n/a" if est is None else f"{est.v_crit:.0f}", "n/a" if est is None else f"{est.v_erosion:.0f}"])
    bonding = study.bonding.enabled
    bond_html = _bond_table(res, study) if bonding else ""
    deposit = ("Deposited mass: the mass of the particles whose bond outcome is <i>bonded</i>." if bonding else
               "<b>Bonding is off in this study: no particle deposits</b> (the engine has no adhesion without "
               "[bonding]), so any target mass lost counts as erosion and there is no simulated v<sub>cr</sub>.")
    tgt = {f.label: f.target for f in cases[0][1].particles}
    fig_paths = outcome_map.outcome_map(states, [(p.label, f"{p.material} on {tgt[p.label]}")
                                                 for p in study.particles], figs)
    fig = seed_figures.Figure("outcome_map", fig_paths,
                              "Outcome map: what each particle did at each impact velocity [m/s] at the end time "
                              "(shattered, eroding, bonded, rebounded; stuck without bonding).")
    html_text = f"""<h2>Erosion and the window [v<sub>cr</sub>, v<sub>er</sub>]</h2>
<p>Substrate mass removed: substrate SPH particles that are failed (JC damage D &ge; 1) or detached from
the block (not connected to its largest piece, links shorter than {erosion.LINK_DISTANCE:g} lattice spacings)
<i>and</i> above the original surface or moving away faster than {REBOUND_FRACTION:.0%} of the impact speed;
masses in {_e(unit)}{' (per metre of thickness, 2D plane strain)' if unit == 'kg/m' else ''}. A powder
particle's fragments are the connected pieces of its unfailed SPH particles; <i>shattered</i> when the
largest holds less than {erosion.SHATTER_FRACTION:.0%} of its mass. {deposit} A particle is <i>eroding</i>
when the target mass lost to it exceeds what it deposits (substrate loss goes to the laterally nearest
particle landing on the substrate; a particle target's loss is the debris leaving its top cap). The
erosion velocity of a pair is the lowest studied speed at which the pair erodes or one of its particles
shatters (docs/erosion.md).</p>
{bond_html}
{_table(["v [m/s]", f"substrate removed [{unit}]", "removed SPH particles", "removed / powder mass [1]",
         f"deposited [{unit}]"] + [f"p{lab}: fragments / outside largest [1] / failed [1], state" for lab in labels],
        rows, "Erosion at the end time")}
{_table(["pair", "v_cr, simulation [m/s]", "v_er, simulation [m/s]", "energy-criterion window [m/s]",
         "v_cr, Schmidt 2006 [m/s]", "v_er, Schmidt 2006 [m/s]"], win_rows,
        "The window [v_cr, v_er]: simulation, the seed's energy criterion (whole system), Schmidt et al. (2006)")}
<p>Schmidt et al. (2006): v = sqrt(F1 &middot; 4 &sigma;<sub>TS</sub> (1 - (T<sub>i</sub> - T<sub>R</sub>)/(T<sub>m</sub>
- T<sub>R</sub>)) / &rho; + F2 &middot; c<sub>p</sub> (T<sub>m</sub> - T<sub>i</sub>)) with F1 = 1.2, F2 = 0.3 for
v<sub>cr</sub> and F1 = 4.8, F2 = 1.2 for v<sub>er</sub> (= 2 v<sub>cr</sub>); constants in
lammps_inputs/schmidt2006.toml. The simulated v<sub>cr</sub> is the lowest studied speed from which every
particle of the pair stays bonded (`coldspray critical` refines it by bisection).</p>"""
    return html_text, [fig]
