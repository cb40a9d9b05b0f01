# SPDX-License-Identifier: GPL-2.0-or-later
"""Erosion: substrate mass removed and particle fragmentation against velocity (issue 13 item 4).

Read from the first and last dump frame of a case (SI; in 2D plane strain every mass is per
metre of thickness, kg/m, in 3D kg). One SPH particle of material M has the mass rho_M l0^dim
(l0 the study's lattice spacing), as the deck sets it (`set ... smd/mass/density`).

Connectivity. Two SPH particles of one body touch when their centres are closer than
LINK_DISTANCE (1.5 l0: the nearest and, in a square lattice, the diagonal neighbours, with some
room for stretching). Failed particles (JC damage D >= 1) carry no stress, so they hold nothing
together and are left out of the links.

Substrate mass removed: substrate SPH particles that are failed, or detached (not in the block
body: the largest connected piece of unfailed substrate), AND leaving: above the original
surface (the top face of the block, top row centres + l0/2) or moving away from the block (up)
faster than analysis.particles.REBOUND_FRACTION of the impact speed. A bulged crater lip that is
still attached does not count; failed material buried in the block (spall of reflected waves,
analysis.review) does not count either, it stays in the block.

Particle fragmentation, per powder particle: its fragments are the connected pieces of its
unfailed SPH particles; reported are their number, the mass fraction outside the largest one
(failed material included) and the failed mass fraction. SHATTERED when the largest fragment
holds less than SHATTER_FRACTION (0.5) of the particle's mass: then more of the particle is
debris than splat, and the particle cannot be said to deposit as one piece. A splat that only
sheds single SPH particles at its jet rim (a few per cent at 10 per diameter) is not shattered.

Erosion velocity of a (particle material, target material) pair: the lowest studied speed at
which the target loses more mass than the pair's particles deposit, or a particle of the pair
shatters. Deposited mass: the mass of the particles whose outcome is bonded (analysis.bonding);
with [bonding] off no particle deposits (the engine has no adhesion), so then any removed mass
counts as erosion. None when it happens at no studied speed ("open high").

Attribution in multi-particle layouts (seed: 3 Al over 3 Ti on Ti6Al4V). Each particle has a
target body (analysis.interface.target_bodies: the particle below whose footprint it overlaps,
else the substrate). A removed substrate SPH particle is attributed to the particle landing on
the substrate whose centre is laterally nearest to where the substrate particle started. A
particle target loses, to the particles landing on it, its debris (failed, or outside its
largest fragment) that started in its top cap (more than CAP_FRACTION of its radius above its
centre: the face they hit) and that leaves it: moves up, relative to the target's largest
fragment, faster than REBOUND_FRACTION of the impact speed (a deforming disc has no fixed
"original surface" to be above). Below the cap the debris is the target's own impact's: the Ti
discs of the seed fail at their contact with the block and at their rim from 300 m/s on, and
on seed-2d at 500 and 700 m/s every rim SPH particle that leaves upwards started at most half a
radius above the centre, at the side (measured). Failed material pressed between the two
particles stays and is not counted. Each such SPH particle is attributed to the landing
particle laterally nearest to where it started, as for the substrate.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .connectivity import clusters, largest
from .dumps import first_and_last_frames
from .interface import target_bodies
from .particles import REBOUND_FRACTION

LINK_DISTANCE = 1.5  # lattice spacings: SPH particles closer than this are connected
SHATTER_FRACTION = 0.5  # shattered: largest intact fragment below this fraction of the particle mass
FAILED = 1.0  # JC damage at failure
CAP_FRACTION = 0.5  # a particle target's debris counts when it started this many radii above its centre


@dataclass(frozen=True)
class Fragmentation:
    """What became of one powder particle at the end time."""
    label: str
    material: str
    target: str  # material of the body it lands on
    target_body: str  # label of that particle, or 'substrate'
    mass: float  # kg (kg/m in 2D)
    fragments: int  # connected pieces of unfailed SPH particles
    outside_fraction: float  # 1, mass outside the largest fragment (failed included) / particle mass
    failed_fraction: float  # 1, failed mass / particle mass

    @property
    def shattered(self) -> bool:
        return 1.0 - self.outside_fraction < SHATTER_FRACTION


@dataclass(frozen=True)
class CaseErosion:
    velocity: float  # m/s
    dimension: int
    substrate_removed: float  # kg (kg/m in 2D), failed or detached substrate that leaves
    substrate_removed_particles: int  # SPH particles
    substrate_failed: float  # kg (kg/m in 2D), every failed substrate SPH particle (removed or not)
    powder_mass: float  # kg (kg/m in 2D), all powder particles
    particles: tuple  # Fragmentation per powder particle
    removed_by_particle: dict = field(default_factory=dict)  # label -> target mass lost [kg or kg/m]
    deposited_by_particle: dict = field(default_factory=dict)  # label -> deposited mass [kg or kg/m]
    bonding: bool = False  # deposit from bond outcomes; False: no particle deposits

    @property
    def mass_unit(self) -> str:
        return "kg/m" if self.dimension == 2 else "kg"

    @property
    def removed_fraction(self) -> float:
        """Substrate mass removed / mass of all powder particles [1]."""
        return self.substrate_removed / self.powder_mass if self.powder_mass > 0 else math.nan

    @property
    def deposited(self) -> float:
        return float(sum(self.deposited_by_particle.values()))

    def state(self, label: str, fallback: str = "") -> str:
        """'shattered', 'eroding' (its target loses more than it deposits), else `fallback`
        (bonded / rebounded / stuck ... from the bond or rebound outcome)."""
        f = next(p for p in self.particles if p.label == label)
        if f.shattered:
            return "shattered"
        if self.removed_by_particle.get(label, 0.0) > self.deposited_by_particle.get(label, 0.0):
            return "eroding"
        return fallback

    def pair_eroding(self) -> dict:
        """{(material, target): the pair's target loses more than it deposits, or one shatters}."""
        out: dict = {}
        for key in {(p.material, p.target) for p in self.particles}:
            mine = [p for p in self.particles if (p.material, p.target) == key]
            lost = sum(self.removed_by_particle.get(p.label, 0.0) for p in mine)
            kept = sum(self.deposited_by_particle.get(p.label, 0.0) for p in mine)
            out[key] = lost > kept or any(p.shattered for p in mine)
        return out


def substrate_removed_mask(x0, x1, v1, failed, spacing: float, impact_speed: float, vert: int):
    """Substrate SPH particles that leave the block: (failed or detached) and (above the
    original surface or moving up faster than REBOUND_FRACTION of the impact speed). Arrays in
    one order: initial and final positions (n, d) [m], final velocities (n, d) [m/s] (None: not
    dumped), failed flags. Returns (removed mask, detached mask)."""
    intact = ~failed
    body = np.zeros(len(x1), bool)
    if intact.any():
        body[intact] = largest(clusters(x1[intact], LINK_DISTANCE * spacing))
    detached = intact & ~body
    surface = float(np.max(x0[:, vert])) + 0.5 * spacing
    above = x1[:, vert] > surface
    leaving = above
    if v1 is not None:
        leaving = above | (v1[:, vert] > REBOUND_FRACTION * abs(impact_speed))
    return (failed | detached) & leaving, detached


def fragmentation(x1, failed, spacing: float) -> tuple[int, float, float, np.ndarray]:
    """(fragments, mass fraction outside the largest, failed fraction, debris mask) of one body
    of equal SPH masses from its final positions [m] and failed flags; debris: failed or
    outside the largest fragment."""
    n = len(x1)
    if n == 0:
        return 0, math.nan, math.nan, np.zeros(0, bool)
    intact = ~failed
    if not intact.any():
        return 0, 1.0, 1.0, np.ones(n, bool)
    lab = clusters(x1[intact], LINK_DISTANCE * spacing)
    big = largest(lab)
    debris = np.ones(n, bool)
    debris[np.flatnonzero(intact)[big]] = False
    return int(len(np.unique(lab))), 1.0 - int(big.sum()) / n, float(failed.sum()) / n, debris


def case_erosion(case, folder: Path, study, bond_outcomes=None) -> CaseErosion | None:
    """Erosion of one finished case from its first and last dumps in `folder`; None without
    dumps or without a damage column. `bond_outcomes`: analysis.bonding.outcomes of the case
    ([] or None: no particle deposits)."""
    frames = first_and_last_frames(case, folder)
    if frames is None:
        return None
    f0, f1 = frames
    dim = study.dimension
    vert = dim - 1
    l0 = study.spacing
    o0, o1 = np.argsort(f0["id"]), np.argsort(f1["id"])
    types = f0["type"][o0]
    x0 = f0["x"][o0][:, :dim]
    x1 = f1["x"][o1][:, :dim]
    v1 = f1["v"][o1][:, :dim] if "v" in f1 else None
    failed = f1["c_dmg"][o1] >= FAILED - 1e-12
    labels = [p.label for p in study.particles]
    sub_type = len(labels) + 1

    def sph_mass(material):
        return study.materials[material].density * l0 ** dim

    bodies = target_bodies(study)
    mats = {p.label: p.material for p in study.particles}
    frags = []
    debris = np.zeros(len(types), bool)
    for k, p in enumerate(study.particles, start=1):
        mine = types == k
        n, out, fail, debris[mine] = fragmentation(x1[mine], failed[mine], l0)
        target = mats.get(bodies[p.label], study.substrate.material)
        frags.append(Fragmentation(p.label, p.material, target, bodies[p.label],
                                   sph_mass(p.material) * int(mine.sum()), n, out, fail))
    sub = types == sub_type
    removed, _ = substrate_removed_mask(x0[sub], x1[sub], None if v1 is None else v1[sub], failed[sub],
                                        l0, case.velocity, vert)
    m_sub = sph_mass(study.substrate.material)
    removed_all = np.zeros(len(types), bool)
    removed_all[sub] = removed
    lost = _attribute(study, bodies, x0, v1, types, debris, removed_all, frags, sph_mass, case.velocity)
    bonded = {o.label for o in (bond_outcomes or []) if o.bonded}
    deposited = {f.label: (f.mass if f.label in bonded else 0.0) for f in frags}
    return CaseErosion(case.velocity, dim, m_sub * int(removed.sum()), int(removed.sum()),
                       m_sub * int(failed[sub].sum()), float(sum(f.mass for f in frags)), tuple(frags),
                       lost, deposited, bonding=bool(bond_outcomes))


def _attribute(study, bodies, x0, v1, types, debris, removed_sub, frags, sph_mass, speed) -> dict:
    """label -> target mass lost [kg or kg/m], see the module docstring. x0: initial positions
    (n, d) [m]; v1: final velocities [m/s] (None: not dumped, then all upper-half debris
    counts); types; debris: per SPH particle, failed or outside its body's largest fragment
    (powder particles); removed_sub: removed substrate SPH particles (same order); speed:
    impact speed [m/s]."""
    vert = study.dimension - 1
    lat = [a for a in range(study.dimension) if a != vert]
    lost = {f.label: 0.0 for f in frags}
    index = {p.label: k for k, p in enumerate(study.particles, start=1)}
    for body in set(bodies.values()):
        landing = [p for p in study.particles if bodies[p.label] == body]
        if body == "substrate":
            mine = removed_sub
            mass = sph_mass(study.substrate.material)
        else:
            q = next(p for p in study.particles if p.label == body)
            own = types == index[body]
            mine = own & debris & (x0[:, vert] > q.centre[vert] + CAP_FRACTION * 0.5 * q.diameter)
            if v1 is not None and (own & ~debris).any():
                up = v1[:, vert] - np.mean(v1[own & ~debris, vert])
                mine &= up > REBOUND_FRACTION * abs(speed)
            mass = sph_mass(q.material)
        if not mine.any():
            continue
        centres = np.array([[p.centre[a] for a in lat] for p in landing])
        d2 = ((x0[mine][:, lat][:, None, :] - centres[None, :, :]) ** 2).sum(axis=2)
        nearest = np.argmin(d2, axis=1)
        for k, p in enumerate(landing):
            lost[p.label] += mass * int(np.sum(nearest == k))
    return lost


def study_erosion(res, study, bond_outcomes: dict | None = None) -> dict:
    """{velocity: CaseErosion or None} of the finished cases of a loaded study
    (analysis.sources.Results); `bond_outcomes` {v: [BondOutcome]} (None: computed)."""
    from coldspray.workflow.store import case_key

    from .bonding import outcomes
    out = {}
    for c in res.cases:
        if c.status != "ok":
            continue
        folder = res.folder / case_key(c.velocity)
        bonds = bond_outcomes.get(c.velocity) if bond_outcomes is not None else outcomes(c, study, folder)
        out[c.velocity] = case_erosion(c, folder, study, bonds)
    return out


def erosion_velocities(by_velocity: dict) -> dict:
    """{(material, target): lowest speed [m/s] at which the pair erodes, or None (open high)}
    from {v: CaseErosion or None}."""
    out: dict = {}
    for v in sorted(by_velocity):
        e = by_velocity[v]
        if e is None:
            continue
        for key, eroding in e.pair_eroding().items():
            out.setdefault(key, None)
            if eroding and out[key] is None:
                out[key] = float(v)
    return out


def pair_eroding(by_velocity: dict) -> dict:
    """{(material, target): {v [m/s]: the pair erodes}} from {v: CaseErosion or None}."""
    out: dict = {}
    for v in sorted(by_velocity):
        e = by_velocity[v]
        if e is not None:
            for key, eroding in e.pair_eroding().items():
                out.setdefault(key, {})[float(v)] = eroding
    return out


def erosion_bracket(eroding: dict) -> tuple[float, float]:
    """(fastest speed below the lowest eroding one that does not erode, lowest eroding speed)
    [m/s] from {v: erodes}: the interval in which the erosion velocity (the lowest speed at
    which the pair erodes) lies. NaN for a missing side: (nan, v) if the slowest speed already
    erodes, (v, nan) if none erodes."""
    hits = [v for v in sorted(eroding) if eroding[v]]
    if not hits:
        return (max(eroding) if eroding else math.nan, math.nan)
    below = [v for v in eroding if v < hits[0]]
    return (max(below) if below else math.nan, hits[0])
