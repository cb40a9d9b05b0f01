# SPDX-License-Identifier: GPL-2.0-or-later
"""What a case will cost, estimated from the study before LAMMPS starts: SPH particle count and
memory. A run above the particle limit is refused unless the user raises it (--max-particles).
"""
from __future__ import annotations

import math
import statistics
from dataclasses import dataclass

from .config import Study
from .engines import get_engine
from .errors import StudyError
from .geometry import substrate_block

DEFAULT_MAX_PARTICLES = 2_000_000
# memory per SPH particle measured by bench/scaling.py (2.7 kB in 2D, 4.1 kB in 3D), rounded up
BYTES_PER_PARTICLE = {2: 3_000, 3: 4_000}


@dataclass(frozen=True)
class Cost:
    particles: int  # SPH particles of one case (substrate and powder)
    memory: int  # bytes, one case

    def describe(self) -> str:
        return f"about {self.particles:,} SPH particles and {_size(self.memory)} of memory per case"


def estimate(study: Study) -> Cost:
    """SPH particles of one case: the substrate block on the lattice plus each powder particle's
    area (2D) or volume (3D) over the spacing's."""
    l0 = study.spacing
    dim = study.dimension
    blk = substrate_block(study)
    sub = 1.0
    for k in range(dim):
        sub *= max(1.0, round((blk.hi[k] - blk.lo[k]) / l0))
    powder = 0.0
    for p in study.particles:
        r = 0.5 * p.diameter / l0
        powder += math.pi * r * r if dim == 2 else 4.0 / 3.0 * math.pi * r ** 3
    n = int(round(sub + powder))
    return Cost(particles=n, memory=n * BYTES_PER_PARTICLE[dim])


def check(study: Study, max_particles: int = DEFAULT_MAX_PARTICLES) -> Cost:
    """The estimate, or a StudyError when it is above `max_particles`."""
    cost = estimate(study)
    if cost.particles > max_particles:
        raise StudyError(f"{cost.describe()}, above the limit of {max_particles:,} particles: "
                         "lower numerics.particles_per_diameter or the substrate size, or raise "
                         "the limit with --max-particles N if this is intended",
                         source=study.source)
    return cost


def check_limit(value, field: str = "--max-particles") -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise StudyError(f"value {value!r} is out of range; allowed: an integer >= 1", field=field)
    return value


def _size(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if n < 1000.0 or unit == "TB":
            return f"{n:.3g} {unit}"
        n /= 1000.0
    return f"{n:.3g} TB"


# Wall time per SPH particle and time step on one core: each engine's seconds_per_particle_step,
# measured on the seed decks (docs/benchmarks.md). An estimate: the step shrinks as the bodies
# compress and crowded contact costs more.


@dataclass(frozen=True)
class CasePlan:
    velocity: float  # m/s
    particles: int  # SPH particles (estimate)
    dt: float  # s, the CFL time step at the start
    steps: int  # time steps to the end time at that step (an estimate: the step shrinks)
    wall_time: float  # s on one core (an estimate)

    def describe(self) -> str:
        return (f"{self.velocity:8g} m/s: ~{self.particles:,} particles, initial step "
                f"{self.dt:.3g} s, ~{self.steps:,} steps to the end time, ~{duration_text(self.wall_time)} "
                "on one core")


def case_plan(study: Study, velocity: float) -> CasePlan:
    """Particles, initial CFL step, steps to the end time and estimated wall time of one case.

    The step is the engine's CFL rule at the start, safety * h / (c + v), with h the kernel
    support and c the engine's signal speed (Engine.cfl_wave_speed) from the fastest
    longitudinal wave speed of the materials in use: c_L (1 + 1.2 q1) for the plugin (pair
    coldspray/tlsph), c_L for stock smd/tlsph."""
    num = study.numerics
    engine = get_engine(study.engine)
    h = num.kernel_factor * study.spacing
    c = engine.cfl_wave_speed(max(m.longitudinal_wave_speed for m in study.materials.values()), num)
    dt = num.timestep_safety * h / (c + velocity)
    steps = max(1, math.ceil(study.end_time / dt))
    n = estimate(study).particles
    per = engine.seconds_per_particle_step[study.dimension]
    return CasePlan(velocity=velocity, particles=n, dt=dt, steps=steps, wall_time=n * steps * per)


def duration_text(seconds: float) -> str:
    """A wall time [s] as people read it: 40 s, 12 min, 3.5 h."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"



def measured_scale(finished) -> tuple[float, int] | None:
    """(median of wall time over planned wall time, cases) of finished cases, each given as
    (CasePlan, wall_time [s]): how far this machine, loaded as it was, and the step that shrank as
    the bodies compressed, put the real cases from their plan. None without a usable case. Each
    case ran with as many cases at once as `coldspray run` started; its wall time is its own."""
    ratios = [w / p.wall_time for p, w in finished if p.wall_time > 0.0 and w > 0.0]
    return (statistics.median(ratios), len(ratios)) if ratios else None
