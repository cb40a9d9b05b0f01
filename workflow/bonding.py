# SPDX-License-Identifier: GPL-2.0-or-later
"""The study's [bonding] table and the bond parameters of each contact pair (issue 13 item 2).

    [bonding]
    enabled = false            # default: off, so shipped results do not change until calibrated
    strain_threshold = 1.0     # plastic strain both interface particles need to bond
    strength = 300e6           # [Pa] optional: bond tensile strength for every pair
    fracture_energy = 3.58     # [J/m^2] optional: bond fracture energy for every pair
    strain_measure = "particle"  # or "kernel": the strain the threshold is compared with
    kernel_passes = 1          # "kernel": times the average is applied (a wider filter)
    kernel_width = 1.1e-6      # [m] optional, "kernel": the filter's width instead of its passes

Without `strength` a pair takes the ultimate tensile strength of its softer material, without
`fracture_energy` the smaller fracture energy of its two materials (the ideal work of
separation 2 gamma_s of each metal), without `strain_threshold` the default, all from
lammps_inputs/bonding.toml (values and sources there). The plugin side is pair_coeff ... bond_strain bond_strength
bond_energy of pair coldspray/contact (plugin/README.md).
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from functools import lru_cache

from coldspray import lammps_inputs
from .errors import StudyError
from .schema import Field, Reader


@dataclass(frozen=True)
class Bonding:
    enabled: bool = False
    strain_threshold: float | None = None  # None: lammps_inputs/bonding.toml default
    strength: float | None = None  # Pa; None: UTS of the softer material of each pair
    fracture_energy: float | None = None  # J/m^2; None: the smaller of the pair's bonding.toml values
    strain_measure: str = "particle"  # "kernel": kernel average over the particle's body partners
    kernel_passes: int = 1  # "kernel": the average applied this many times (width ~ sqrt(n) kernels)
    kernel_width: float | None = None  # m, "kernel": the filter's width; the passes follow the spacing


# one pass of the kernel average spreads over about 0.26 x the support per axis, n passes over
# sqrt(n) times that (plugin/README.md, "Which strain"): 2 passes at a 1.5 um spacing and the
# default support of 2.01 spacings are 1.1 um
PASS_WIDTH = 0.26


def passes_for_width(width: float, spacing: float, kernel_factor: float) -> int:
    """Passes of the kernel average whose width sqrt(n) x PASS_WIDTH x kernel_factor x spacing is
    nearest `width` [m] (n >= 1, n in proportion to the square of the resolution)."""
    n = (width / (PASS_WIDTH * kernel_factor * spacing)) ** 2
    return max(1, min(100, math.floor(n + 0.5)))


def kernel_passes(b: "Bonding", spacing: float, kernel_factor: float) -> int:
    """Passes of the kernel average the deck gets: kernel_passes, or with kernel_width w [m]
    the n whose width sqrt(n) x PASS_WIDTH x kernel_factor x spacing is nearest w (n >= 1, n in
    proportion to the square of the resolution), so a study keeps its filter when its
    particles_per_diameter changes."""
    if b.kernel_width is None:
        return b.kernel_passes
    return passes_for_width(b.kernel_width, spacing, kernel_factor)


BONDING_FIELDS = {
    "enabled": Field("bool", default=False, help="interface bonding in the contact (coldspray engine)"),
    "strain_threshold": Field("float", default=None, low=0.0, high=100.0,
                              help="equivalent plastic strain both particles need to bond"),
    "strength": Field("float", default=None, low=0.0, high=1.0e11, low_open=True, unit="Pa",
                      help="bond tensile strength; default: UTS of the softer material"),
    "fracture_energy": Field("float", default=None, low=0.0, high=1.0e6, low_open=True, unit="J/m^2",
                             help="bond fracture energy (area under the traction-separation law); "
                                  "default: the smaller of the two materials' values"),
    "strain_measure": Field("str", default="particle", choices=("particle", "kernel"),
                            help="plastic strain the threshold reads: each interface particle's own, "
                                 "or its kernel average over its body partners (about two spacings)"),
    "kernel_passes": Field("int", default=1, low=1, high=100,
                           help="strain_measure \"kernel\": times the average is applied; n passes "
                                "average over about sqrt(n) kernel widths, so n in proportion to the "
                                "square of particles_per_diameter keeps the physical width"),
    "kernel_width": Field("float", default=None, low=0.0, high=1.0e-2, low_open=True, unit="m",
                          help="strain_measure \"kernel\": the filter's width instead of kernel_passes; "
                               "the passes follow the spacing (n nearest (width / (0.26 kernel_factor "
                               "spacing))^2, at least 1), so the criterion keeps its meaning when "
                               "particles_per_diameter changes"),
}


@lru_cache(maxsize=1)
def bonding_data() -> dict:
    with open(lammps_inputs.path("bonding.toml"), "rb") as fh:
        return tomllib.load(fh)


def parse_bonding(r: Reader, table) -> Bonding:
    """The [bonding] table; an engine without bonding refuses enabled = true (Engine.refusals)."""
    b = Bonding(**r.table(table, "bonding", BONDING_FIELDS))
    if b.kernel_passes > 1 and b.strain_measure != "kernel":
        raise r.error("bonding.kernel_passes", f"is {b.kernel_passes}, but it only applies to "
                      f'strain_measure = "kernel" (the study has "{b.strain_measure}"); set '
                      'strain_measure = "kernel" or leave kernel_passes at 1')
    if b.kernel_width is not None and b.strain_measure != "kernel":
        raise r.error("bonding.kernel_width", f"is {b.kernel_width:g} m, but it only applies to "
                      f'strain_measure = "kernel" (the study has "{b.strain_measure}"); set '
                      'strain_measure = "kernel" or leave kernel_width out')
    if b.kernel_width is not None and b.kernel_passes > 1:
        raise r.error("bonding.kernel_width", f"is given with kernel_passes = {b.kernel_passes}: give "
                      "one of them (kernel_width sets the passes from the spacing)")
    return b


def check_materials(r: Reader, b: Bonding, names) -> None:
    """Every material of a bonding study needs a strength and a fracture energy in bonding.toml
    unless the study gives them."""
    if not b.enabled:
        return
    data = bonding_data()
    for field, table, what, unit in (("strength", "tensile_strength", "tensile strength", "Pa"),
                                     ("fracture_energy", "fracture_energy", "fracture energy", "J/m^2")):
        if getattr(b, field) is not None:
            continue
        known = data[table]
        for name in names:
            if name not in known:
                raise r.error(f"bonding.{field}", f"material {name!r} has no {what} in "
                              f"lammps_inputs/bonding.toml (known: {', '.join(sorted(known))}); set "
                              f"bonding.{field} [{unit}] in the study")


@dataclass(frozen=True)
class PairBond:
    strain_threshold: float
    strength: float  # Pa
    fracture_energy: float  # J/m^2

    @property
    def critical_opening(self) -> float:
        """m, u_c = 2 G_c / sigma_c, where the traction has fallen to zero."""
        return 2.0 * self.fracture_energy / self.strength


def _weaker(table: str, material_i: str, material_j: str, field: str) -> float:
    """The smaller bonding.toml value of the two materials: a bond is no stronger, and no
    tougher, than its weaker side."""
    values = bonding_data()[table]
    try:
        return min(values[material_i]["value"], values[material_j]["value"])
    except KeyError as exc:
        raise StudyError(f"no {table.replace('_', ' ')} for {exc.args[0]!r} in bonding.toml",
                         field=f"bonding.{field}") from None


def pair_bond(b: Bonding, material_i: str, material_j: str) -> PairBond:
    data = bonding_data()
    eps = b.strain_threshold if b.strain_threshold is not None else data["defaults"]["strain_threshold"]["value"]
    sc = b.strength if b.strength is not None else _weaker("tensile_strength", material_i, material_j, "strength")
    gc = (b.fracture_energy if b.fracture_energy is not None
          else _weaker("fracture_energy", material_i, material_j, "fracture_energy"))
    return PairBond(float(eps), float(sc), float(gc))
