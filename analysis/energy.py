# SPDX-License-Identifier: GPL-2.0-or-later
"""Energy partition and the recovery coefficient (seed, section 3).

The seed calls plastic plus friction dissipation the bonding energy and stored elastic strain
energy the rebound energy, and defines the recovery coefficient R = ALLSE / (ALLPD + ALLFD):
small R means the impact energy was dissipated rather than stored to drive a rebound.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coldspray.workflow.store import CaseData


@dataclass(frozen=True)
class Partition:
    """Energies of one group at the end time, in the study's energy unit (J or J/m)."""
    group: str
    ALLKE: float
    ALLSE: float
    ALLPD: float
    ALLFD: float
    ALLVD: float
    ALLCE: float

    @property
    def recovery(self) -> float:
        return recovery_coefficient(self.ALLSE, self.ALLPD, self.ALLFD)


def recovery_coefficient(allse: float, allpd: float, allfd: float) -> float:
    """R = ALLSE / (ALLPD + ALLFD); NaN when nothing was dissipated."""
    bonding = allpd + allfd
    return float(allse / bonding) if bonding > 0.0 else float("nan")


def final_partition(case: CaseData, group: str = "total") -> Partition:
    ch = case.energy[group]

    def last(name):
        arr = ch.get(name)
        return float(arr[-1]) if arr is not None and len(arr) else 0.0

    return Partition(group=group, ALLKE=last("ALLKE"), ALLSE=last("ALLSE"), ALLPD=last("ALLPD"),
                     ALLFD=last("ALLFD"), ALLVD=last("ALLVD"), ALLCE=last("ALLCE"))


def energy_balance_error(case: CaseData) -> float:
    """max over time of |ETOTAL(t) - ETOTAL(0)| / ETOTAL(0), for the whole system."""
    et = case.energy["total"]["ETOTAL"]
    return float(np.max(np.abs(et - et[0])) / abs(et[0]))


def recovery_curve(cases: list[CaseData], group: str = "total", statistic: str = "end",
                   window: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(velocities [m/s], R [1]) of the finished cases, sorted by velocity. statistic 'end'
    (the end-time value, the default here) or 'mean', 'min', 'max' over the last `window` s
    (analysis.recovery; the critical window uses 'mean')."""
    from .recovery import DEFAULT_WINDOW
    from .recovery import recovery_curve as _curve
    return _curve(cases, group, statistic=statistic, window=window or DEFAULT_WINDOW)


# channels that are totals of others: not added again when the channels are summed
AGGREGATES = ("ETOTAL", "ALLIE")
# channels that are parts of others (ALLVD and ALLAE held by failed material): not added either
PARTS = ("ALLVDF", "ALLAEF")
NOT_ADDED = AGGREGATES + PARTS
# channels that enter ETOTAL with a minus sign (work done on the system by the boundary)
NEGATIVE = ("ALLWK",)
# display order; channels of the store that are not listed here follow in the store's order
ORDER = ("ALLKE", "ALLSE", "ALLPD", "ALLFD", "ALLVD", "ALLAE", "ALLDMD", "ALLCE", "ALLTW", "ALLWK",
         "ALLIE", "ETOTAL", "ALLVDF", "ALLAEF")


def channels(case: CaseData, group: str = "total") -> list[str]:
    """Every channel the store holds for a group, in display order (none assumed)."""
    have = list(case.energy.get(group, {}))
    return [c for c in ORDER if c in have] + [c for c in have if c not in ORDER]


def balance_terms(case: CaseData, group: str = "total") -> dict[str, np.ndarray]:
    """The terms whose sum is ETOTAL, each with its sign: every stored channel except the
    aggregates (ETOTAL, ALLIE) and the parts (ALLVDF, ALLAEF), boundary work as -ALLWK."""
    e = case.energy[group]
    out = {}
    for ch in channels(case, group):
        if ch in NOT_ADDED:
            continue
        out[f"-{ch}" if ch in NEGATIVE else ch] = -np.asarray(e[ch]) if ch in NEGATIVE else np.asarray(e[ch])
    return out


def channel_sum(case: CaseData, group: str = "total") -> np.ndarray:
    """Sum of the signed terms over time; equals ETOTAL when nothing is missing."""
    terms = balance_terms(case, group)
    return np.sum(list(terms.values()), axis=0) if terms else np.zeros(len(case.time))


# ALLIE, the internal energy: one definition for summary.json, the report, `coldspray convergence`
# and bench/numerical_dissipation.py, equal to the ALLIE channel the coldspray engine stores (and
# on the stock engine to its ALLSE + ALLPD). Friction (ALLFD) and contact (ALLCE) energy are not in
# it: they are terms of ETOTAL of their own, as ALLFD is in Abaqus. See docs/abaqus.md.
INTERNAL = ("ALLSE", "ALLPD", "ALLVD", "ALLAE", "ALLDMD", "ALLTW")


def internal_energy(case: CaseData, group: str = "total") -> np.ndarray:
    """ALLIE over time [J or J/m]: ALLSE + ALLPD + ALLVD + ALLAE + ALLDMD + ALLTW, those present."""
    e = case.energy[group]
    present = [np.asarray(e[c]) for c in INTERNAL if c in e]
    return np.sum(present, axis=0) if present else np.zeros(len(case.time))


def hourglass_ratio(case: CaseData, group: str = "total") -> float:
    """ALLAE / ALLIE at the end time [1] (Abaqus' check of the hourglass control), ALLIE as
    internal_energy; 0 without an ALLAE channel, NaN when ALLIE <= 0."""
    e = case.energy[group]
    allie = float(internal_energy(case, group)[-1])
    ae = float(e["ALLAE"][-1]) if "ALLAE" in e else 0.0
    return ae / allie if allie > 0 else float("nan")


def numerical_share(case: CaseData) -> float:
    """(ALLVD + ALLAE) / E0 at the end time, E0 the initial kinetic energy (total group)."""
    e = case.energy["total"]
    e0 = float(e["ALLKE"][0]) if "ALLKE" in e else 0.0
    num = sum(float(e[c][-1]) for c in ("ALLVD", "ALLAE") if c in e)
    return num / e0 if e0 > 0 else float("nan")


def numerical_share_failed(case: CaseData) -> float:
    """(ALLVDF + ALLAEF) / E0 at the end time: the part of numerical_share held by SPH particles
    failed (JC D = 1) by then; NaN for a store without those channels (stock engine, older runs)."""
    e = case.energy["total"]
    e0 = float(e["ALLKE"][0]) if "ALLKE" in e else 0.0
    if "ALLVDF" not in e or e0 <= 0:
        return float("nan")
    return (float(e["ALLVDF"][-1]) + float(e["ALLAEF"][-1] if "ALLAEF" in e else 0.0)) / e0

