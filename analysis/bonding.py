# SPDX-License-Identifier: GPL-2.0-or-later
"""Bonded or rebounded: the outcome of each particle from its interface bonds (issue 13 item 3).

With [bonding] enabled the thermo carries, per body, the SPH bonds its particles hold (IFBONDS)
and their contact pairs (IFPAIRS: overlapping or bonded partners of another body). At the end
time a particle is BONDED when it still holds at least one bond, its attached body does not move
away from its target faster than the rebound rule of analysis.particles (REBOUND_FRACTION of the
impact speed; a particle tearing its last bonds is not counted as deposited), and the bonds it
holds can stop it: its separation energy, 1/2 m_a v_rel^2 with m_a and v_rel the mass and the
vertical velocity away from the body it landed on of its attached body, is at most their fracture
capacity, bonds x G_c x l0^(dim-1) (the work that breaking every held bond from closed would take,
the cohesive law's area G_c over each bond's area l0^(dim-1) as pair coldspray/contact sets it; an
upper bound, since a stretched bond has spent part of it). The attached body is the particle's
largest cluster of SPH particles linked within the kernel support at the end (the splat, as
analysis.particles measures its flattening): fragments jetted off the rim fly away without
pulling on the bonds, so they count neither in m_a nor in v_rel (without dumps, or without
velocity columns in them, the whole particle's centre of mass stands in). The end time decides
nothing the bonds cannot hold beyond it. With

    bonded area fraction = IFBONDS / IFPAIRS   (bonded SPH pairs / contact pairs, at the end)

and REBOUNDED otherwise. The critical velocity of a (particle material, target material) pair
is the lowest impact speed at which every particle of that pair stays bonded, with every studied
speed above it bonded too; `critical_bracket` gives the interval bisection refines.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from coldspray.workflow.bonding import pair_bond
from coldspray.workflow.geometry import particle_mass_estimate
from .interface import target_bodies, targets
from .particles import REBOUND_FRACTION


@dataclass(frozen=True)
class BondOutcome:
    label: str
    material: str
    target: str
    bonded: bool
    area_fraction: float  # 1: bonded SPH pairs / contact pairs at the end (0 when none)
    bonds: float  # SPH bonds held at the end
    pairs: float  # contact pairs at the end
    final_velocity: float  # m/s, vertical velocity of the attached body, positive away from the target
    separation_energy: float = math.nan  # J (J/m in 2D): 1/2 m_a v_rel^2 moving away, else 0
    bond_capacity: float = math.nan  # J (J/m in 2D): bonds x G_c x l0^(dim-1)
    centre_velocity: float = math.nan  # m/s, the whole particle's vertical centre-of-mass velocity
    attached_fraction: float = math.nan  # 1: attached body's share of the particle's SPH particles

    @property
    def state(self) -> str:
        return "bonded" if self.bonded else "rebounded"

    @property
    def capacity_ratio(self) -> float:
        """1: separation energy over the held bonds' fracture capacity (> 1: they cannot stop it;
        inf for a particle moving away with no bond left; NaN when unknown)."""
        if self.separation_energy != self.separation_energy or self.bond_capacity != self.bond_capacity:
            return math.nan
        if self.bond_capacity > 0.0:
            return self.separation_energy / self.bond_capacity
        return math.inf if self.separation_energy > 0.0 else 0.0

    @property
    def capacity_text(self) -> str:
        """capacity_ratio as the tables print it: 'n/a', 'no bond' or 3 significant digits."""
        r = self.capacity_ratio
        return "n/a" if r != r else ("no bond" if r == math.inf else f"{r:.3g}")


def outcomes(case, study, folder=None, bodies: dict | None = None) -> list[BondOutcome]:
    """Per particle at the end time; [] when the case has no bond counts (bonding off). `folder`:
    the case folder, whose last dump gives each particle's attached body (without it, or without
    velocity columns in the dumps, the particle's centre of mass stands in for it); `bodies`:
    those bodies given instead, {label: (share of its SPH particles [1], vertical velocity [m/s])}."""
    if case.status != "ok" or not case.interface:
        return []
    tgt, below = targets(study), target_bodies(study)
    area = study.spacing ** (study.dimension - 1)  # m^2 (m in 2D): one bond's area
    if bodies is None:
        bodies = attached_bodies(case, folder, study) if folder is not None else {}
    out = []
    for p in study.particles:
        q = case.interface.get(f"p{p.label}", {})
        if "IFBONDS" not in q:
            return []
        bonds, pairs = float(q["IFBONDS"][-1]), float(q["IFPAIRS"][-1])
        vcm = _end_velocity(case, p.label)
        fraction, vfin = bodies.get(p.label, (1.0, vcm))
        # away from what it landed on: a particle target moves too; the held block's centre does not
        v_rel = vfin - (_end_velocity(case, below[p.label]) if below[p.label] != "substrate" else 0.0)
        e_sep = 0.5 * fraction * particle_mass_estimate(study, p) * max(v_rel, 0.0) ** 2
        cap = bonds * pair_bond(study.bonding, p.material, tgt[p.label]).fracture_energy * area
        leaving = vfin > REBOUND_FRACTION * abs(case.velocity)
        held = bonds > 0.0 and not leaving and not e_sep > cap
        out.append(BondOutcome(p.label, p.material, tgt[p.label], held,
                               bonds / pairs if pairs > 0 else 0.0, bonds, pairs, vfin, e_sep, cap,
                               vcm, fraction))
    return out


def attached_bodies(case, folder, study) -> dict:
    """{particle label: (share of its SPH particles in its attached body [1], that body's mean
    vertical velocity [m/s])} from the case's last dump in `folder`; {} without dumps or velocity
    columns. SPH particles of one powder particle carry equal masses, so the mean is the body's
    centre-of-mass velocity."""
    from .dumps import first_and_last_frames
    frames = first_and_last_frames(case, folder, column="v")
    return {} if frames is None else frame_bodies(frames[1], study)


def frame_bodies(last: dict, study) -> dict:
    """attached_bodies of one dump frame (analysis.dumps.read_frame, with velocity columns)."""
    from .particles import ATTACH_LINK, attached_body
    vert = study.dimension - 1
    out = {}
    for k, p in enumerate(study.particles, start=1):
        mine = last["type"] == k
        if not np.any(mine):
            continue
        x = last["x"][mine][:, :study.dimension]
        body = attached_body(x, ATTACH_LINK * study.spacing)
        out[p.label] = (float(np.mean(body)), float(np.mean(last["v"][mine][body][:, vert])))
    return out


def _end_velocity(case, label: str) -> float:
    """m/s, vertical centre-of-mass velocity of particle `label` at the end (NaN if not stored)."""
    vel = case.velocity_of.get(label)
    return float(vel[-1][-1]) if vel is not None and len(vel) else math.nan


def pair_bonded(by_velocity: dict) -> dict:
    """{(material, target): {v: every particle of the pair bonded at v}} from {v: [BondOutcome]}."""
    table: dict = {}
    for v, outs in by_velocity.items():
        for o in outs:
            key = (o.material, o.target)
            table.setdefault(key, {}).setdefault(v, True)
            table[key][v] = table[key][v] and o.bonded
    return table


def critical_bracket(bonded: dict) -> tuple[float, float]:
    """(highest rebounded speed below, lowest bonded speed) from {v: bonded}, where the bonded
    speed is the lowest above which every studied speed is bonded. NaN for a side that is
    missing: (nan, v) if the slowest speed already bonds, (v, nan) if none bonds."""
    vs = sorted(bonded)
    lo_bonded = math.nan
    for v in reversed(vs):
        if not bonded[v]:
            break
        lo_bonded = v
    below = [v for v in vs if not bonded[v] and (math.isnan(lo_bonded) or v < lo_bonded)]
    return (max(below) if below else math.nan, lo_bonded)


def describe_critical(v: float, studied, bonded: dict | None = None) -> str:
    """What `coldspray critical` prints for one pair: the critical velocity v [m/s] (the bonded
    end of the bracket; NaN when no speed has every faster one bonded) against the studied speeds
    [m/s], and {v: bonded} of every speed run when known. An open bracket says so, and which
    study field to extend; a fastest speed that tears loose while slower ones bond is named."""
    held = sorted(s for s, b in (bonded or {}).items() if b)
    if math.isnan(v) and held:
        top = max(bonded)
        return (f"none: {', '.join(f'{s:g}' for s in held)} m/s stay bonded but the fastest speed run, "
                f"{top:g} m/s, does not, so no speed has every faster one bonded (the particle tears "
                "loose at speed); `coldspray interface` shows the bonds each case held")
    if math.isnan(v):
        return (f"above {max(studied):g} m/s: no studied speed bonds, so the bracket is open high; add a "
                "faster speed to the study's `velocities` ([study] table) and run `coldspray critical` again")
    # bonded speeds below a rebounding one under v: the particle also stays at a slower speed,
    # so v depends on which speeds were run (a torn case between two held ones)
    early = [s for s in held if s < v]
    torn = sorted(s for s, b in (bonded or {}).items() if not b and early and early[0] < s < v)
    also = (f" ({', '.join(f'{s:g}' for s in early)} m/s also stays bonded, but "
            f"{', '.join(f'{s:g}' for s in torn)} m/s above it does not: bonding is not monotone in "
            "speed here, and the value is the lowest speed from which every faster one run stays)"
            if torn else "")
    if v <= min(studied):
        return (f"at most {v:g} m/s: the slowest studied speed already bonds, so the bracket is open low "
                "(no rebounding speed below it); add a lower speed to the study's `velocities` ([study] "
                "table) and run `coldspray critical` again")
    return f"{v:g} m/s{also}"


def critical_velocities(by_velocity: dict) -> dict:
    """{(material, target): lowest studied speed [m/s] from which the pair stays bonded}
    (NaN when no studied speed bonds)."""
    return {k: critical_bracket(b)[1] for k, b in pair_bonded(by_velocity).items()}


# Pairs the criterion can bond: overlapping, i.e. closer than rc_i + rc_j, and the deck gives every
# particle the contact radius 0.5 x spacing (workflow/deck.py). A wider reach counts rim pairs that
# sit 1.05-1.09 spacings apart and never touch: with 1.1 the Cu/Cu calibration read 1.41 at 600 m/s
# where no bond ever formed (docs/validation.md, "Why 1.41 did not bond at 600 m/s").
ONSET_REACH = 1.0  # lattice spacings


def onset_strain(x, types, ep, spacing: float, reach: float = ONSET_REACH) -> float:
    """[1] the highest threshold at which a bond could form in this frame: the maximum over pairs
    of SPH particles of different bodies (types) closer than reach x spacing [m] (default: in
    contact) of the smaller of their two plastic strains (the criterion needs both at the
    threshold while the pair overlaps). Plastic strain never decreases but contacts open and
    close, so the value of a run without bonds is the maximum over its frames, a lower bound of
    the maximum over its steps; 0 when no pair is that close. x: (n, dim) positions [m]; types,
    ep: (n,)."""
    x, types, ep = np.asarray(x, float), np.asarray(types), np.asarray(ep, float)
    best = 0.0
    kinds = np.unique(types)
    for a in kinds[:-1]:  # each body against every body of a higher type, once
        mine, other = types == a, types > a
        xo, eo = x[other], ep[other]
        for xi, ei in zip(x[mine], ep[mine]):
            close = np.sum((xo - xi) ** 2, axis=1) < (reach * spacing) ** 2
            if np.any(close):
                best = max(best, float(min(ei, np.max(eo[close]))))
    return best


@dataclass(frozen=True)
class BondRing:
    """Where a particle's bonds sit at the end time, as lateral distances from its axis of flight
    (the lateral centre of its SPH particles in the first dump frame) over its initial radius R0."""
    label: str
    holders: int  # SPH particles of the particle holding at least one bond
    inner: float  # 1: smallest distance of a holder / R0 (NaN without holders)
    outer: float  # 1: largest distance of a holder / R0 (NaN without holders)
    # m/s, vertical, positive away from the target (up): mean velocity of the holders that have a
    # bonded floor (the other bodies' bond-holding SPH particles within FLOOR_REACH spacings), and
    # the mean of their floors' velocities; NaN without holders, spacing or velocity columns
    holder_velocity: float = math.nan
    floor_velocity: float = math.nan

    @property
    def opening_velocity(self) -> float:
        """m/s: holders' velocity relative to the bonded floor (> 0: the interface opens)."""
        return self.holder_velocity - self.floor_velocity


