# SPDX-License-Identifier: GPL-2.0-or-later
"""Impact-outcome table: what happens when a powder particle of diameter d hits a target at
normal speed v (SI: m, m/s). One entry per (particle material, target material); the target is
the substrate or an already deposited particle. Pure functions, no LAMMPS.

Per pair (TOML keys of an [[pair]] table):
  vcr_F, vcr_n   critical velocity v_cr(d) = vcr_F * (d / 1 um)^-vcr_n  [m/s] (size law of
                 Dowding et al. 2020; vcr_n = 0 for one velocity at every size)
  vcr_open_high  true: no studied speed bonded; v_cr is above the stored value (a lower bound),
                 and the pair never bonds in the DEM (bond probability 0)
  vcr_spread     relative standard deviation of v_cr between particles [1]: the bonding
                 probability is p(v, d) = Phi((v - v_cr) / (vcr_spread v_cr)); 0 = a sharp step
  ver_ratio      erosion velocity v_er = ver_ratio * v_cr [1]; 0 = no erosion
  restitution, restitution_velocity, restitution_exponent
                 rebound restitution e(v) = restitution * (v / restitution_velocity)^-exponent [1]
                 (a negative exponent, fitted to simulated rebounds, makes e grow with v; at most 1)
  flattening     splat diameter / particle diameter of a bonded particle [1]
  *_source       provenance of each quantity: "published: ...", "assumed: <reason>" or
                 "simulated: study <name> <digest> at <resolution>"
Top level: format, description, resolution (of the impact simulations it came from, or none),
studies (name, digest, resolution of each study it came from).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import StudyError
from .schema import Field, Reader, parse_toml, read_toml_text

FORMAT = "coldspray-smd/outcomes/1"
D_UNIT = 1.0e-6  # m, the diameter unit of the size law (as in Dowding et al. 2020)
# a bonding probability below this counts as none (Phi(Z_NEGLIGIBLE) = P_NEGLIGIBLE): a rebound
# slower than every pair's v_cr (1 + spread Z) can bond nowhere later (workflow/deposition_runner)
P_NEGLIGIBLE = 1.0e-12
Z_NEGLIGIBLE = -7.034  # standard normal quantile of 1e-12

TOP_FIELDS = {
    "format": Field("str", choices=(FORMAT,)),
    "description": Field("str", default=""),
    "resolution": Field("str", help="of the impact simulations the table came from, or 'none: ...'"),
    "studies": Field("tables", default=[]),
    "pair": Field("tables"),
}

STUDY_FIELDS = {"name": Field("str"), "digest": Field("str"), "resolution": Field("str")}

PAIR_FIELDS = {
    "particle": Field("str"),
    "target": Field("str"),
    "vcr_F": Field("float", low=1.0, high=1.0e5, unit="m/s", help="v_cr at d = 1 um"),
    "vcr_n": Field("float", default=0.0, low=0.0, high=1.0, unit="1"),
    "vcr_open_high": Field("bool", default=False,
                           help="true: bonds at no studied speed, v_cr above vcr_F d^-n; never bonds"),
    "vcr_spread": Field("float", default=0.0, low=0.0, high=1.0, unit="1"),
    "vcr_source": Field("str"),
    "ver_ratio": Field("float", default=0.0, low=0.0, high=100.0, unit="1", help="0 = no erosion"),
    "ver_source": Field("str", default=""),
    "restitution": Field("float", low=0.0, high=1.0, unit="1"),
    "restitution_velocity": Field("float", default=500.0, low=1.0, high=1.0e4, unit="m/s"),
    "restitution_exponent": Field("float", default=0.5, low=-2.0, high=2.0, unit="1"),
    "restitution_source": Field("str"),
    "flattening": Field("float", low=1.0, high=10.0, unit="1"),
    "flattening_source": Field("str"),
    "schmidt_vcr": Field("float", default=0.0, low=0.0, high=1.0e5, unit="m/s",
                         help="Schmidt et al. (2006) estimate, for comparison only"),
}


@dataclass(frozen=True)
class PairOutcome:
    particle: str
    target: str
    vcr_F: float  # m/s at 1 um
    vcr_n: float
    vcr_spread: float
    vcr_source: str
    ver_ratio: float
    ver_source: str
    restitution: float
    restitution_velocity: float  # m/s
    restitution_exponent: float
    restitution_source: str
    flattening: float
    flattening_source: str
    schmidt_vcr: float = 0.0  # m/s
    vcr_open_high: bool = False  # no studied speed bonded: v_cr above v_cr(d); never bonds

    def v_cr(self, d):
        """m/s, critical velocity at diameter d [m] (array or scalar)."""
        return self.vcr_F * np.power(np.asarray(d, dtype=float) / D_UNIT, -self.vcr_n)

    def bond_probability(self, v, d):
        """Probability [1] that an impact at normal speed v [m/s] bonds (0 above v_er, and 0
        everywhere for a pair that bonded at no simulated speed: vcr_open_high)."""
        v = np.asarray(v, dtype=float)
        if self.vcr_open_high:
            return np.zeros(np.broadcast(v, np.asarray(d, dtype=float)).shape)
        vc = self.v_cr(d)
        if self.vcr_spread > 0.0:
            z = (v - vc) / (self.vcr_spread * vc)
            p = 0.5 * (1.0 + _erf(z / math.sqrt(2.0)))
        else:
            p = (v >= vc).astype(float)
        if self.ver_ratio > 0.0:
            p = np.where(v >= self.ver_ratio * vc, 0.0, p)
        return p

    def lowest_consequential_speed(self, d):
        """m/s, the lowest impact speed at diameter d [m] at which an impact can still bond
        (probability >= P_NEGLIGIBLE) or erode; below it the impact is certainly a rebound."""
        vc = self.v_cr(d)
        v = vc * max(1.0 + self.vcr_spread * Z_NEGLIGIBLE, 0.0) if self.vcr_spread > 0.0 else vc
        if self.vcr_open_high:  # never bonds: only erosion can matter
            v = np.full(np.shape(vc), np.inf)
        if self.ver_ratio > 0.0:
            v = np.minimum(v, self.ver_ratio * vc)
        return v

    def erodes(self, v, d):
        """True where an impact at v [m/s] erodes (v >= v_er)."""
        v = np.asarray(v, dtype=float)
        if self.ver_ratio <= 0.0:
            return np.zeros(v.shape, dtype=bool)
        return v >= self.ver_ratio * self.v_cr(d)

    def restitution_at(self, v):
        """Restitution [1] of a rebound at normal speed v [m/s], at most 1."""
        v = np.maximum(np.asarray(v, dtype=float), 1.0)
        e = self.restitution * np.power(v / self.restitution_velocity, -self.restitution_exponent)
        return np.minimum(e, 1.0)


def _erf(x):
    x = np.asarray(x, dtype=float)
    return np.fromiter((math.erf(v) for v in x.ravel()), float, x.size).reshape(x.shape)


@dataclass(frozen=True)
class OutcomeTable:
    description: str
    resolution: str
    studies: tuple  # of dicts name, digest, resolution
    pairs: dict  # (particle, target) -> PairOutcome
    source: str = ""

    def pair(self, particle: str, target: str) -> PairOutcome:
        try:
            return self.pairs[(particle, target)]
        except KeyError:
            have = ", ".join(f"{p} on {t}" for p, t in sorted(self.pairs))
            raise StudyError(f"has no entry for {particle} on {target}; it holds: {have}",
                             source=self.source, field="pair") from None

    def check_covers(self, particles, targets, source: str | None = None, field: str = "study.outcomes"):
        """Every particle material against every target material must have an entry."""
        missing = [f"{p} on {t}" for p in particles for t in targets if (p, t) not in self.pairs]
        if missing:
            raise StudyError(f"the outcome table {self.source} has no entry for {', '.join(missing)}; "
                             "add [[pair]] tables for them (or build one with `coldspray outcomes`)",
                             source=source, field=field)


def largest_flattening(pairs: dict, particles=None) -> float:
    """[1] the largest flattening a splat can have: over the pairs {(particle, target):
    PairOutcome} that can bond (a vcr_open_high pair makes no splat), of the given particle
    materials (None: all); 1 when none can bond."""
    return max([p.flattening for (part, _t), p in pairs.items()
                if not p.vcr_open_high and (particles is None or part in particles)] or [1.0])


def shipped_path() -> Path:
    """The shipped table built from the project's own impacts (what `outcomes = "shipped"` loads)."""
    from coldspray import lammps_inputs
    return lammps_inputs.path("outcomes.toml")


