# SPDX-License-Identifier: GPL-2.0-or-later
"""The critical-velocity window from R(v) (the Schmidt et al. (2006) estimate: analysis.schmidt).

The rule (README, "Critical window"; the report prints its inputs):
1. Take the finished velocities and their recovery coefficients R = ALLSE / (ALLPD + ALLFD).
2. R_min is the smallest R; the threshold is R_min * (1 + rise), rise = 0.5 by default:
   "R small" means within 50 % of its minimum.
3. The window is the contiguous velocity interval around the minimum where the piecewise-
   linear interpolation of R stays at or below the threshold; its edges are the interpolated
   crossings. Dips elsewhere below the threshold are reported, not joined.
4. An edge with no crossing inside the studied range is "open": R had not yet risen there, so
   the window may extend beyond the range. If R never exceeds the threshold, the curve is
   "flat" and no window is claimed.
This reproduces the seed's reasoning: R small inside, rising below and above.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

# the Schmidt et al. (2006) estimate lives in analysis/schmidt.py; re-exported for older callers
from .schmidt import SchmidtEstimate, schmidt_constants, schmidt_critical_velocity  # noqa: F401


@dataclass(frozen=True)
class Window:
    lower: float  # m/s
    upper: float  # m/s
    v_min: float  # m/s, velocity of the smallest R
    r_min: float
    threshold: float
    rise: float
    open_low: bool  # no crossing below: the window may extend below the range
    open_high: bool
    flat: bool  # R never rises above the threshold: no window can be told
    notes: tuple = field(default_factory=tuple)

    def describe(self) -> str:
        if self.flat:
            return (f"no window: R stays within {self.rise:.0%} of its minimum {self.r_min:.4g} "
                    "over the whole range (flat curve)")
        lo = f"{'at most ' if self.open_low else ''}{self.lower:.0f} m/s"
        hi = f"{'at least ' if self.open_high else ''}{self.upper:.0f} m/s"
        text = (f"from {lo} to {hi} (R_min = {self.r_min:.4g} at {self.v_min:.0f} m/s, "
                f"threshold {self.threshold:.4g})")
        if self.open_low or self.open_high:
            side = " and ".join(s for s, f in (("below", self.open_low), ("above", self.open_high)) if f)
            text += f"; R had not risen {side} the studied range"
        return text


def find_window(velocities, r, rise: float = 0.5) -> Window:
    v = np.asarray(velocities, dtype=float)
    r = np.asarray(r, dtype=float)
    keep = np.isfinite(r)
    v, r = v[keep], r[keep]
    order = np.argsort(v)
    v, r = v[order], r[order]
    if len(v) < 3:
        raise ValueError(f"need at least 3 finished velocities to find a window, have {len(v)}")
    k = int(np.argmin(r))
    r_min = float(r[k])
    thr = r_min * (1.0 + rise)
    if np.all(r <= thr):
        return Window(v[0], v[-1], float(v[k]), r_min, thr, rise, True, True, True)
    i = k
    while i > 0 and r[i - 1] <= thr:
        i -= 1
    j = k
    while j < len(v) - 1 and r[j + 1] <= thr:
        j += 1
    lower = _cross(v[i - 1], r[i - 1], v[i], r[i], thr) if i > 0 else float(v[0])
    upper = _cross(v[j], r[j], v[j + 1], r[j + 1], thr) if j < len(v) - 1 else float(v[-1])
    notes = []
    for idx in list(range(0, max(i - 1, 0))) + list(range(j + 2, len(v))):
        if r[idx] <= thr:
            notes.append(f"R = {r[idx]:.4g} at {v[idx]:.0f} m/s is also below the threshold, "
                         "separated from the window by a rise: not joined")
    return Window(lower, upper, float(v[k]), r_min, thr, rise, i == 0, j == len(v) - 1, False,
                  tuple(notes))


# m/s: how closely a window edge is placed; the resolution study calls a window settled when no
# edge moves more than this, and an edge interpolated across a wider gap between studied speeds
# is flagged (analysis/convergence.py, analysis/review.py)
EDGE_TOLERANCE = 50.0


def edge_bracket(velocities, edge: float) -> list | None:
    """[v_below, v_above] [m/s]: the studied speeds an interpolated window edge lies between;
    None where the edge is a studied speed or outside them (an open edge)."""
    vs = sorted(float(v) for v in velocities)
    for lo, hi in zip(vs, vs[1:]):
        if lo < edge < hi:
            return [lo, hi]
    return None


def _cross(v0, r0, v1, r1, thr) -> float:
    """Velocity where the segment (v0, r0)-(v1, r1) crosses thr."""
    if r1 == r0:
        return float(0.5 * (v0 + v1))
    return float(v0 + (thr - r0) * (v1 - v0) / (r1 - r0))

