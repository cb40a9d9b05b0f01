# SPDX-License-Identifier: GPL-2.0-or-later
"""The build spec of the impact-outcome table (`coldspray outcomes --spec FILE`): which
(particle, target) pairs to simulate and how, and the pure function that turns each entry into
an impact study (the workflow.config.Study that `load_study` returns: one sphere on a block,
interface bonding on). Units: SI (m, s, m/s).

    [impact]                    shared by every pair
    dimension = 3               3 (spheres) or 2 (plane-strain discs, for cheap checks)
    friction = 0.3
    tangential = "spring"       friction law of the contact (contact.tangential of the studies)
    block_width = 3.0           block width (and breadth) in particle diameters
    block_depth = 1.5           block depth in particle diameters
    damped_layer = 3            damped layer inside the block's bottom and sides, in SPH spacings
    standoff = 0.5e-6           m, gap between sphere and block at the start
    frames = 5                  dump frames per case
    [bonding]
    strain_threshold = 1.2      with strain_threshold_source; strength, fracture_energy optional
    strain_measure = "kernel"   "particle" (default) or the kernel-averaged strain, with
    kernel_passes = 2           its smoothing passes (as [bonding] of a study)
    [size_law]
    exponent = 0.0              v_cr ~ d^-n for a pair studied at one diameter, with its source
    [restitution]
    exponent = 0.5              e ~ v^-k for a pair with fewer than 2 rebounds, with its source
    [[pair]]
    particle, target            materials of the library
    velocities                  m/s, the starting speeds `coldspray critical` brackets from
    diameters = [10e-6]         m; 2 or more: the size exponent is fitted
    tolerance = 50.0            m/s, bisection stops when the bracket is this narrow
    particles_per_diameter = 8
    kernel_passes               optional, this pair's passes of the kernel strain (default: the
                                [bonding] value); keeps the kernel's physical width when the
                                pair's particles_per_diameter differs (passes ~ its square)
    end_time = 60e-9            s, at every diameter; or
    end_time_per_um = 6e-9      s per um of diameter (60 ns at 10 um, 120 ns at 20 um): the
                                impact is self-similar in d/v, so its duration scales with d
"""
from __future__ import annotations

import textwrap
from dataclasses import dataclass
from pathlib import Path

from .errors import StudyError
from .schema import Field, Reader, parse_toml, read_toml_text

FORMAT = "coldspray-smd/outcomes-build/1"

TOP_FIELDS = {
    "format": Field("str", choices=(FORMAT,)),
    "description": Field("str", default=""),
    "impact": Field("table", default={}),
    "bonding": Field("table"),
    "size_law": Field("table"),
    "restitution": Field("table", default={}),
    "pair": Field("tables"),
}

IMPACT_FIELDS = {
    "dimension": Field("int", default=3, low=2, high=3, help="3 (spheres) or 2 (plane-strain discs)"),
    "friction": Field("float", default=0.3, low=0.0, high=2.0),
    "tangential": Field("str", default="spring", choices=("spring", "rate"),
                        help="friction law of the impact studies' contact (contact.tangential)"),
    "block_width": Field("float", default=3.0, low=1.5, high=50.0, unit="diameters"),
    "block_depth": Field("float", default=1.5, low=0.5, high=50.0, unit="diameters"),
    "damped_layer": Field("int", default=3, low=0, high=20, unit="spacings", help="0 = none"),
    "standoff": Field("float", default=0.5e-6, low=0.0, high=1.0e-3, unit="m"),
    "frames": Field("int", default=5, low=1, high=100),
}

BONDING_FIELDS = {
    "strain_threshold": Field("float", low=0.0, high=100.0, low_open=True,
                              help="plastic strain both interface particles need to bond"),
    "strain_threshold_source": Field("str", help="where the threshold comes from"),
    "strain_measure": Field("str", default="particle", choices=("particle", "kernel"),
                            help="the bonding strain of a particle, or its kernel average ([bonding] strain_measure)"),
    "kernel_passes": Field("int", default=1, low=1, high=100,
                           help="smoothing passes of the kernel strain, with strain_measure = \"kernel\""),
    "strength": Field("float", default=0.0, low=0.0, high=1.0e11, unit="Pa",
                      help="0 = the library's UTS of the softer material"),
    "fracture_energy": Field("float", default=0.0, low=0.0, high=1.0e6, unit="J/m^2",
                             help="0 = the library default"),
}

SIZE_LAW_FIELDS = {
    "exponent": Field("float", low=0.0, high=1.0, unit="1",
                      help="n of v_cr ~ d^-n for a pair studied at one diameter"),
    "source": Field("str", help="where n comes from"),
}

