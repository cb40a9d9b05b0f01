# SPDX-License-Identifier: GPL-2.0-or-later
"""Pure parts of the deposition DEM: the sampled feed, the LAMMPS set-up commands and the splat
geometry. SI units (m, s, kg, m/s, Pa). The runner (workflow/deposition_runner.py) drives LAMMPS
with them; nothing here touches LAMMPS.

The DEM (LAMMPS GRANULAR package, atom_style sphere): powder particles are inserted as a stream
above the coating, fly at their speed, and at each impact the outcome table decides. A bonded
particle becomes a splat, fixed in place: a spherical cap of the splat's footprint diameter
(flattening x d) and of the height that conserves its volume, stored as the sphere of that cap
(radius R, centre R - h below the cap top) so that later particles land on the cap's surface.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .deposition_config import V_MAX, V_MIN, DepositionStudy
from .outcome_table import largest_flattening

STEPS_PER_CHECK = 5  # time steps between contact checks
# The outcome table decides every impact (from the velocity before contact) and the particle is
# then put back to touching: the DEM contact force acts only for the few steps before a check,
# so it is softened (E / DEM_SOFTENING) to allow a time step that long contacts need
DEM_SOFTENING = 100.0
DEM_RESTITUTION = 0.5  # Tsuji damping of the contact force before an impact is decided (a few steps)
MAX_IMPACTS = 3  # a particle not bonded after this many impacts is carried off by the gas: rebounded
# a rebound slower than this fraction of the mean particle speed is carried off by the gas at
# once (it would take long to clear the surface); it could not bond at such a speed either
SLOW_REBOUND = 0.02
# the neighbour cut-off of splat-splat type pairs, in largest diameters: those pairs are
# excluded, the value only sizes the splat types' neighbour bins (setup_commands)
SPLAT_PAIR_CUT = 0.05


@dataclass
class Feed:
    """The fed particles in arrival order (arrays of length n)."""
    material: np.ndarray  # int, index into study.powders
    diameter: np.ndarray  # m
    mass: np.ndarray  # kg
    speed: np.ndarray  # m/s, towards the substrate (-z)
    x: np.ndarray  # m, aim point on the substrate plane (periodic box)
    y: np.ndarray  # m

    def __len__(self) -> int:
        return len(self.diameter)


def sample_sizes(size, n: int, rng: np.random.Generator) -> np.ndarray:
    """n diameters [m] of a (truncated) size distribution; out-of-range draws are drawn again."""
    if size.distribution == "fixed":
        return np.full(n, size.median)
    out = np.empty(0)
    while len(out) < n:
        d = size.median * np.exp(size.sigma * rng.standard_normal(2 * (n - len(out)) + 16))
        out = np.concatenate([out, d[(d >= size.minimum) & (d <= size.maximum)]])
    return out[:n]


def number_fractions(study: DepositionStudy, rng: np.random.Generator) -> np.ndarray:
    """Number fraction of each powder that gives its mass fraction (mean particle masses from a
    large sample of each size distribution)."""
    mean_mass = []
    for p in study.powders:
        d = sample_sizes(p.size, 20000, rng)
        mean_mass.append(study.materials[p.material].density * math.pi / 6.0 * float(np.mean(d ** 3)))
    w = np.array([p.mass_fraction for p in study.powders]) / np.array(mean_mass)
    return w / w.sum()


def sample_feed(study: DepositionStudy, n: int | None = None) -> Feed:
    """The study's feed, reproducible from numerics.seed."""
    n = study.particles if n is None else n
    rng = np.random.default_rng(study.numerics.seed)
    frac = number_fractions(study, rng)
    counts = np.floor(frac * n).astype(int)
    counts[np.argmax(frac - counts / n)] += n - counts.sum()
    material = rng.permutation(np.repeat(np.arange(len(study.powders)), counts))
    diameter = np.empty(n)
    for k, p in enumerate(study.powders):
        sel = material == k
        diameter[sel] = sample_sizes(p.size, int(sel.sum()), rng)
    density = np.array([study.materials[p.material].density for p in study.powders])[material]
    mass = density * math.pi / 6.0 * diameter ** 3
    v = study.velocity
    mean = v.mean * (diameter / v.reference_diameter) ** (-v.size_exponent)
    speed = np.clip(mean + v.spread * rng.standard_normal(n), V_MIN, V_MAX)
    x, y = _aim_points(study, n, rng)
    return Feed(material, diameter, mass, speed, x, y)


