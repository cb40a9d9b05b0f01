# SPDX-License-Identifier: GPL-2.0-or-later
"""Coefficient of restitution of each particle: its centre-of-mass velocity after impact over
before, along the impact direction (positive: moving away from the substrate, a rebound)."""
from __future__ import annotations

import numpy as np

from coldspray.workflow.store import CaseData

SETTLE_WINDOW = 5e-9  # s, the end window over which a measured e must have stopped changing


def restitution(case: CaseData) -> dict[str, float]:
    out = {}
    for label, vel in case.velocity_of.items():
        v0, v1 = vel[0, -1], vel[-1, -1]
        out[label] = float(-v1 / v0) if v0 != 0.0 else float("nan")
    return out


def restitution_drift(time, vertical_velocity, window: float = SETTLE_WINDOW) -> float:
    """e(t_end) - e(t_end - window) [1], e(t) = -v(t) / v(0) of a particle's vertical
    centre-of-mass velocity [m/s] against time [s]: about zero once the particle has left the
    target; positive while it is still being pushed off (the run ended before the rebound did),
    negative while something still holds it back."""
    t = np.asarray(time, dtype=float)
    v = np.asarray(vertical_velocity, dtype=float)
    if v[0] == 0.0 or t[-1] - t[0] < window:
        return float("nan")
    v_before = float(np.interp(t[-1] - window, t, v))
    return float(-(v[-1] - v_before) / v[0])


def rebound_peak(time, vertical_velocity) -> tuple[float, float, float]:
    """(t_turn [s], e_peak [1], t_peak [s]) of a particle's vertical centre-of-mass velocity [m/s]
    against time [s]: the first time it turns from moving in (v(0) < 0 side) to moving out, and
    the largest e(t) = -v(t) / v(0) after it, with its time; all NaN if it never turns. Where the
    particle is held back after its push-off (docs/validation.md, "What holds the rebound back")
    e_peak is the speed it had when the push ended, the end-time e what was left of it."""
    if vertical_velocity[0] == 0.0:
        return (float("nan"),) * 3
    t = np.asarray(time, dtype=float)
    e = -np.asarray(vertical_velocity, dtype=float) / float(vertical_velocity[0])
    out = np.nonzero((e[:-1] <= 0.0) & (e[1:] > 0.0))[0]
    if not len(out):
        return (float("nan"),) * 3
    k = out[0]
    t_turn = float(t[k] - e[k] * (t[k + 1] - t[k]) / (e[k + 1] - e[k]))
    j = k + 1 + int(np.argmax(e[k + 1:]))
    return t_turn, float(e[j]), float(t[j])
