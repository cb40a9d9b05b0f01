# SPDX-License-Identifier: GPL-2.0-or-later
"""How R(v), the critical window and the numerical energy channels move with resolution
(particles per diameter, ppd; the SPH spacing h is the particle diameter / ppd).

Reads the study.h5 of each resolution (DIR/ppd10, DIR/ppd15, ...); the runs themselves are
started by `coldspray convergence`, which also writes DIR/convergence.json (write()).

Two estimates of how a quantity f depends on the spacing h, both per velocity:
- power_order: the least-squares slope p of log f against log h, i.e. f = C h^p with f -> 0 as
  h -> 0; the order of a numerical channel (ALLVD/E0, ALLAE/E0) that vanishes when resolved.
- richardson: f = f0 + C h^p through three resolutions (any spacing ratios), giving the observed
  order p and the extrapolated value f0; only when the three values move monotonically with h
  at a positive order (else the data are not in the asymptotic range, and None is returned).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .critical import EDGE_TOLERANCE, edge_bracket, find_window
from .energy import energy_balance_error, hourglass_ratio, numerical_share_failed
from .recovery import DEFAULT_WINDOW, recovery_stats
from .sources import load

TOLERANCE = EDGE_TOLERANCE  # m/s: the window has stopped moving when no edge moves more than this
ORDER_RANGE = (0.05, 10.0)  # observed orders outside this are not credited as convergence
CHANNELS = ("ALLVD_over_E0", "ALLAE_over_E0", "ALLAE_over_ALLIE", "numerical_share_failed", "energy_balance_error",
            "R_mean")


def case_numbers(case, window: float = DEFAULT_WINDOW) -> dict:
    """The numerical channels of one finished case at its end time (as summary.json defines them):
    ALLVD/E0, ALLAE/E0, ALLAE/ALLIE, the part of ALLVD + ALLAE in failed material over E0 (NaN
    without ALLVDF), the energy balance error, and R mean over the last window."""
    e = case.energy["total"]
    e0 = float(e["ALLKE"][0])
    vd = float(e["ALLVD"][-1]) if "ALLVD" in e else 0.0
    ae = float(e["ALLAE"][-1]) if "ALLAE" in e else 0.0
    return {"ALLVD_over_E0": vd / e0 if e0 > 0 else math.nan,
            "ALLAE_over_E0": ae / e0 if e0 > 0 else math.nan,
            "ALLAE_over_ALLIE": hourglass_ratio(case),
            "numerical_share_failed": numerical_share_failed(case),
            "energy_balance_error": energy_balance_error(case),
            "R_mean": recovery_stats(case, "total", window).mean}


def _share(x) -> str:
    """A fraction in percent; "-" when unknown (None or NaN: a store without ALLVDF)."""
    return "-" if x is None or x != x else f"{x:.2%}"


def power_order(h, f) -> float:
    """Least-squares slope of log f against log h (f = C h^p, f -> 0 as h -> 0); NaN with fewer
    than two positive values."""
    h, f = np.asarray(h, float), np.asarray(f, float)
    keep = np.isfinite(f) & (f > 0)
    if keep.sum() < 2:
        return math.nan
    return float(np.polyfit(np.log(h[keep]), np.log(f[keep]), 1)[0])


def richardson(h, f) -> tuple[float, float] | None:
    """(f0, p) of f = f0 + C h^p through the three finest resolutions, or None when the values
    are not monotone in h or the observed order lies outside ORDER_RANGE."""
    pts = sorted(((float(a), float(b)) for a, b in zip(h, f) if math.isfinite(b)), reverse=True)[-3:]
    if len(pts) < 3:
        return None
    (h1, f1), (h2, f2), (h3, f3) = pts  # h1 > h2 > h3
    if (f1 - f2) * (f2 - f3) <= 0:
        return None  # not monotone: oscillating or flat, no order can be told
    ratio = (f1 - f2) / (f2 - f3)

    def g(p):  # (h1^p - h2^p) / (h2^p - h3^p) - ratio, increasing in p
        return (h1 ** p - h2 ** p) / (h2 ** p - h3 ** p) - ratio

    lo, hi = ORDER_RANGE
    if g(lo) > 0 or g(hi) < 0:
        return None
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if g(mid) < 0 else (lo, mid)
    p = 0.5 * (lo + hi)
    f0 = f3 - (f2 - f3) * h3 ** p / (h2 ** p - h3 ** p)
    return float(f0), float(p)


def window_on(r_mean: dict, velocities, rise: float = 0.5) -> dict | None:
    """The window [m/s] from the mean R of {v: R} at the given velocities only (those of them that
    have a finite R), with the velocities it used; None with fewer than 3."""
    vs = sorted(v for v in velocities if v in r_mean and math.isfinite(r_mean[v]))
    if len(vs) < 3:
        return None
    w = find_window(vs, [r_mean[v] for v in vs], rise)
    return {"lower": w.lower, "upper": w.upper, "open_low": w.open_low, "open_high": w.open_high,
            "flat": w.flat, "text": w.describe(), "velocities": vs}


def common_velocities(r_mean: dict, ppds) -> list[float]:
    """Velocities [m/s] with a finite mean R at every one of the resolutions `ppds`."""
    sets = [{v for v, r in r_mean[p].items() if math.isfinite(r)} for p in ppds]
    return sorted(set.intersection(*sets)) if sets else []


def window_settled(r_mean: dict, rise: float = 0.5, tolerance: float = TOLERANCE) -> dict | None:
    """Whether the window has stopped moving between the two finest resolutions that have one:
    both windows are found anew from the velocities the two resolutions share (a window from six
    velocities against one from three would move by the choice of velocities alone). r_mean:
    {ppd: {v [m/s]: mean R [1]}}. None with fewer than two such resolutions; "settled" None when
    they share fewer than 3 velocities or a window is flat."""
    usable = [p for p in sorted(r_mean) if (w := window_on(r_mean[p], r_mean[p], rise)) and not w["flat"]]
    if len(usable) < 2:
        return None
    a, b = usable[-2:]
    common = common_velocities(r_mean, (a, b))
    wa, wb = window_on(r_mean[a], common, rise), window_on(r_mean[b], common, rise)
    out = {"between": [a, b], "velocities": common, "tolerance": tolerance, "windows": [wa, wb],
           "shift": None, "settled": None}
    if wa is None or wb is None or wa["flat"] or wb["flat"]:
        return out
    out["shift"] = max(abs(wa["lower"] - wb["lower"]), abs(wa["upper"] - wb["upper"]))
    out["settled"] = out["shift"] <= tolerance
    # an edge between two studied speeds is a linear interpolation of R across their gap: a
    # verdict finer than that gap says the two resolutions agree, not where the edge is
    out["brackets"] = {edge: edge_bracket(common, wb[edge]) for edge in ("lower", "upper")}
    return out


def window_extrapolated(r_mean: dict, rise: float = 0.5) -> dict:
    """{edge: {value [m/s], order, ppds, velocities} or None}: each window edge extrapolated to
    h -> 0 (richardson) through the three finest resolutions with a window, all three found from
    the velocities they share; None where an edge is open at one of them or no order is found."""
    usable = [p for p in sorted(r_mean) if (w := window_on(r_mean[p], r_mean[p], rise)) and not w["flat"]]
    out = {"lower": None, "upper": None}
    if len(usable) < 3:
        return out
    ppds = usable[-3:]
    common = common_velocities(r_mean, ppds)
    ws = [window_on(r_mean[p], common, rise) for p in ppds]
    if any(w is None or w["flat"] for w in ws):
        return out
    for edge, open_key in (("lower", "open_low"), ("upper", "open_high")):
        if any(w[open_key] for w in ws):
            continue
        rich = richardson([1.0 / p for p in ppds], [w[edge] for w in ws])
        if rich is not None:
            out[edge] = {"value": rich[0], "order": rich[1], "ppds": ppds, "velocities": common}
    return out


def convergence(folders: dict[int, Path], rise: float = 0.5, window: float = DEFAULT_WINDOW) -> dict:
    """Per resolution and velocity the case status and numerical channels (case_numbers), the
    window per resolution, and per velocity the orders of ALLVD/E0 and ALLAE/E0 against spacing and
    the Richardson-extrapolated R; and the extrapolated window lower and upper edges."""
    ppds = sorted(folders)
    cases = {}
    for ppd in ppds:
        cases[ppd] = {}
        for c in load(folders[ppd]).cases:
            entry = {"status": c.status, "cause": c.cause or ""}
            if c.status == "ok" and "total" in c.energy:
                entry.update(case_numbers(c, window))
            cases[ppd][float(c.velocity)] = entry
    # the window uses the mean R over the last `window` s, of the finished cases
    r_mean = {p: {v: e["R_mean"] for v, e in cases[p].items() if "R_mean" in e} for p in ppds}
    windows = {p: window_on(r_mean[p], r_mean[p], rise) for p in ppds}
    velocities = sorted({v for per in cases.values() for v in per})
    spacing = {p: 1.0 / p for p in ppds}  # in particle diameters
    per_velocity = {}
    for v in velocities:
        ok = [p for p in ppds if cases[p].get(v, {}).get("status") == "ok"]
        h = [spacing[p] for p in ok]
        entry = {"resolutions": ok}
        for ch in ("ALLVD_over_E0", "ALLAE_over_E0"):
            entry[f"order_{ch}"] = power_order(h, [cases[p][v][ch] for p in ok])
        rich = richardson(h, [cases[p][v]["R_mean"] for p in ok])
        entry["R_mean_extrapolated"], entry["R_mean_order"] = rich if rich else (None, None)
        per_velocity[v] = entry
    extrapolated = window_extrapolated(r_mean, rise)
    settled = window_settled(r_mean, rise)
    failed = {p: sorted(v for v, e in cases[p].items() if e["status"] != "ok") for p in ppds}
    return {"ppds": ppds, "velocities": velocities, "window_seconds": window, "rise": rise,
            "cases": cases, "windows": windows, "per_velocity": per_velocity,
            "window_extrapolated": extrapolated, "window_settled": settled, "failed": failed,
            "no_case_failed": not any(failed.values())}


def _f(x, fmt: str) -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, fmt)


def convergence_text(result: dict) -> str:
    """The text table `coldspray convergence` prints for a convergence() result."""
    ppds, cases = result["ppds"], result["cases"]
    lines = [f"R = ALLSE / (ALLPD + ALLFD) [1] by resolution (particles per diameter), mean over the "
             f"last {result['window_seconds'] * 1e9:g} ns of each case:",
             f"{'v [m/s]':>8} " + " ".join(f"{'ppd ' + str(p):>10}" for p in ppds)]
    for v in result["velocities"]:
        lines.append(f"{v:8g} " + " ".join(f"{_f(cases[p].get(v, {}).get('R_mean'), '10.4g'):>10}"
                                             for p in ppds))
    lines += ["", "Numerical channels at the end time per resolution (E0: initial kinetic energy; ALLIE as in "
              "summary.json; balance: max |ETOTAL(t) - ETOTAL(0)| / ETOTAL(0)):",
              f"{'ppd':>4} {'v [m/s]':>8} {'ALLVD/E0':>9} {'ALLAE/E0':>9} {'AE/ALLIE':>9} {'failed/E0':>9} "
              f"{'balance':>8} {'R mean10':>9}  status   (failed/E0: the part of ALLVD + ALLAE in failed "
              "material)"]
    for p in ppds:
        for v in result["velocities"]:
            e = cases[p].get(v)
            if e is None:
                continue
            if e["status"] != "ok":
                lines.append(f"{p:4d} {v:8g} {'':>9} {'':>9} {'':>9} {'':>9} {'':>8} {'':>9}  "
                             f"{e['status']}: {e['cause']}")
                continue
            lines.append(f"{p:4d} {v:8g} {e['ALLVD_over_E0']:9.2%} {e['ALLAE_over_E0']:9.2%} "
                         f"{e['ALLAE_over_ALLIE']:9.2%} {_share(e.get('numerical_share_failed')):>9} "
                         f"{e['energy_balance_error']:8.3%} {e['R_mean']:9.4f}  ok")
    lines += ["", "Order against spacing h (f = C h^p, least squares over the resolutions) and R mean "
              "extrapolated to h -> 0 (Richardson, f = f0 + C h^p through three resolutions; '-': "
              "not monotone in h):",
              f"{'v [m/s]':>8} {'p ALLVD/E0':>11} {'p ALLAE/E0':>11} {'R extrap.':>10} {'p of R':>7}"]
    for v, e in result["per_velocity"].items():
        lines.append(f"{v:8g} {_f(e['order_ALLVD_over_E0'], '11.2f'):>11} "
                     f"{_f(e['order_ALLAE_over_E0'], '11.2f'):>11} "
                     f"{_f(e['R_mean_extrapolated'], '10.4g'):>10} {_f(e['R_mean_order'], '7.2f'):>7}")
    lines += ["", "Window by resolution (each from all its finished velocities):"]
    for p, w in result["windows"].items():
        lines.append(f"  ppd {p:>3}: " + (f"{w['text']}; velocities {_speeds(w['velocities'])}" if w
                                          else "fewer than 3 finished velocities"))
    for edge, x in result["window_extrapolated"].items():
        if x is not None:
            lines.append(f"  {edge} edge extrapolated to h -> 0: {x['value']:.0f} m/s (observed order "
                         f"{x['order']:.2f}; ppd {', '.join(str(p) for p in x['ppds'])} on their common "
                         f"velocities {_speeds(x['velocities'])})")
    lines += settled_text(result["window_settled"])
    failed = {p: v for p, v in result["failed"].items() if v}
    lines.append("No case failed at any resolution." if not failed else
                 "Failed cases: " + "; ".join(f"ppd {p}: " + ", ".join(f"{x:.0f} m/s" for x in v)
                                              for p, v in failed.items()))
    return "\n".join(lines)


def _speeds(vs) -> str:
    return ", ".join(f"{v:g}" for v in vs) + " m/s"


def settled_text(s: dict | None) -> list[str]:
    """The lines of the settled verdict (window_settled), naming the velocities both edges used."""
    if s is None:
        return []
    a, b = s["between"]
    head = f"Between ppd {a} and ppd {b}, on the velocities both finished ({_speeds(s['velocities'])}):"
    if s["settled"] is None:
        why = ("fewer than 3 shared velocities" if len(s["velocities"]) < 3
               else "the window of one is flat on them")
        return [f"{head} no verdict on the window ({why}); run both at the same velocities (-v)."]
    wa, wb = s["windows"]
    lines = [f"{head} lower edge {wa['lower']:.0f} -> {wb['lower']:.0f} m/s, upper edge {wa['upper']:.0f} -> "
             f"{wb['upper']:.0f} m/s; moved by at most {s['shift']:.0f} m/s: "
             f"{'settled' if s['settled'] else 'still moving'} (criterion {s['tolerance']:.0f} m/s)."]
    wide = {edge: b for edge, b in (s.get("brackets") or {}).items() if b and b[1] - b[0] > s["tolerance"]}
    if wide:
        where = "; ".join(f"the {edge} edge between {b[0]:g} and {b[1]:g} m/s" for edge, b in wide.items())
        lines.append(f"  The verdict is on edges interpolated across a gap wider than the criterion ({where}): "
                     f"add velocities inside the gap (-v) to place the edge to {s['tolerance']:.0f} m/s.")
    return lines


def convergence_table(folders: dict[int, Path], rise: float = 0.5) -> tuple[str, bool | None]:
    """Text table of convergence() and whether the window of the two finest resolutions agrees
    (on their common velocities; None when no verdict can be given)."""
    result = convergence(folders, rise)
    s = result["window_settled"]
    return convergence_text(result), None if s is None else s["settled"]


UNITS = {"velocities": "m/s", "window": "m/s", "lower": "m/s", "upper": "m/s", "value": "m/s",
         "window_seconds": "s", "shift": "m/s", "tolerance": "m/s", "brackets": "m/s",
         "ALLVD_over_E0": "1", "ALLAE_over_E0": "1", "ALLAE_over_ALLIE": "1", "energy_balance_error": "1",
         "numerical_share_failed": "1",
         "R_mean": "1", "order": "1 (exponent of the spacing h)", "ppds": "SPH particles per particle diameter"}


def write(result: dict, path: Path) -> Path:
    """Write a convergence() result as strict JSON (velocity and ppd keys as strings; NaN as null)."""
    def clean(x):
        if isinstance(x, dict):
            return {(f"{k:g}" if isinstance(k, float) else str(k)): clean(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [clean(v) for v in x]
        if isinstance(x, (float, np.floating)):
            return float(x) if math.isfinite(x) else None
        if isinstance(x, np.bool_):
            return bool(x)
        return x
    path = Path(path)
    path.write_text(json.dumps(dict(clean(result), units=UNITS), indent=1, allow_nan=False) + "\n")
    return path