def _aim_points(study: DepositionStudy, n: int, rng: np.random.Generator):
    L, W = study.substrate.length, study.substrate.width
    sp = study.spray
    if sp.profile == "gaussian":
        dx, dy = (0.25 * sp.diameter * rng.standard_normal((2, n)))
    else:
        r = 0.5 * sp.diameter * np.sqrt(rng.random(n))
        phi = 2.0 * math.pi * rng.random(n)
        dx, dy = r * np.cos(phi), r * np.sin(phi)
    cx = np.full(n, 0.5 * L)
    if sp.pattern == "traverse":  # one pass along x at a constant feed rate
        cx = 0.5 * L + sp.traverse_length * (np.arange(n) / max(n - 1, 1) - 0.5)
    return np.mod(cx + dx, L), np.mod(0.5 * W + dy, W)


def splat_cap(diameter, flattening):
    """(a, h, R) [m] of the spherical cap of footprint radius a = flattening * d / 2 that holds the
    particle's volume: pi h (3 a^2 + h^2) / 6 = pi d^3 / 6, and the radius R of its sphere."""
    d = np.asarray(diameter, dtype=float)
    a = 0.5 * np.asarray(flattening, dtype=float) * d
    # h^3 + 3 a^2 h - d^3 = 0 has one real root (Cardano)
    p, q = 3.0 * a * a, -d ** 3
    s = np.sqrt(q * q / 4.0 + p ** 3 / 27.0)
    h = np.cbrt(-q / 2.0 + s) + np.cbrt(-q / 2.0 - s)
    return a, h, (a * a + h * h) / (2.0 * h)


def youngs(material) -> float:
    """Pa, the DEM contact modulus of a material (softened, see DEM_SOFTENING)."""
    return material.youngs_modulus / DEM_SOFTENING


def reduced_modulus(m1, m2) -> float:
    """Pa, Hertz E* of two materials."""
    return 1.0 / ((1 - m1.poisson_ratio ** 2) / youngs(m1) + (1 - m2.poisson_ratio ** 2) / youngs(m2))


def hertz_contact_time(mass, radius, e_star, speed) -> float:
    """s, duration of a Hertz impact of two equal spheres (mass, radius) at relative speed."""
    m_eff, r_eff = 0.5 * mass, 0.5 * radius
    return 2.87 * (m_eff ** 2 / (r_eff * e_star ** 2 * max(speed, 1.0))) ** 0.2


def max_splat_radius(study: DepositionStudy, table) -> float:
    """m, the largest sphere radius a splat of this study can get (sets the pair cut-off)."""
    d_max = max(p.size.maximum for p in study.powders)
    xi = largest_flattening(table.pairs, study.powder_materials)
    return float(splat_cap(d_max, xi)[2])


def neighbour_skin(study: DepositionStudy) -> float:
    """m, the neighbour skin of the DEM: the largest particle diameter (the lists are rebuilt
    on a schedule, after half a skin of flight: workflow/deposition_runner.BUILD_TRAVEL)."""
    return max(p.size.maximum for p in study.powders)


