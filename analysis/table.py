# SPDX-License-Identifier: GPL-2.0-or-later
"""The text tables `coldspray analyse` prints: one row per velocity, units in every header.

1. every energy channel the store holds for the whole system at the end time, their signed
   sum (ALLWK with a minus sign, the aggregates ETOTAL and ALLIE not added) beside ETOTAL;
2. R at the end time and its mean, min and max over the last 10 ns, the numerical share
   (ALLVD + ALLAE) / E0, the energy balance error, what each particle did;
3. R per body group (end and mean).
"""
from __future__ import annotations

from .energy import (NEGATIVE, NOT_ADDED, PARTS, channel_sum, channels, energy_balance_error, numerical_share,
                     numerical_share_failed)
from .particles import outcome_of_velocity
from .recovery import DEFAULT_WINDOW, recovery_stats
from .sources import Results


def _ok(res: Results):
    return [c for c in sorted(res.cases, key=lambda c: c.velocity) if c.status == "ok" and "total" in c.energy]


def all_channels(res: Results, group: str = "total") -> list[str]:
    """Union of the channels of the finished cases, in display order."""
    out = []
    for c in _ok(res):
        for ch in channels(c, group):
            if ch not in out:
                out.append(ch)
    return out


def sum_expression(chans) -> str:
    """'ALLKE + ALLSE + ... - ALLWK': how the channels add up to ETOTAL."""
    text = ""
    for c in chans:
        if c in NOT_ADDED:
            continue
        sign = "-" if c in NEGATIVE else "+"
        text += (f" {sign} " if text else ("-" if sign == "-" else "")) + c
    return text


def energy_table(res: Results, r_window: float = DEFAULT_WINDOW) -> str:
    u = res.energy_unit
    chans = all_channels(res)
    w = 11
    head = f"{'v [m/s]':>8} {'status':>7} " + " ".join(f"{c:>{w}}" for c in chans) + \
        f" {'sum':>{w}} {'sum-ETOTAL':>{w}}"
    lines = [f"Energy partition at the end time, whole system [{u}]: every channel in the store; "
             f"sum = {sum_expression(chans)} ({', '.join(c for c in chans if c in NOT_ADDED)} not added: "
             f"totals{' and parts' if any(c in PARTS for c in chans) else ''} of the others)",
             head, "-" * len(head)]
    for c in sorted(res.cases, key=lambda c: c.velocity):
        if c.status != "ok" or "total" not in c.energy:
            lines.append(f"{c.velocity:8.0f} {c.status.upper():>7}  {c.cause}")
            continue
        e = c.energy["total"]
        cells = [f"{e[ch][-1]:{w}.4e}" if ch in e else f"{'-':>{w}}" for ch in chans]
        s = float(channel_sum(c)[-1])
        diff = s - float(e["ETOTAL"][-1]) if "ETOTAL" in e else float("nan")
        lines.append(f"{c.velocity:8.0f} {'ok':>7} " + " ".join(cells) + f" {s:{w}.4e} {diff:{w}.2e}")
    lines.append("")
    win = f"{r_window * 1e9:g} ns"
    head2 = (f"{'v [m/s]':>8} {'R end':>8} {'R mean':>8} {'R min':>8} {'R max':>8} "
             f"{'(VD+AE)/E0':>10} {'failed':>7} {'dE/E0 [%]':>9}  particles: restitution [1], outcome")
    lines += [f"Recovery coefficient R = ALLSE / (ALLPD + ALLFD) [1]: at the end time and mean, min, max over "
              f"the last {win} (the window uses the mean); numerical share (ALLVD + ALLAE) / E0 at the end "
              "(E0 = initial kinetic energy), the part of it held by failed SPH particles (JC D = 1; ALLVDF + ALLAEF); "
              "energy balance error max |ETOTAL - ETOTAL0| / ETOTAL0:",
              head2, "-" * len(head2)]
    for c in _ok(res):
        s = recovery_stats(c, "total", r_window)
        parts = []
        for k, vel in c.velocity_of.items():
            v0, v1 = vel[0, -1], vel[-1, -1]
            e = -v1 / v0 if v0 else float("nan")
            parts.append(f"{k}:{e:+.2f} {outcome_of_velocity(v0, v1)}")
        lines.append(f"{c.velocity:8.0f} {s.end:8.4f} {s.mean:8.4f} {s.min:8.4f} {s.max:8.4f} "
                     f"{100 * numerical_share(c):9.1f}% {_percent(numerical_share_failed(c)):>7} "
                     f"{100 * energy_balance_error(c):9.3f}  " + ", ".join(parts))
    groups = _groups(res)
    if groups:
        lines.append("")
        lines.append(f"R per body group [1], at the end time / mean over the last {win}:")
        lines.append(f"{'v [m/s]':>8} " + " ".join(f"{g:>17}" for g in groups))
        for c in _ok(res):
            cells = []
            for g in groups:
                st = recovery_stats(c, g, r_window)
                cells.append(f"{st.end:8.4f}/{st.mean:<8.4f}")
            lines.append(f"{c.velocity:8.0f} " + " ".join(f"{x:>17}" for x in cells))
    return "\n".join(lines)


def _percent(x: float) -> str:
    return "-" if x != x else f"{100 * x:.1f}%"


def notes(res: Results) -> str:
    for c in res.cases:
        if c.energy_notes:
            return "\n".join(f"  {k}: {v}" for k, v in c.energy_notes.items())
    return ""


def _groups(res: Results) -> list[str]:
    for c in res.cases:
        if c.status == "ok":
            return [g for g in c.energy if g != "total"]
    return []
