# SPDX-License-Identifier: GPL-2.0-or-later
"""What each particle did: rebounded, stuck or still approaching, crater depth, flattening,
peak plastic strain, peak temperature.

Measured on the first and last dump frames of a case (positions in metres):
- outcome: "rebounded" when the particle's final centre-of-mass velocity points away from the
  substrate faster than REBOUND_FRACTION of the impact speed, "approaching" when it still moves
  towards the substrate that fast (the impact is not over at the end time), else "stuck" (at
  rest on the target; the engine has no adhesion model, so this is not a bond strength);
- crater depth [m]: deepest point of the substrate surface (SPH particles that started in
  the top layer) below its original level, at the end; per case (anywhere), and per particle
  (within the particle's final lateral extent, whether it touches the substrate or rests on
  another particle);
- flattening ratio [1]: final lateral extent of the particle's attached body (its largest
  cluster of SPH particles linked within ATTACH_LINK spacings: beyond the kernel's reach of the
  rest, a detached jet fragment no longer belongs to the splat) over its initial extent;
- attached-body restitution [1]: the attached body's mean vertical velocity in the last dump over
  the impact speed, beside the centre-of-mass restitution: debris leaving a fragmenting particle
  (or a jet torn off a splat at rest) moves the centre of mass but is not the particle's rebound;
  with the attached body's share of the particle's SPH particles;
- peak plastic strain [1]: largest equivalent plastic strain in the particle at the end
  (plastic strain only grows, so the end value is the peak);
- peak temperature [K]: hottest SPH particle of the particle over the dump frames; needs an
  engine with temperature; the stock engine has none (NaN).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from coldspray.workflow.store import CaseData

from .connectivity import clusters, largest
from .dumps import read_frame

REBOUND_FRACTION = 0.02
# SPH particles farther apart than this (in lattice spacings) are not linked in the attached body:
# the kernel support of the decks is 2 spacings (workflow.deck), so a fragment beyond it exerts
# no body force on the splat. A slid rim tip 18.9 um out of a 16.5 um Cu splat at 605 m/s, 5
# spacings from the rest, set the largest extent to 2.3 diameters (docs/validation.md).
ATTACH_LINK = 2.0


@dataclass(frozen=True)
class ParticleOutcome:
    label: str
    restitution: float  # 1
    final_velocity: float  # m/s, vertical, positive away from the substrate
    rebounds: bool
    flattening: float  # 1
    peak_plastic_strain: float  # 1
    peak_temperature: float  # K (NaN when the engine has no temperature)
    impact_speed: float = float("nan")  # m/s, initial speed towards the substrate
    crater_depth: float = float("nan")  # m, substrate surface below the particle's footprint
    attached_velocity: float = float("nan")  # m/s, vertical, up: the attached body's mean (last dump)
    attached_fraction: float = float("nan")  # 1, the attached body's share of the SPH particles

    @property
    def attached_restitution(self) -> float:
        """The attached body's rebound speed over the impact speed [1] (positive: moving away)."""
        return self.attached_velocity / self.impact_speed if self.impact_speed > 0 else float("nan")

    @property
    def outcome(self) -> str:
        """'rebounded', 'approaching' or 'stuck' (see the module docstring)."""
        limit = REBOUND_FRACTION * self.impact_speed if self.impact_speed == self.impact_speed else 0.0
        if self.rebounds or self.final_velocity > limit:
            return "rebounded"
        if self.final_velocity < -limit:
            return "approaching"
        return "stuck"


@dataclass(frozen=True)
class CaseOutcome:
    velocity: float
    crater_depth: float  # m
    particles: tuple

    @property
    def rebound_fraction(self) -> float:
        return float(np.mean([p.rebounds for p in self.particles])) if self.particles else float("nan")