def published_path() -> Path:
    """The shipped table of published laws and stated assumptions (`coldspray outcomes --published`)."""
    from coldspray import lammps_inputs
    return lammps_inputs.path("outcomes-published.toml")


def load_outcomes(path: str | Path | None = None) -> OutcomeTable:
    """Read and validate an outcome table (default: the shipped one)."""
    path = Path(path) if path is not None else shipped_path()
    text = read_toml_text(path, "outcome table")
    return parse_outcomes(text, source=str(path))


def parse_outcomes(text: str, source: str = "<outcomes>") -> OutcomeTable:
    data = parse_toml(text, source)
    r = Reader(source)
    top = r.table(data, "", TOP_FIELDS)
    studies = tuple(r.table(s, f"studies[{i}]", STUDY_FIELDS) for i, s in enumerate(top["studies"]))
    pairs = {}
    for i, table in enumerate(top["pair"]):
        p = PairOutcome(**r.table(table, f"pair[{i}]", PAIR_FIELDS))
        key = (p.particle, p.target)
        if key in pairs:
            raise r.error(f"pair[{i}]", f"{p.particle} on {p.target} is listed twice")
        pairs[key] = p
    return OutcomeTable(top["description"], top["resolution"], studies, pairs, source)


def render_outcomes(table: OutcomeTable, header: str = "") -> str:
    """The table as TOML (the format parse_outcomes reads)."""
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    lines += [f"format = {_q(FORMAT)}", f"description = {_q(table.description)}",
              f"resolution = {_q(table.resolution)}", ""]
    for s in table.studies:
        lines += ["[[studies]]"] + [f"{k} = {_q(s[k])}" for k in ("name", "digest", "resolution")] + [""]
    for p in table.pairs.values():
        lines.append("[[pair]]")
        for key in PAIR_FIELDS:
            v = getattr(p, key)
            if isinstance(v, bool):
                lines.append(f"{key} = {'true' if v else 'false'}")
            else:
                lines.append(f"{key} = {_q(v) if isinstance(v, str) else repr(float(v))}")
        lines.append("")
    return "\n".join(lines)


def _q(text: str) -> str:
    return '"' + str(text).replace("\\", "\\\\").replace('"', '\\"') + '"'