RESTITUTION_FIELDS = {
    "exponent": Field("float", default=0.5, low=0.0, high=2.0, unit="1",
                      help="k of e ~ v^-k when fewer than 2 rebounds give a fit"),
    "source": Field("str", default="assumed: e ~ v^-1/2, the elastic-plastic rebound law "
                                   "(Johnson 1985; Wu, Li, Thornton 2005)"),
}

PAIR_FIELDS = {
    "particle": Field("str"),
    "target": Field("str"),
    "velocities": Field("floats", low=10.0, high=3000.0, unit="m/s"),
    "diameters": Field("floats", default=(10.0e-6,), low=1.0e-6, high=1.0e-3, unit="m"),
    "tolerance": Field("float", default=50.0, low=1.0, high=1000.0, unit="m/s"),
    "particles_per_diameter": Field("int", default=8, low=4, high=40),
    "kernel_passes": Field("int", default=None, low=1, high=100,
                           help="this pair's passes of the kernel strain; default: [bonding] kernel_passes"),
    "end_time": Field("float", default=60.0e-9, low=1.0e-9, high=1.0e-6, unit="s"),
    "end_time_per_um": Field("float", default=0.0, low=0.0, high=1.0e-7, unit="s per um of diameter",
                             help="0 = end_time at every diameter"),
}


@dataclass(frozen=True)
class PairSpec:
    particle: str
    target: str
    velocities: tuple  # m/s
    diameters: tuple  # m
    tolerance: float  # m/s
    particles_per_diameter: int
    end_time: float  # s
    end_time_per_um: float = 0.0  # s per um of diameter; 0 = end_time at every diameter
    kernel_passes: int | None = None  # the pair's passes of the kernel strain; None: [bonding]'s

    def end_time_at(self, diameter: float) -> float:
        """End time [s] of the impact at `diameter` [m]; rounded to 12 digits so that
        6e-9 s/um at 10 um is the 60e-9 s a fixed end time gives (same study digest)."""
        if self.end_time_per_um <= 0.0:
            return self.end_time
        return float(f"{self.end_time_per_um * diameter * 1e6:.12g}")

    @property
    def folder(self) -> str:
        """The pair's folder under the work folder: Al-on-Ti6Al4V."""
        return f"{self.particle}-on-{self.target}"


@dataclass(frozen=True)
class BuildSpec:
    description: str
    impact: dict
    bonding: dict
    size_law: dict
    restitution: dict
    pairs: tuple  # PairSpec
    source: str = ""
    text: str = ""


def shipped_spec_path() -> Path:
    from coldspray import lammps_inputs
    return lammps_inputs.path("outcomes-build.toml")


def load_spec(path: str | Path | None = None, library: dict | None = None) -> BuildSpec:
    """Read and validate a build spec (default: the shipped lammps_inputs/outcomes-build.toml);
    every pair's studies are generated once here, so a bad entry is refused before LAMMPS runs."""
    path = Path(path) if path is not None else shipped_spec_path()
    spec = parse_spec(read_toml_text(path, "outcome build spec"), source=str(path))
    for i, pair in enumerate(spec.pairs):
        for d in pair.diameters:
            try:
                impact_study(spec, pair, d, library=library)
            except StudyError as exc:
                raise StudyError(f"the impact study it generates is refused: {exc}",
                                 source=spec.source, field=f"pair[{i}]") from None
    return spec


def parse_spec(text: str, source: str = "<outcome build spec>") -> BuildSpec:
    data = parse_toml(text, source)
    r = Reader(source)
    top = r.table(data, "", TOP_FIELDS)
    impact = r.table(top["impact"], "impact", IMPACT_FIELDS)
    bonding = r.table(top["bonding"], "bonding", BONDING_FIELDS)
    if bonding["strain_measure"] == "particle" and bonding["kernel_passes"] != 1:
        raise r.error("bonding.kernel_passes", f'{bonding["kernel_passes"]} needs strain_measure = '
                      '"kernel"; with "particle" only 1 is allowed')
    size_law = r.table(top["size_law"], "size_law", SIZE_LAW_FIELDS)
    restitution = r.table(top["restitution"], "restitution", RESTITUTION_FIELDS)
    pairs, seen = [], set()
    if not top["pair"]:
        raise r.error("pair", "give at least one [[pair]] table")
    for i, table in enumerate(top["pair"]):
        p = PairSpec(**r.table(table, f"pair[{i}]", PAIR_FIELDS))
        if p.end_time_per_um > 0.0 and "end_time" in table:
            raise r.error(f"pair[{i}].end_time", "give end_time (s, every diameter) or end_time_per_um "
                          "(s per um of diameter), not both")
        if p.kernel_passes is not None and bonding["strain_measure"] != "kernel":
            raise r.error(f"pair[{i}].kernel_passes", f'{p.kernel_passes} needs [bonding] strain_measure = '
                          '"kernel" (the passes smooth the kernel strain only)')
        if (p.particle, p.target) in seen:
            raise r.error(f"pair[{i}]", f"{p.particle} on {p.target} is listed twice")
        if len(set(p.diameters)) != len(p.diameters):
            raise r.error(f"pair[{i}].diameters", f"{list(p.diameters)} lists a diameter twice")
        seen.add((p.particle, p.target))
        pairs.append(p)
    return BuildSpec(top["description"], impact, bonding, size_law, restitution, tuple(pairs),
                     source, text)


