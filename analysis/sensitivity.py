# SPDX-License-Identifier: GPL-2.0-or-later
"""How R(v) and the critical window move with the numerical parameters (time-step factor,
artificial viscosity, hourglass control): a number that moves with them is a numerical
artefact until shown otherwise.

Reads the study.h5 of a base run and of its variants (DIR/base, DIR/<key>-x<factor>); the runs
are started by `coldspray sensitivity` (coldspray.api.sensitivity).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from .critical import find_window
from .recovery import recovery_curve
from .sources import load

TOLERANCE = 0.05  # the target: R and the window edges move by at most 5 %
R_WINDOW = 10e-9  # s: R is the mean over the last 10 ns of each case, as the window uses


def variant_name(key: str, factor: float) -> str:
    """Folder name of a variant, e.g. 'timestep_safety-x0.5'."""
    return f"{key}-x{factor:g}"


def _curve(folder: Path):
    res = load(folder)
    v, r = recovery_curve(res.cases, "total", statistic="mean", window=R_WINDOW)
    return dict(zip((float(x) for x in v), (float(y) for y in r)))


def _window(curve: dict, rise: float):
    if len(curve) < 3:
        return None
    v = sorted(curve)
    return find_window(v, [curve[x] for x in v], rise)


def sensitivity(folders: dict[str, Path], base: str = "base", rise: float = 0.5) -> dict:
    """{variant: {R: {v: R}, dR: {v: relative change}, window: {...}, d_lower, d_upper}} against
    the base run, plus the largest relative change of R and of the window edges."""
    curves = {name: _curve(f) for name, f in folders.items()}
    ref = curves[base]
    ref_w = _window(ref, rise)
    out = {"base": base, "rise": rise, "tolerance": TOLERANCE, "variants": {}}
    worst_r = worst_edge = 0.0
    for name, curve in curves.items():
        # over the base run's velocities: one a variant did not finish counts as out of tolerance
        d_r = {v: (curve[v] / ref[v] - 1.0) if v in curve and ref[v] else math.nan for v in ref}
        w = _window(curve, rise)
        entry = {"R": curve, "dR": d_r,
                 "window": None if w is None else {"lower": w.lower, "upper": w.upper,
                                                   "open_low": w.open_low, "open_high": w.open_high,
                                                   "flat": w.flat}}
        if w is not None and ref_w is not None and not (w.flat or ref_w.flat):
            entry["d_lower"] = w.lower / ref_w.lower - 1.0
            entry["d_upper"] = w.upper / ref_w.upper - 1.0
            if name != base:
                worst_edge = max(worst_edge, abs(entry["d_lower"]), abs(entry["d_upper"]))
        if name != base:
            worst_r = max([worst_r] + [abs(x) if math.isfinite(x) else math.inf for x in d_r.values()])
        out["variants"][name] = entry
    out["max_dR"] = worst_r
    out["max_d_edge"] = worst_edge
    out["within_tolerance"] = len(curves) > 1 and worst_r <= TOLERANCE and worst_edge <= TOLERANCE
    return out


def add_critical(result: dict, v_cr: dict) -> dict:
    """Add to a sensitivity() result how the critical velocity moves: v_cr {variant: ({(material,
    target): m/s}, slowest speed run [m/s])}. Per variant and pair "critical" holds v_cr, its
    relative change against the base run and whether its bracket is open low (the slowest speed
    already bonds, so v_cr is at most that); a missing or NaN v_cr (no speed bonds, or the window
    closes again above it) counts as out of tolerance, as does an open-low one, and every variant
    does when the base run's own v_cr is open low or none (there is nothing to compare with)."""
    base = result["base"]
    ref, ref_slowest = v_cr[base]
    out, worst = {}, 0.0
    for name, (found, slowest) in v_cr.items():
        entry = {}
        for pair, v0 in ref.items():
            v = found.get(pair, math.nan)
            key = f"{pair[0]} on {pair[1]}"
            open_low = math.isfinite(v) and v <= slowest
            d = v / v0 - 1.0 if math.isfinite(v) and math.isfinite(v0) and v0 else math.nan
            entry[key] = {"v_cr": v, "d": d, "open_low": open_low}
            ref_open = not math.isfinite(v0) or v0 <= ref_slowest
            if name != base:
                worst = max(worst, abs(d) if math.isfinite(d) and not (open_low or ref_open) else math.inf)
        out[name] = entry
    result["critical"] = out
    result["max_d_vcr"] = worst
    result["within_tolerance"] = bool(result["within_tolerance"] and worst <= result["tolerance"])
    return result


def _change(x: float) -> str:
    return f"{x:+.1%}" if math.isfinite(x) else "-"


NO_VCR = "unbounded (a variant's v_cr is open low or none)"
NO_R = "unbounded (a variant did not finish)"


def _largest(x: float, why: str) -> str:
    return f"{x:.1%}" if math.isfinite(x) else why