# spacings: a bond joins SPH particles of two bodies in contact (centres about one spacing apart);
# 1.5 takes in a partner at a slanted rim without reaching the next row of the target
FLOOR_REACH = 1.5


def bond_ring(first: dict, last: dict, particle_type: int, dimension: int,
              spacing: float | None = None) -> BondRing | None:
    """The bonded zone of the particle of LAMMPS type `particle_type` from a case's first and last
    dump frames (analysis.dumps.read_frame); None when the dumps carry no bond counts (runs
    without bonding, or written before the `bonds` column). Cold-spray splats bond in a ring at
    their rim first (the jet), the south pole last: inner near 1 is a rim-only bond. With the
    SPH spacing [m] and velocity columns, also the vertical velocities of the holders and of the
    floor they are bonded to: the particle's own centre-of-mass velocity is measured against a
    held block at rest, but the crater floor may still spring back with it."""
    if "bonds" not in last:
        return None
    vert = dimension - 1
    lateral = [a for a in range(dimension) if a != vert]
    o0, o1 = np.argsort(first["id"]), np.argsort(last["id"])
    mine = first["type"][o0] == particle_type
    x0 = first["x"][o0][mine][:, lateral]
    x1 = last["x"][o1][mine][:, lateral]
    axis = x0.mean(axis=0)
    r0 = float(np.max(np.linalg.norm(x0 - axis, axis=1)))  # m: to the outermost SPH centre
    held = last["bonds"][o1][mine] > 0.0
    if not np.any(held) or not r0 > 0.0:
        return BondRing(str(particle_type), int(np.count_nonzero(held)), math.nan, math.nan)
    r = np.linalg.norm(x1[held] - axis, axis=1) / r0
    ring = BondRing(str(particle_type), int(np.count_nonzero(held)), float(np.min(r)), float(np.max(r)))
    if spacing is None or not spacing > 0.0 or "v" not in last:
        return ring
    xl, vl, tl, bl = last["x"][o1], last["v"][o1][:, vert], last["type"][o1], last["bonds"][o1]
    xh, vh = xl[mine][held], vl[mine][held]
    other = (tl != particle_type) & (bl > 0.0)
    xo, vo = xl[other], vl[other]
    # per holder, the other bodies' bond holders within reach: the floor under that holder, so
    # that holder and floor are compared where they meet (the splat's centre and rim move apart)
    hv, fv = [], []
    for xi, vi in zip(xh, vh):  # holders are at most a few hundred: a direct distance test is enough
        near = np.sum((xo - xi) ** 2, axis=1) <= (FLOOR_REACH * spacing) ** 2
        if np.any(near):
            hv.append(vi)
            fv.append(float(np.mean(vo[near])))
    if not hv:
        return replace(ring, holder_velocity=float(np.mean(vh)))
    return replace(ring, holder_velocity=float(np.mean(hv)), floor_velocity=float(np.mean(fv)))


def case_rings(case, folder, study, dimension: int) -> dict:
    """{particle label: BondRing} of one case from its first and last dumps in `folder` (the case
    folder); {} when the dumps carry no bond counts (bonding off) or are missing."""
    from .dumps import first_and_last_frames
    frames = first_and_last_frames(case, folder, column="bonds")
    if frames is None or study is None:
        return {}
    out = {}
    for k, p in enumerate(study.particles, start=1):
        ring = bond_ring(frames[0], frames[1], k, dimension, spacing=study.spacing)
        if ring is not None:
            out[p.label] = replace(ring, label=p.label)
    return out


def floor_text(ring) -> str:
    """The bonded floor's and the holders' vertical velocities as the tables print them [m/s]."""
    if ring is None or ring.floor_velocity != ring.floor_velocity:
        return "-"
    return f"{ring.floor_velocity:+.1f} / {ring.holder_velocity:+.1f}"


def ring_text(ring) -> str:
    """A bonded ring as the tables print it: inner-outer r/R0, '-' without one."""
    if ring is None or ring.inner != ring.inner:
        return "-"
    return f"{ring.inner:.2f}-{ring.outer:.2f}"