def case_outcome(case: CaseData, folder: Path, dimension: int) -> CaseOutcome | None:
    """Outcome of a finished case whose dumps are in `folder`; None without dumps."""
    if case.status != "ok" or not case.frames:
        return None
    first = folder / case.frames[0][3]
    last = folder / case.frames[-1][3]
    if not (first.is_file() and last.is_file()):
        return None
    f0, f1 = read_frame(first), read_frame(last)
    vert = dimension - 1
    labels = sorted(case.velocity_of, key=lambda s: int(s) if s.isdigit() else s)
    sub_type = len(labels) + 1
    order0, order1 = np.argsort(f0["id"]), np.argsort(f1["id"])
    x0, x1 = f0["x"][order0], f1["x"][order1]
    types = f0["type"][order0]
    spacing = lattice_spacing(x0[types == sub_type])
    top = (types == sub_type) & (x0[:, vert] > -spacing)
    crater = float(max(0.0, -np.min(x1[top, vert]))) if np.any(top) else float("nan")
    out = []
    for k, lab in enumerate(labels, start=1):
        mine = types == k
        v = case.velocity_of[lab][:, -1]
        e = float(-v[-1] / v[0]) if v[0] else float("nan")
        lateral = [a for a in range(dimension) if a != vert]
        w0 = max(np.ptp(x0[mine][:, a]) for a in lateral) + spacing
        body = x1[mine]
        held = attached_body(body, ATTACH_LINK * spacing) if spacing > 0 else np.ones(len(body), bool)
        body = body[held]
        w1 = max(np.ptp(body[:, a]) for a in lateral) + spacing
        v_att = float(np.mean(f1["v"][order1][mine][held][:, vert])) if "v" in f1 and held.any() else float("nan")
        epl = f1["c_epl"][order1][mine]
        temp = _peak_over_frames(folder, case, "temperature", mine, f0, f1)
        under = top.copy()
        for a in lateral:
            under &= (x1[:, a] >= np.min(x1[mine][:, a])) & (x1[:, a] <= np.max(x1[mine][:, a]))
        crater_k = float(max(0.0, -np.min(x1[under, vert]))) if np.any(under) else 0.0
        out.append(ParticleOutcome(
            label=lab, restitution=e, final_velocity=float(v[-1]),
            rebounds=bool(v[-1] > REBOUND_FRACTION * abs(v[0])),
            flattening=float(w1 / w0), peak_plastic_strain=float(np.max(epl)) if epl.size else float("nan"),
            peak_temperature=temp, impact_speed=float(abs(v[0])), crater_depth=crater_k,
            attached_velocity=v_att, attached_fraction=float(held.mean()) if held.size else float("nan")))
    return CaseOutcome(velocity=case.velocity, crater_depth=crater, particles=tuple(out))


def outcome_of_velocity(v0: float, v1: float, fraction: float = REBOUND_FRACTION) -> str:
    """'rebounded', 'approaching' or 'stuck' from the vertical centre-of-mass velocity at the
    start (v0, towards the substrate) and at the end (v1) [m/s]."""
    limit = fraction * abs(v0)
    if v1 > limit:
        return "rebounded"
    if v1 < -limit:
        return "approaching"
    return "stuck"


def _peak_over_frames(folder: Path, case: CaseData, column: str, mine, f0, f1) -> float:
    """Largest value of a dump column over the particle's SPH particles and all dump frames
    (NaN when the dumps have no such column). `mine` selects in id order of the first frame."""
    if column not in f1:
        return float("nan")
    ids = np.sort(f0["id"])[mine]
    peak = -np.inf
    for *_, name in case.frames:
        path = folder / name
        f = f1 if name == case.frames[-1][3] else (f0 if name == case.frames[0][3] else
                                                    (read_frame(path) if path.is_file() else None))
        if f is None or column not in f:
            continue
        sel = np.isin(f["id"], ids)
        if np.any(sel):
            peak = max(peak, float(np.max(f[column][sel])))
    return float(peak) if np.isfinite(peak) else float("nan")


def attached_body(x: np.ndarray, link: float) -> np.ndarray:
    """Mask of the largest cluster of the points x (n, dim) [m], two points linked when closer
    than `link` [m]."""
    return largest(clusters(x, link))


def lattice_spacing(x: np.ndarray) -> float:
    """Lattice spacing of a block of SPH particles (smallest nonzero coordinate step)."""
    steps = []
    for a in range(x.shape[1]):
        u = np.unique(np.round(x[:, a], 12))
        if len(u) > 1:
            steps.append(np.min(np.diff(u)))
    return float(min(steps)) if steps else 0.0