def window_text(entry: dict, is_base: bool) -> str:
    """One variant's window [m/s], with its edges' change against the base run."""
    w = entry["window"]
    if w is None:
        return "fewer than 3 finished velocities"
    if w["flat"]:
        return "flat (no window)"
    text = (f"{'<=' if w['open_low'] else ''}{w['lower']:.0f} to "
            f"{'>=' if w['open_high'] else ''}{w['upper']:.0f}")
    if "d_lower" in entry and not is_base:
        text += f"  (edges {_change(entry['d_lower'])}, {_change(entry['d_upper'])})"
    return text


def critical_text(pairs: dict, is_base: bool) -> str:
    """One variant's v_cr [m/s] per pair ("at most" when open low, "none" when lost), with the change."""
    cells = []
    for pair, e in pairs.items():
        v = e["v_cr"]
        text = "none" if not math.isfinite(v) else f"{'at most ' if e['open_low'] else ''}{v:g}"
        if not is_base:
            text += f" ({_change(e['d'])})"
        cells.append(f"{pair}: {text}")
    return "; ".join(cells)


def verdict(result: dict) -> str:
    """The closing sentence: the largest changes and the verdict against the target."""
    vcr = f", v_cr {_largest(result['max_d_vcr'], NO_VCR)}" if "critical" in result else ""
    word = "within" if result["within_tolerance"] else "OUTSIDE"
    return (f"Largest change: R {_largest(result['max_dR'], NO_R)}, window edges {result['max_d_edge']:.1%}"
            f"{vcr}: {word} the {result['tolerance']:.0%} target.")


def variant_rows(result: dict) -> list[list[str]]:
    """Per variant: name, window, largest |change of R|, v_cr (the report's table)."""
    rows = []
    for name, e in result["variants"].items():
        base = name == result["base"]
        d_r = [abs(x) if math.isfinite(x) else math.inf for x in e["dR"].values()]
        rows.append([name, window_text(e, base), "" if base else _largest(max(d_r, default=math.inf), NO_R),
                     critical_text(result["critical"][name], base) if "critical" in result else "-"])
    return rows


def sensitivity_table(result: dict) -> str:
    """Text table of a sensitivity() result: R per velocity and variant, change against base."""
    variants = result["variants"]
    velocities = sorted({v for e in variants.values() for v in e["R"]})
    names = list(variants)
    lines = [f"R = ALLSE / (ALLPD + ALLFD) [1], mean over the last {R_WINDOW * 1e9:g} ns, per numerical "
             "variant (change against the base run):",
             f"{'v [m/s]':>8} " + " ".join(f"{n:>24}" for n in names)]
    for v in velocities:
        cells = []
        for n in names:
            r = variants[n]["R"].get(v, math.nan)
            d = variants[n]["dR"].get(v, math.nan)
            cells.append(f"{r:11.4g} ({d:+7.1%})   " if n != result["base"] else f"{r:21.4g}   ")
        lines.append(f"{v:8g} " + " ".join(f"{c:>24}" for c in cells))
    lines.append("")
    lines.append("Window [m/s] per variant:")
    for n, e in variants.items():
        lines.append(f"  {n:<26} {window_text(e, n == result['base'])}")
    if "critical" in result:
        lines += ["", "Critical velocity v_cr [m/s] from interface bonding per variant (change against the base run):"]
        lines += [f"  {n:<26} {critical_text(pairs, n == result['base'])}" for n, pairs in result["critical"].items()]
        lines.append(f"Largest change of v_cr: {_largest(result['max_d_vcr'], NO_VCR)}.")
    lines.append(verdict(result))
    return "\n".join(lines)


def read(path: Path) -> dict:
    """A sensitivity.json written by write(), with its numeric nulls back as NaN (a variant's
    "window" stays None when it has none; velocity keys stay text)."""
    def loose(x, key=None):
        if isinstance(x, dict):
            return {k: loose(v, k) for k, v in x.items()}
        return math.nan if x is None and key != "window" else x
    return loose(json.loads(Path(path).read_text()))


def write(result: dict, path: Path) -> Path:
    """Write a sensitivity() result as JSON (velocities as string keys, m/s)."""
    def keyed(d):
        return {f"{k:g}" if isinstance(k, float) else k: keyed(v) if isinstance(v, dict) else v
                for k, v in d.items()}
    path = Path(path)
    def strict(x):  # JSON has no NaN or inf: null
        if isinstance(x, dict):
            return {k: strict(v) for k, v in x.items()}
        return None if isinstance(x, float) and not math.isfinite(x) else x
    out = dict(strict(keyed(result)), units={"R": "1", "dR": "1 (relative change)", "velocity keys": "m/s",
                                             "window": "m/s", "v_cr": "m/s", "d": "1 (relative change)"})
    path.write_text(json.dumps(out, indent=1, allow_nan=False))
    return path
