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
