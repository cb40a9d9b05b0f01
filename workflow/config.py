# SPDX-License-Identifier: GPL-2.0-or-later
"""Study configuration: a TOML file becomes frozen, validated dataclasses (SI units).

All checks happen here, before any deck is written or LAMMPS is started. docs/study-file.md
lists every key; `lammps_inputs/studies/*.toml` are worked examples.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

from . import materials as mat
from .bonding import Bonding, check_materials, parse_bonding
from .engines import ENGINE_NAMES, get_engine
from .errors import StudyError
from .geometry import Particle, SeedLayout, SingleLayout, seed_particles, single_particle
from .identifiers import (LABEL_RULE, NAME_RULE, RESERVED_IDS, deck_id, is_label, is_name,
                          shown)
from .schema import Field, Reader, parse_toml, read_toml_text

ENGINES = ENGINE_NAMES  # workflow/engines/, one module each
LAYOUTS = ("seed", "single", "explicit")

# Velocity range accepted for a cold-spray impact study (m/s). Cold spray runs at roughly
# 300-1200 m/s; below 10 m/s nothing of interest happens in 50 ns, above 3000 m/s is
# hypervelocity impact, outside what a JC + Us-Up model with these numerics is meant for.
V_MIN, V_MAX = 10.0, 3000.0


@dataclass(frozen=True)
class Substrate:
    material: str = "Ti6Al4V"
    width: float = 120.0e-6  # m, in x (a study file's 0 or no value: BLOCK_WIDTH particle diameters)
    depth: float = 40.0e-6  # m, below the surface at 0 (0 or no value: BLOCK_DEPTH diameters)
    breadth: float = 0.0  # m, in y (3D only); 0 means equal to width
    fixed_layers: int = 2  # layers of SPH particles held fixed at the bottom
    absorbing_layer: float = 0.0  # m, damped layer inside the bottom and sides (0 = none; coldspray engine)
    absorbing_damping: float = 3.0  # its peak damping rate x thickness / c_L of the substrate

    @property
    def breadth_or_width(self) -> float:
        return self.breadth or self.width


@dataclass(frozen=True)
class Contact:
    friction: float = 0.0  # Coulomb coefficient between bodies (needs engine "coldspray")
    stiffness: float = 1.0  # contact stiffness as a multiple of the softer body's E
    tangential: str = "spring"  # friction law: "spring" (stick spring + Coulomb slip) or "rate" (old)
    tangential_stiffness: float = 0.8  # spring law: tangential / normal contact stiffness of a pair
    shear_limit: str = "none"  # "flow": friction force <= tau_max A_c, tau_max = sigma_flow / sqrt(3)


@dataclass(frozen=True)
class Numerics:
    particles_per_diameter: int = 10  # SPH particles across the smallest powder particle
    kernel_factor: float = 2.01  # kernel support h = kernel_factor * spacing
    timestep_safety: float = 0.1  # CFL safety factor of fix smd/adjust_dt
    q1: float = 1.0  # linear artificial viscosity (stock engine; coldspray with viscosity = "pairwise")
    q2: float = 0.0  # quadratic artificial viscosity (as q1)
    hourglass: float = 10.0  # hourglass control coefficient (elastic pairs on the coldspray engine)
    chunk_steps: int = 50  # steps per run chunk: thermo output and progress granularity
    frames: int = 5  # dump frames written over the run (t = end_time*k/frames, k=1..frames)
    energy_tolerance: float = 0.02  # allowed |ETOTAL - ETOTAL(0)| / ETOTAL(0)
    checkpoint_every: float = 1.0e-8  # s of simulated time between checkpoints (0 = none; workflow/checkpoint.py)
    taylor_quinney: float = 0.9  # fraction of plastic work into heat (coldspray engine)
    reference_update: float = 0.3  # deformation measure before a reference update (coldspray engine)
    reference_update_measure: str = "gradient"  # "gradient" (max |F - I|) or "stretch" (principal stretch of U)
    reference_update_bodies: str = "all"  # "all" bodies at once, or "each" body on its own measure
    support_growth: float = 1.0  # kernel support grows with the stretch at reference updates, up to this x
    damage: bool = True  # JC damage (coldspray engine)
    damage_d3: str = "consistent"  # JC d3 sign: the library's consistent one, or "as-printed"
    damage_cutoff: float = -1.0 / 3.0  # 1, triaxiality below which JC damage does not grow
    damage_scope: str = "all"  # bodies JC damage acts in: "all", "substrate" (powder undamaged) or "powder"
    damage_width: float = 0.0  # m, nonlocal JC damage: width of the kernel average of its increments (0 = local)
    # coldspray engine only:
    viscosity: str = "volumetric"  # "volumetric" (bulk viscosity in the stress) or "pairwise" (q1, q2)
    bulk_linear: float = 0.06  # linear bulk-viscosity coefficient b1 (Abaqus/Explicit default)
    bulk_quadratic: float = 1.2  # quadratic bulk-viscosity coefficient b2 (Abaqus/Explicit default)
    hourglass_plastic: str = "dissipative"  # plastic pairs: "dissipative", "capped" (old) or "elastic"
    hourglass_viscous: float = 0.5  # coefficient of the dissipative viscous hourglass control, x rho c
    hourglass_flow: float = 0.0  # plastic pairs' hourglass traction saturates at it x the flow stress (0 = off)
    hourglass_frame: str = "reference"  # plastic pairs' rate error: "reference" (Fdot X - v) or "current" (L x - v)
    hourglass_damage: str = "product"  # pair's damage factor of the hourglass control: "product", "max" or "failed"
    hourglass_stiffness: str = "tangent"  # plastic pairs' damping on rho c ("elastic") or on sqrt(rho G_ep) ("tangent")
    viscous_heating: bool = False  # artificial-viscosity work heats the particles
    friction_heating: bool = True  # friction work heats the two particles in contact, half each
    heat_conduction: bool = False  # Fourier conduction inside each body (materials' thermal_conductivity)


# numerics keys added after cases existed, with the value those cases computed with
LEGACY_NUMERICS = {"hourglass_damage": "product", "hourglass_stiffness": "elastic", "damage_scope": "all",
                   "damage_width": 0.0}


@dataclass(frozen=True)
class Study:
    name: str
    description: str
    engine: str
    dimension: int
    velocities: tuple[float, ...]  # m/s, impact speeds (particles move towards the substrate)
    end_time: float  # s
    layout: str
    particles: tuple[Particle, ...]
    substrate: Substrate
    contact: Contact
    numerics: Numerics
    materials: dict = field(compare=False, hash=False)  # name -> Material (those in use)
    source: str = field(default="", compare=False, hash=False)
    text: str = field(default="", compare=False, hash=False)
    bonding: Bonding = field(default_factory=Bonding)  # [bonding], workflow/bonding.py

    @property
    def spacing(self) -> float:
        """m, SPH particle spacing (same for powder and substrate)."""
        return min(p.diameter for p in self.particles) / self.numerics.particles_per_diameter

    @property
    def energy_unit(self) -> str:
        """Energies are per unit thickness in 2D plane strain."""
        return "J/m" if self.dimension == 2 else "J"

    def setup(self) -> dict:
        """The validated set-up as plain JSON data: everything that decides a case's numbers
        except its velocity (the velocity list is not part of it, so a study can be extended)."""
        skip = ("materials", "source", "text", "velocities")
        payload = {k: v for k, v in asdict(self).items() if k not in skip}
        # checkpoints decide when a case is saved, not what it computes: a folder resumes whatever
        # the interval. The fresh set-up after each one reorders sums, as another rank count
        # does (also not in the digest): measured on a 2D Ti case at 15 ns, end-state channels
        # moved by <= 4e-6 relative, the current contact energy ALLCE by 6e-5 (checkpoint.py)
        payload["numerics"].pop("checkpoint_every", None)
        # keys added later: at the value every case had before they existed it computes what it
        # did then (bit-identical), so its digest, and the folders keyed on it, stay. The value
        # of then, not today's default: "tangent" became the default later and must not share
        # a digest with the "elastic" cases of before
        for key, before in LEGACY_NUMERICS.items():
            if payload["numerics"].get(key) == before:
                payload["numerics"].pop(key)
        if payload["contact"].get("tangential") == "rate":
            # the friction law the engine had before the spring law existed: the same numbers, so
            # the same digest (the spring's stiffness ratio plays no part in it)
            payload["contact"].pop("tangential")
            payload["contact"].pop("tangential_stiffness")
        if payload["contact"].get("shear_limit") == "none":
            payload["contact"].pop("shear_limit")  # Coulomb only: the friction of the cases before it
        if not self.bonding.enabled:
            payload.pop("bonding")  # a study without bonding keeps the set-up it had before
        else:
            # the values the deck's pair_coeff lines get, most from lammps_inputs/bonding.toml when
            # the study leaves them unset: a changed library makes the folders and tables stale
            payload["bonding"]["pairs"] = self._bond_pairs()
            if payload["bonding"].get("strain_measure") == "particle":
                payload["bonding"].pop("strain_measure")  # the criterion the cases before it had
            if payload["bonding"].get("kernel_passes") == 1:
                payload["bonding"].pop("kernel_passes")  # one pass: the kernel measure as it came
            if payload["bonding"].get("kernel_width") is None:
                payload["bonding"].pop("kernel_width", None)  # passes as given: the set-up before it
        payload["materials"] = {n: m.si_values() for n, m in sorted(self.materials.items())}
        return json.loads(json.dumps(payload, sort_keys=True, default=str))

    def _bond_pairs(self) -> dict:
        """'A/B' -> the resolved bond values (threshold 1, strength Pa, fracture energy J/m^2)
        of every pair of materials that meet in contact (distinct bodies, as the deck pairs them)."""
        from .bonding import pair_bond
        bodies = [p.material for p in self.particles] + [self.substrate.material]
        pairs = {tuple(sorted((a, b))) for i, a in enumerate(bodies) for b in bodies[i + 1:]}
        return {f"{a}/{b}": asdict(pair_bond(self.bonding, a, b)) for a, b in sorted(pairs)}

    def digest(self) -> str:
        """Canonical hash of the validated set-up (setup(): all but the velocity list); keys
        an output folder, so new velocities can join one."""
        blob = json.dumps(self.setup(), sort_keys=True).encode()
        return hashlib.sha256(blob).hexdigest()[:16]

    def with_velocities(self, velocities) -> "Study":
        from dataclasses import replace
        return replace(self, velocities=tuple(float(v) for v in velocities))


TOP_FIELDS = {
    "study": Field("table"),
    "geometry": Field("table"),
    "substrate": Field("table", default={}),
    "contact": Field("table", default={}),
    "numerics": Field("table", default={}),
    "materials": Field("table", default={}, help="extra materials, same format as the library"),
    "bonding": Field("table", default={}, help="interface bonding, see workflow/bonding.py"),
}

STUDY_FIELDS = {
    "name": Field("str"),
    "description": Field("str", default=""),
    "engine": Field("str", default="coldspray", choices=ENGINES),
    "dimension": Field("int", default=2, low=2, high=3, help="2 (plane strain discs) or 3 (spheres)"),
    "velocities": Field("floats", default=(300.0, 500.0, 700.0, 900.0, 1000.0, 1100.0),
                        low=V_MIN, high=V_MAX, unit="m/s"),
    "end_time": Field("float", default=50.0e-9, low=0.0, high=1.0e-5, low_open=True, unit="s"),
}

GEOMETRY_FIELDS = {
    "layout": Field("str", choices=LAYOUTS),
    "seed": Field("table", default={}),
    "single": Field("table", default={}),
    "particles": Field("tables", default=[]),
}

SEED_FIELDS = {
    "top_material": Field("str", default="Al"),
    "bottom_material": Field("str", default="Ti"),
    "top_diameter": Field("float", default=10.0e-6, low=0.0, high=1.0e-2, low_open=True, unit="m"),
    "bottom_diameter": Field("float", default=10.0e-6, low=0.0, high=1.0e-2, low_open=True, unit="m"),
    "lateral_gap": Field("float", default=1.0e-6, low=0.0, high=1.0e-2, unit="m"),
    "layer_gap": Field("float", default=0.5e-6, low=0.0, high=1.0e-2, unit="m"),
    "standoff": Field("float", default=0.5e-6, low=0.0, high=1.0e-2, unit="m"),
    "stagger": Field("float", default=0.5, low=0.0, high=1.0),
}

SINGLE_FIELDS = {
    "material": Field("str", default="Ti"),
    "diameter": Field("float", default=10.0e-6, low=0.0, high=1.0e-2, low_open=True, unit="m"),
    "standoff": Field("float", default=0.5e-6, low=0.0, high=1.0e-2, unit="m"),
}

PARTICLE_FIELDS = {
    "material": Field("str"),
    "diameter": Field("float", low=0.0, high=1.0e-2, low_open=True, unit="m"),
    "centre": Field("floats", unit="m", help="[x, y] in 2D, [x, y, z] in 3D; substrate top at 0"),
    "label": Field("str", default=""),
}

BLOCK_WIDTH, BLOCK_DEPTH = 12.0, 4.0  # default block size in largest particle diameters

SUBSTRATE_FIELDS = {
    "material": Field("str", default="Ti6Al4V"),
    # 0 = sized from the powder: BLOCK_WIDTH x and BLOCK_DEPTH x the largest particle diameter,
    # the proportions of the shipped seed-2d block (a smaller one spalled at its held bottom)
    "width": Field("float", default=0.0, low=0.0, high=1.0, unit="m",
                   help="0 = 12 x the largest particle diameter"),
    "depth": Field("float", default=0.0, low=0.0, high=1.0, unit="m",
                   help="0 = 4 x the largest particle diameter"),
    "breadth": Field("float", default=0.0, low=0.0, high=1.0, unit="m", help="3D only; 0 = width"),
    "fixed_layers": Field("int", default=2, low=1, high=20),
    "absorbing_layer": Field("float", default=0.0, low=0.0, high=1.0, unit="m",
                             help="thickness of the damped layer at the bottom and sides; 0 = none"),
    "absorbing_damping": Field("float", default=3.0, low=0.0, high=20.0, low_open=True,
                               help="peak damping rate of the layer x thickness / c_L"),
}

CONTACT_FIELDS = {
    "friction": Field("float", default=None, low=0.0, high=2.0,
                      help="default 0.3 on the coldspray engine (the shipped studies' value), 0 on stock"),
    "stiffness": Field("float", default=1.0, low=0.0, high=100.0, low_open=True,
                       help="multiple of the softer body's Young's modulus"),
    "tangential": Field("str", default="spring", choices=("spring", "rate"),
                        help="friction law of coldspray/contact: a tangential stick spring per touching "
                        "pair with Coulomb slip (no time step in it), or the older slip-rate cap "
                        "m_eff |v_t| / (2 dt); coldspray engine"),
    # 0.8 = 2(1 - nu)/(2 - nu) at nu = 1/3, Mindlin's tangential/normal ratio of elastic spheres
    "tangential_stiffness": Field("float", default=0.8, low=0.0, high=10.0, low_open=True,
                                  help="spring law: tangential spring stiffness / normal contact "
                                  "stiffness of the pair; coldspray engine"),
    "shear_limit": Field("str", default="none", choices=("none", "flow"),
                         help="\"flow\": a pair's friction force is at most tau_max A_c, tau_max = the "
                         "softer particle's current Johnson-Cook flow stress / sqrt(3) (von Mises shear "
                         "yield; Abaqus' TAUMAX), A_c the penalty contact's area; \"none\": Coulomb "
                         "mu F_n only; coldspray engine"),
}

NUMERICS_FIELDS = {
    "particles_per_diameter": Field("int", default=10, low=4, high=80,
                                    help="fewer than 4 does not resolve a particle"),
    "kernel_factor": Field("float", default=2.01, low=1.2, high=4.0),
    "timestep_safety": Field("float", default=0.1, low=0.0, high=0.5, low_open=True),
    "q1": Field("float", default=1.0, low=0.0, high=10.0),
    "q2": Field("float", default=0.0, low=0.0, high=10.0),
    "hourglass": Field("float", default=10.0, low=0.0, high=100.0),
    "chunk_steps": Field("int", default=50, low=1, high=100000),
    "frames": Field("int", default=5, low=1, high=1000),
    "energy_tolerance": Field("float", default=0.02, low=0.0, high=1.0, low_open=True),
    # 10 ns: a fifth of the shipped studies' 50-60 ns, so a killed case loses at most ~20 % of
    # its run; a checkpoint costs one restart file (~1 kB per SPH particle) and one neighbour build
    "checkpoint_every": Field("float", default=1.0e-8, low=0.0, high=1.0, unit="s",
                              help="simulated time between checkpoints a killed case resumes from; "
                                   "0 = none; coldspray engine (also in the deck file's run loop)"),
    # 0.9: G.I. Taylor, H. Quinney, Proc. R. Soc. A 143 (1934) 307, the usual JC-model value
    "taylor_quinney": Field("float", default=0.9, low=0.0, high=1.0),
    "reference_update": Field("float", default=0.3, low=0.0, high=10.0,
                              help="0 = never; coldspray engine only"),
    "reference_update_measure": Field("str", default="gradient", choices=("gradient", "stretch"),
                                      help="max |F - I| (counts rotation) or the largest principal-stretch "
                                      "deviation of U, F = R U; coldspray engine"),
    "reference_update_bodies": Field("str", default="all", choices=("all", "each"),
                                     help="update every body at once, or each body when its own measure "
                                     "passes; coldspray engine"),
    "support_growth": Field("float", default=1.0, low=1.0, high=3.0,
                            help="cap of the kernel support's growth with the stretch at reference "
                            "updates, x the initial support; 1 = fixed; coldspray engine"),
    "damage": Field("bool", default=True, help="Johnson-Cook damage and failure (coldspray engine)"),
    # materials.toml stores d3 so that the failure strain falls with triaxiality for every metal
    # (JC85's sign); "as-printed" runs the source's printed signs (seed Table 1 mixes them)
    "damage_d3": Field("str", default="consistent", choices=("consistent", "as-printed"),
                       help="sign convention of the JC damage constant d3"),
    # -1/3: no ductile fracture below it (Bao & Wierzbicki, Eng. Fract. Mech. 72 (2005) 1049)
    "damage_cutoff": Field("float", default=-1.0 / 3.0, low=-1.0e3, high=0.0,
                           help="triaxiality below which damage does not grow; -1000 = none"),
    # single-particle impact models often leave the powder undamaged: its damage law is fitted far
    # from these strains (docs/numerics.md, "Where the numerical channels sit")
    "damage_scope": Field("str", default="all", choices=("all", "substrate", "powder"),
                          help="bodies JC damage acts in: all, the substrate only (powder particles "
                          "undamaged) or the powder only; coldspray engine, with damage = true"),
    # a local damage law fails a band one particle wide, so the failed volume follows the spacing;
    # a width makes it a length of the material's (Pijaudier-Cabot & Bazant 1987). No source fixes
    # its value for these metals: an option for resolution studies, off by default
    "damage_width": Field("float", default=0.0, low=0.0, high=1.0e-3, unit="m",
                          help="nonlocal JC damage: D grows by the kernel average of the local increments "
                          "over about this width (passes follow the spacing); 0 = local; coldspray engine"),
    "viscosity": Field("str", default="volumetric", choices=("volumetric", "pairwise"),
                       help="coldspray engine: bulk viscosity in the stress, or Monaghan's pairwise q1, q2"),
    "bulk_linear": Field("float", default=0.06, low=0.0, high=2.0, help="b1, coldspray engine"),
    "bulk_quadratic": Field("float", default=1.2, low=0.0, high=10.0, help="b2, coldspray engine"),
    "hourglass_plastic": Field("str", default="dissipative", choices=("dissipative", "capped", "elastic"),
                               help="hourglass control of plastic pairs, coldspray engine"),
    "hourglass_viscous": Field("float", default=0.5, low=0.0, high=100.0,
                               help="dissipative viscous hourglass coefficient, coldspray engine"),
    "hourglass_flow": Field("float", default=0.0, low=0.0, high=100.0,
                            help="bound of the dissipative hourglass traction, x the pair's von Mises "
                            "stress; 0 = no bound; coldspray engine"),
    "hourglass_frame": Field("str", default="reference", choices=("reference", "current"),
                             help="rate error of the dissipative control: against the reference "
                             "(Fdot X - v) or in the current frame (L x - v), each the mean of the "
                             "pair's two ends (the midpoint prediction, exact for a quadratic "
                             "velocity field); coldspray engine"),
    "hourglass_damage": Field("str", default="product", choices=("product", "max", "failed"),
                              help="damage factor of a pair's hourglass control: (1 - D_i)(1 - D_j), "
                              "1 - max(D_i, D_j), or 1 until an end fails (D = 1) as the stress; "
                              "coldspray engine"),
    "hourglass_stiffness": Field("str", default="tangent", choices=("elastic", "tangent"),
                                 help="dissipative hourglass damping of plastic pairs on the elastic wave "
                                 "speed, or scaled by sqrt(G_ep / G) of yielding particles (JC hardening "
                                 "slope); coldspray engine"),
    "viscous_heating": Field("bool", default=False, help="coldspray engine"),
    "friction_heating": Field("bool", default=True, help="coldspray engine"),
    "heat_conduction": Field("bool", default=False,
                             help="Fourier heat conduction inside each body with the materials' "
                             "thermal_conductivity [W/(m K)] (each body material needs one); off: "
                             "adiabatic, as the Cu/Cu calibration; coldspray engine"),
}


def load_study(path: str | Path, library: dict | None = None) -> Study:
    """Read and validate a study file. Raises StudyError naming the file and field."""
    path = Path(path)
    text = read_toml_text(path, "study file")
    return parse_study(text, source=str(path), library=library)


def parse_study(text: str, source: str = "<study>", library: dict | None = None) -> Study:
    data = parse_toml(text, source)
    r = Reader(source)
    top = r.table(data, "", TOP_FIELDS)
    st = r.table(top["study"], "study", STUDY_FIELDS)
    geo = r.table(top["geometry"], "geometry", GEOMETRY_FIELDS)
    sub = Substrate(**r.table(top["substrate"], "substrate", SUBSTRATE_FIELDS))
    con = r.table(top["contact"], "contact", CONTACT_FIELDS)
    if con["friction"] is None:
        con["friction"] = get_engine(st["engine"]).default_friction
    con = Contact(**con)
    num = Numerics(**r.table(top["numerics"], "numerics", NUMERICS_FIELDS))

    check_name(st["name"], "study.name", source)
    st["velocities"] = check_velocities(st["velocities"], "study.velocities", source)

    dim = st["dimension"]
    particles = _particles(r, geo, dim)
    if particles and (sub.width == 0.0 or sub.depth == 0.0):
        d = max(p.diameter for p in particles)
        sub = dataclasses.replace(sub, width=sub.width or BLOCK_WIDTH * d, depth=sub.depth or BLOCK_DEPTH * d)
    bonding = parse_bonding(r, top["bonding"])
    refused = get_engine(st["engine"]).refusals(substrate=sub, contact=con, numerics=num, bonding=bonding)
    if refused:  # options the engine does not support (Engine.refusals)
        raise r.error(*refused[0])
    if sub.absorbing_layer > 0.0:
        half = 0.5 * min(sub.width, sub.breadth_or_width if dim == 3 else sub.width)
        if sub.absorbing_layer >= min(sub.depth, half):
            raise r.error("substrate.absorbing_layer",
                          f"value {sub.absorbing_layer:g} m is out of range; allowed: < the depth "
                          f"({sub.depth:g} m) and < half the width ({half:g} m)")

    library = dict(mat.load_library() if library is None else library)
    own = mat.materials_from_tables(top["materials"], source) if top["materials"] else {}
    library.update(own)
    used, where_used = {}, {}
    for where, name in _material_refs(geo, particles, sub):
        if name not in library:
            raise r.error(where, f"unknown material {shown(name)}; known: {', '.join(sorted(library))} "
                                 "(add it under [materials.NAME] in the study)")
        used[name] = library[name]
        where_used.setdefault(name, where)
    if num.damage_width > 0.0 and not num.damage:
        raise r.error("numerics.damage_width", f"{num.damage_width:g} m needs damage = true; set damage = true "
                      "or damage_width = 0")
    if num.damage_scope != "all" and not num.damage:
        raise r.error("numerics.damage_scope", f"'{num.damage_scope}' needs damage = true (with damage = "
                      "false no body is damaged); set damage = true or damage_scope = 'all'")
    if num.damage_d3 == "as-printed":
        used = {n: mat.as_printed(m, keys=("jc_d3",)) for n, m in used.items()}
    study = Study(name=st["name"], description=st["description"], engine=st["engine"],
                  dimension=dim, velocities=st["velocities"], end_time=st["end_time"],
                  layout=geo["layout"], particles=particles, substrate=sub, contact=con,
                  numerics=num, materials=used, source=source, text=text,
                  bonding=bonding)
    check_materials(r, study.bonding, used)
    if num.heat_conduction:
        for name, m in sorted(used.items()):
            if m.thermal_conductivity <= 0.0:
                raise r.error("numerics.heat_conduction",
                              f"true needs thermal_conductivity [W/(m*K)] > 0 for every material; "
                              f"{shown(name)} has {m.thermal_conductivity:g} (not given); give it or "
                              "set heat_conduction = false")
    _check_geometry(r, study)
    check_deck_ids(study, where_used)
    return study


def _particles(r: Reader, geo: dict, dim: int) -> tuple[Particle, ...]:
    layout = geo["layout"]
    for other in set(LAYOUTS) - {layout}:
        key = "particles" if other == "explicit" else other
        if geo[key]:
            raise r.error(f"geometry.{key}", f"is given but geometry.layout = {layout!r}; "
                                             f"remove it or set layout = {other!r}")
    if layout == "seed":
        return seed_particles(SeedLayout(**r.table(geo["seed"], "geometry.seed", SEED_FIELDS)), dim)
    if layout == "single":
        return single_particle(SingleLayout(**r.table(geo["single"], "geometry.single", SINGLE_FIELDS)), dim)
    if not geo["particles"]:
        raise r.error("geometry.particles", "layout 'explicit' needs at least one [[geometry.particles]]")
    out = []
    for i, table in enumerate(geo["particles"]):
        where = f"geometry.particles[{i}]"
        p = r.table(table, where, PARTICLE_FIELDS)
        if len(p["centre"]) != dim:
            raise r.error(f"{where}.centre", f"{list(p['centre'])} has {len(p['centre'])} "
                                             f"coordinates; dimension = {dim} needs {dim}")
        label = p["label"] or str(i + 1)
        if not is_label(label):
            raise r.error(f"{where}.label", f"{shown(label)} is not allowed: a label becomes a LAMMPS "
                                            f"id and must be {LABEL_RULE}")
        out.append(Particle(label=label, material=p["material"],
                            diameter=p["diameter"], centre=tuple(p["centre"])))
    return tuple(out)


def _material_refs(geo: dict, particles, sub: Substrate):
    if geo["layout"] == "seed":
        seed = geo["seed"]
        yield "geometry.seed.top_material", seed.get("top_material", SeedLayout.top_material)
        yield "geometry.seed.bottom_material", seed.get("bottom_material", SeedLayout.bottom_material)
    elif geo["layout"] == "single":
        yield "geometry.single.material", geo["single"].get("material", SingleLayout.material)
    else:
        for i, p in enumerate(particles):
            yield f"geometry.particles[{i}].material", p.material
    yield "substrate.material", sub.material


def _check_geometry(r: Reader, s: Study) -> None:
    """Particles must not overlap each other or the substrate, and must be on the substrate."""
    import math
    half = 0.5 * s.substrate.width
    lat = s.spacing  # smallest gap that stays a gap after discretisation
    for i, p in enumerate(s.particles):
        where = _particle_field(s, i)
        rad = 0.5 * p.diameter
        bottom = p.centre[-1] - rad
        if bottom < 0.0:
            raise r.error(where, f"particle {p.label} reaches {bottom:.3g} m, below the substrate "
                                 "surface at 0 m; raise its centre above its radius")
        halves = (half, 0.5 * s.substrate.breadth_or_width)
        for c, h in zip(p.centre[:-1], halves):
            if abs(c) + rad > h:
                raise r.error(where, f"particle {p.label} (centre {c:.3g} m, radius {rad:.3g} m) "
                                     f"is outside the substrate width {s.substrate.width:.3g} m; "
                                     "widen substrate.width")
        if p.diameter < 4 * lat * 0.999:
            raise r.error(where, f"particle {p.label} of diameter {p.diameter:.3g} m has fewer than 4 "
                                 f"SPH particles across at spacing {lat:.3g} m")
        for j in range(i):
            q = s.particles[j]
            d = math.dist(p.centre, q.centre)
            if d < 0.5 * (p.diameter + q.diameter):
                raise r.error(where, f"particle {p.label} overlaps particle {q.label} "
                                     f"(centres {d:.3g} m apart, radii sum {0.5 * (p.diameter + q.diameter):.3g} m)")
    if s.substrate.depth < (s.substrate.fixed_layers + 2) * lat:
        raise r.error("substrate.depth", f"value {s.substrate.depth:g} m leaves no free substrate above "
                                         f"{s.substrate.fixed_layers} fixed layers of {lat:.3g} m")
    # First contact must happen before the end time at the slowest velocity.
    gap = min(p.centre[-1] - 0.5 * p.diameter for p in s.particles)
    t_contact = gap / min(s.velocities)
    if t_contact >= s.end_time:
        raise r.error("study.end_time", f"value {s.end_time:g} s ends before the first contact at "
                                        f"{t_contact:.3g} s (gap {gap:.3g} m at {min(s.velocities):g} m/s)")


def _particle_field(s: Study, i: int) -> str:
    return {"seed": "geometry.seed", "single": "geometry.single"}.get(s.layout, f"geometry.particles[{i}]")


# Velocities are kept to this many decimals (1 mm/s): case keys (workflow.store.case_key) are
# unique at that resolution.
VELOCITY_DECIMALS = 3


def check_velocities(values, field: str, source: str | None = None) -> tuple[float, ...]:
    """Velocities [m/s] in range, each given to at most 0.001 m/s, none twice."""
    out, seen = [], {}
    for v in values:
        v = float(v)
        if not (V_MIN <= v <= V_MAX):
            raise StudyError(f"value {v:g} m/s is out of range; allowed: >= {V_MIN:g} and "
                             f"<= {V_MAX:g} m/s", source=source, field=field)
        r = round(v, VELOCITY_DECIMALS)
        if abs(v - r) > 1e-9 * v:
            raise StudyError(f"value {v!r} m/s has more than {VELOCITY_DECIMALS} decimals; give "
                             "velocities to 0.001 m/s at most (case folders and study.h5 keys "
                             "are unique to that resolution)", source=source, field=field)
        if r in seen:
            raise StudyError(f"lists {seen[r]!r} and {v!r} m/s: the same velocity twice",
                             source=source, field=field)
        seen[r] = v
        out.append(r)
    if not out:
        raise StudyError("give at least one velocity", source=source, field=field)
    return tuple(out)


def check_name(name: str, field: str, source: str | None = None) -> None:
    if not is_name(name):
        raise StudyError(f"{shown(name)} is not allowed: a name must be {NAME_RULE} "
                         "(it names folders and LAMMPS ids)", source=source, field=field)


def check_deck_ids(study: Study, where_used: dict) -> None:
    """Every LAMMPS id the deck derives from the study is unique and none is one the deck
    defines itself: two materials, labels or groups that would map to one id are refused,
    naming both."""
    src = study.source
    ids: dict[str, str] = {k: f"the deck's own id {k!r}" for k in RESERVED_IDS}
    material_ids: dict[str, str] = {}
    for name in study.materials:
        where = where_used.get(name, f"materials.{name}")
        check_name(name, where, src)
        gid = deck_id(name)
        if gid in material_ids and material_ids[gid] != name:
            raise StudyError(f"materials {material_ids[gid]!r} and {name!r} both become the LAMMPS "
                             f"id {gid!r} ('.' and '-' become '_'); rename one", source=src, field=where)
        material_ids[gid] = name
        if gid in ids:
            raise StudyError(f"material {name!r} becomes the LAMMPS id {gid!r}, which is "
                             f"{ids[gid]}; rename the material", source=src, field=where)
    for gid, name in material_ids.items():
        ids[gid] = f"the group of material {name!r}"
    for i, p in enumerate(study.particles):
        where = _particle_field(study, i) + (".label" if study.layout == "explicit" else "")
        pid = f"p{p.label}"
        if pid in ids:
            raise StudyError(f"label {p.label!r} gives the LAMMPS id {pid!r}, which is already "
                             f"{ids[pid]}; labels must be unique", source=src, field=where)
        ids[pid] = f"the id of particle {p.label!r} ({where})"