def setup_commands(study: DepositionStudy, table) -> list[str]:
    """LAMMPS commands that build the empty DEM system: box, pair style with history, substrate
    wall, groups, integration of the free particles. Runs with `lmp -in`."""
    L, W = study.substrate.length, study.substrate.width
    d_max = max(p.size.maximum for p in study.powders)
    cut = 0.5 * d_max + max_splat_radius(study, table)
    sub = study.materials[study.substrate.material]
    lines = [
        f"# deposition DEM set-up of {study.name} (digest {study.digest()}); SI units",
        "units si",
        "atom_style sphere",
        "dimension 3",
        "boundary p p m",
        "atom_modify map array",
        "comm_modify vel yes",
        f"region box block 0 {L:.9g} 0 {W:.9g} {-cut:.9g} {2 * d_max:.9g}",
        # atom types: powder k is type k+1 while it flies and type P+k+1 once a splat (P powders),
        # so the neighbour build drops splat-splat candidates by a type look-up (see below)
        f"create_box {2 * len(study.powders)} box",
        # history (Mindlin tangential) for the contacts the DEM resolves itself; cut-off covers a
        # free particle touching the largest splat sphere
        f"pair_style granular {cut:.9g}",
    ]
    n_p = len(study.powders)
    # Neighbour style multi, each atom type a collection binned by its own cut-off: splat-splat
    # pairs are excluded (below), so the splat types get a cut-off far below any contact
    # distance (SPLAT_PAIR_CUT) and a splat's own search in a build covers few small bins;
    # flying-splat pairs keep the global cut-off (mixed pairs take the larger of the two
    # types' cut-offs, so the flying types state it). With one bin size for all (style bin)
    # each splat met every splat within the full cut-off plus skin, and the build was 2/3 of
    # LAMMPS' time at 60 000 particles
    splat_cut = SPLAT_PAIR_CUT * d_max
    for k, p in enumerate(study.powders, start=1):
        m = study.materials[p.material]
        # the flying type and the splat type of one material, and the two together given as
        # well (not mixed: mixing rounds differently from a pair given once)
        for a, b, c in ((k, k, f" cutoff {cut:.9g}"), (n_p + k, n_p + k, f" cutoff {splat_cut:.9g}"),
                        (k, n_p + k, "")):
            lines.append(f"pair_coeff {a} {b} hertz/material {youngs(m):.6g} {DEM_RESTITUTION} "
                         f"{m.poisson_ratio:.4g} tangential mindlin NULL 1.0 0.3 damping tsuji{c}")
    # splats of two materials: excluded, so never computed; stated only for their cut-off
    m = study.materials[study.powders[0].material]
    for a in range(n_p + 1, 2 * n_p + 1):
        for b in range(a + 1, 2 * n_p + 1):
            lines.append(f"pair_coeff {a} {b} hertz/material {youngs(m):.6g} {DEM_RESTITUTION} "
                         f"{m.poisson_ratio:.4g} tangential mindlin NULL 1.0 0.3 damping tsuji "
                         f"cutoff {splat_cut:.9g}")
    # type pairs the neighbour build drops: flying-flying and splat-splat (see below)
    same = [(a, b) for lo in (1, n_p + 1) for a in range(lo, lo + n_p) for b in range(a, lo + n_p)]
    lines += [
        # a wide skin (the largest diameter): a build over the splats is dear, and the lists
        # are rebuilt on a schedule (the runner's neigh_modify every N check no), not when a
        # new splat is moved to its cap sphere
        f"neighbor {neighbour_skin(study):.6g} multi",
        "neigh_modify delay 0 every 1 check yes",
        "group coating empty",
        "group free empty",
        "group gone empty",
        # splats never move: no splat-splat pairs; the jet is dilute (solid fraction ~1e-6)
        # and the insertion stagger only orders arrivals: no free-free pairs either; particles
        # that left (group gone, deleted in bulk later) have no pairs at all. The first two by
        # type: LAMMPS tests a type exclusion first, with one look-up, for every candidate pair
        # of a build (nearly all splat-splat); a group exclusion tested each group's bits
        "neigh_modify " + " ".join(f"exclude type {a} {b}" for a, b in same) + " exclude group gone all",
        "fix integrate free nve/sphere",
        f"fix substrate free wall/gran granular hertz/material {youngs(sub):.6g} {DEM_RESTITUTION} "
        f"{sub.poisson_ratio:.4g} tangential mindlin NULL 1.0 0.3 damping tsuji zplane 0.0 NULL",
        "thermo_style custom step time atoms",
        "thermo_modify lost ignore",
        "timestep 1e-10",
        "run 0",
    ]
    return lines