def study_name(pair: PairSpec, diameter: float) -> str:
    return f"outcomes-{pair.particle}-on-{pair.target}-{diameter * 1e6:g}um"


def study_text(spec: BuildSpec, pair: PairSpec, diameter: float) -> str:
    """The impact study TOML of one pair at one diameter [m]: one sphere (disc in 2D) on a block
    of the target, bonding on, sized from the spec in diameters and spacings."""
    imp, bond = spec.impact, spec.bonding
    spacing = diameter / pair.particles_per_diameter
    width, depth = imp["block_width"] * diameter, imp["block_depth"] * diameter
    optional = "".join(f"{key} = {bond[key]!r}\n" for key in ("strength", "fracture_energy") if bond[key] > 0)
    if bond["strain_measure"] != "particle":
        passes = pair.kernel_passes if pair.kernel_passes is not None else bond["kernel_passes"]
        optional += f'strain_measure = "{bond["strain_measure"]}"\nkernel_passes = {passes}\n'
    return textwrap.dedent(f"""\
        # Generated by coldspray outcomes from {spec.source} (workflow/outcome_spec.py). Units: SI.
        [study]
        name = "{study_name(pair, diameter)}"
        description = "{pair.particle} on {pair.target}, {diameter * 1e6:g} um, bonding: outcome table"
        engine = "coldspray"
        dimension = {imp["dimension"]}
        velocities = [{", ".join(f"{v!r}" for v in pair.velocities)}]  # m/s
        end_time = {pair.end_time_at(diameter)!r}  # s

        [geometry]
        layout = "single"

        [geometry.single]
        material = "{pair.particle}"
        diameter = {diameter!r}  # m
        standoff = {imp["standoff"]!r}  # m

        [substrate]
        material = "{pair.target}"
        width = {width!r}  # m
        depth = {depth!r}  # m
        fixed_layers = 2
        absorbing_layer = {imp["damped_layer"] * spacing!r}  # m ({imp["damped_layer"]} spacings)

        [contact]
        friction = {imp["friction"]!r}
        stiffness = 1.0
        tangential = "{imp["tangential"]}"

        [bonding]
        enabled = true
        strain_threshold = {bond["strain_threshold"]!r}
        """) + optional + textwrap.dedent(f"""
        [numerics]
        particles_per_diameter = {pair.particles_per_diameter}
        frames = {imp["frames"]}
        """)


def impact_study(spec: BuildSpec, pair: PairSpec, diameter: float, library: dict | None = None):
    """The validated impact study (workflow.config.Study) of one pair at one diameter [m]."""
    from .config import parse_study
    return parse_study(study_text(spec, pair, diameter),
                       source=f"{spec.source} [{pair.folder}, {diameter * 1e6:g} um]", library=library)


def resolution_text(spec: BuildSpec, pair: PairSpec) -> str:
    """'3D, 8 SPH particles per diameter' of one pair's studies."""
    text = f"{spec.impact['dimension']}D, {pair.particles_per_diameter} SPH particles per diameter"
    if pair.kernel_passes is not None and pair.kernel_passes != spec.bonding["kernel_passes"]:
        text += f" (kernel strain {pair.kernel_passes} passes)"
    return text


def table_resolution(spec: BuildSpec) -> str:
    """The `resolution` of a table built from the spec: what every pair's studies share."""
    imp = spec.impact
    per = sorted({resolution_text(spec, p) for p in spec.pairs})
    ends = sorted({f"{p.end_time_per_um * 1e9:g} ns per um of diameter" if p.end_time_per_um > 0
                   else f"{p.end_time * 1e9:g} ns" for p in spec.pairs})
    if imp["dimension"] == 3:
        body, block = "sphere", f"{imp['block_width']:g} x {imp['block_width']:g} x {imp['block_depth']:g}"
    else:
        body, block = "disc (plane strain)", f"{imp['block_width']:g} x {imp['block_depth']:g}"
    return (f"{' / '.join(per)}, one {body} on a block {block} diameters, end time {' / '.join(ends)}, "
            f"bonding threshold {spec.bonding['strain_threshold']:g} ({spec.bonding['strain_threshold_source']}); "
            "not converged in resolution")
