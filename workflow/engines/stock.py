# SPDX-License-Identifier: GPL-2.0-or-later
"""The stock engine: LAMMPS' own smd/tlsph + smd/hertz from the pinned wheel (no plugin).

Its known defects (docs/engines.md) decide what it refuses and how its deck reads: Gamma0 = 0,
no friction, no JC failure, 2D as a one-layer slab. Energies in J (3D) or J/m (2D, the slab's
values divided by its thickness l0).
"""
from __future__ import annotations

from ..deck_parts import DeckContext, Section, contact_pairs, group_id, material_rows, particle_variables
from .base import Engine

# energy channels per body group, in Abaqus' names (ALLCE on the total group only)
CHANNELS = ("ALLKE", "ALLIE", "ALLSE", "ALLPD", "ALLCE", "ETOTAL")
# thermo value of each channel: the deck's variable, per group
_VALUES = {"ALLKE": "v_ke_{g}", "ALLIE": "v_ie_{g}", "ALLSE": "v_se_{g}", "ALLPD": "v_pd_{g}",
           "ALLCE": "v_ce_total", "ETOTAL": "v_et_{g}"}

NOTES = {
    "ALLIE": "internal energy of smd/tlsph: elastic + plastic + artificial viscous + hourglass work",
    "ALLSE": "elastic strain energy from each particle's Cauchy stress: V (s:s/(4G) + p^2/(2K))",
    "ALLPD": "ALLIE - ALLSE: plastic dissipation plus numerical (viscous, hourglass) dissipation",
    "ALLFD": "zero: stock smd/hertz contact has no friction",
    "ALLVD": "not separated by stock smd/tlsph: included in ALLPD",
    "ALLCE": "elastic energy of smd/hertz contacts; total group only (a contact is shared by two bodies)",
    "ETOTAL": "ALLKE + ALLIE + ALLCE (body groups: ALLKE + ALLIE)",
}

_NO_FAILURE = "needs engine = 'coldspray': stock smd/tlsph has no JC failure"


class StockEngine(Engine):
    name = "stock"
    summary = "'stock' (LAMMPS smd/tlsph + smd/hertz)"
    slab_2d = True  # LAMMPS' 2D mode breaks stock smd/tlsph (the deck's system note)
    time_fix = "dtfix"
    time_note = " (the keyword 'time' is wrong when\nthe step size varies)."
    default_friction = 0.0  # smd/hertz has none
    materials_note = (
        "SI values from the coldspray-smd material library (sources: lammps_inputs/materials.toml).\n"
        "Gam = 0: stock smd/tlsph applies the Grueneisen energy term with the wrong sign\n"
        "(tension instead of pressure), so the stock engine runs the Us-Up Hugoniot only.\n"
        "Stock smd/tlsph ignores the thermal-softening constants (T0, Tm, M are inert).")
    # docs/benchmarks.md: about 3 us per particle and step on one core
    seconds_per_particle_step = {2: 3.0e-6, 3: 3.0e-6}
    sensitivity_keys = ("timestep_safety", "q1", "hourglass")

    def refusals(self, *, substrate, contact, numerics, bonding) -> list[tuple[str, str]]:
        out = []
        if substrate.absorbing_layer > 0.0:
            out.append(("substrate.absorbing_layer",
                        f"value {substrate.absorbing_layer:g} m needs engine = 'coldspray' (fix "
                        "coldspray/absorb); allowed on the stock engine: 0"))
        if numerics.damage_d3 != "consistent":
            out.append(("numerics.damage_d3", _NO_FAILURE))
        if numerics.damage_cutoff != -1.0 / 3.0:
            out.append(("numerics.damage_cutoff", _NO_FAILURE))
        if numerics.damage_scope != "all":
            out.append(("numerics.damage_scope", _NO_FAILURE))
        if numerics.damage_width > 0.0:
            out.append(("numerics.damage_width", _NO_FAILURE))
        if contact.friction > 0.0:
            out.append(("contact.friction",
                        f"value {contact.friction:g} needs engine = 'coldspray': stock smd/hertz contact "
                        "has no friction; set friction = 0.0 or choose the coldspray engine"))
        if contact.shear_limit != "none":
            out.append(("contact.shear_limit", f"value '{contact.shear_limit}' needs engine = 'coldspray': "
                        "stock smd/hertz contact has no friction; allowed on the stock engine: 'none'"))
        if bonding.enabled:
            out.append(("bonding.enabled", "needs engine = 'coldspray': stock smd/hertz has no bonding"))
        if numerics.heat_conduction:
            out.append(("numerics.heat_conduction", "true needs engine = 'coldspray': stock smd/tlsph "
                        "has no heat conduction; allowed on the stock engine: false"))
        return out

    def version_text(self) -> str:
        from ..lammps_env import lammps_version
        return f"LAMMPS smd/tlsph {lammps_version()}"

    def material_rows(self, m, damage: bool) -> list[tuple[str, float, str]]:
        inert = ("T0", "Tm", "M")
        rows = []
        for key, value, what in material_rows(m):
            if key == "Gam":
                value, what = 0.0, f"Grueneisen Gamma0 (library value {m.eos_gamma0:g}; 0 on stock, see above)"
            elif key in inert:
                what += " (inert on stock)"
            rows.append((key, value, what))
        return rows  # no damage rows: stock smd/tlsph has no JC failure

    def interactions(self, c: DeckContext) -> Section:
        pair = ["pair_style      hybrid/overlay smd/tlsph smd/hertz 1.0"]
        for i, name in enumerate(c.body_materials, start=1):
            g = group_id(name)
            pair += [f"pair_coeff      {i} {i} smd/tlsph *COMMON ${{rho_{g}}} ${{E_{g}}} ${{nu_{g}}} "
                     f"${{q1}} ${{q2}} ${{hg}} ${{cp_{g}}} &",
                     f"                *EOS_SHOCK ${{c0_{g}}} ${{s_{g}}} ${{Gam_{g}}} &",
                     f"                *JOHNSON_COOK ${{A_{g}}} ${{B_{g}}} ${{n_{g}}} ${{C_{g}}} "
                     f"${{epdot0_{g}}} ${{T0_{g}}} ${{Tm_{g}}} ${{M_{g}}} &",
                     "                *END"]
        for i, j, e in contact_pairs(c):
            pair.append(f"pair_coeff      {i} {j} smd/hertz {c.study.contact.stiffness * e:.10g}")
        return Section("interactions", tuple(pair), note=(
            "smd/tlsph inside each body; smd/hertz penalty contact between bodies with stiffness\n"
            f"{c.study.contact.stiffness:g} x the softer body's E.\n"
            "No friction: stock smd/hertz is normal contact only."))

    def integration(self, c: DeckContext) -> Section:
        num = c.study.numerics
        c_max = max(m.longitudinal_wave_speed for m in c.unique.values())
        dt0 = num.timestep_safety * c.l0 / (c_max + c.velocity)
        return Section("time integration", (
            "fix             hold held smd/setvel 0 0 0    # bottom layers held; does no work",
            "fix             dtfix tlsph smd/adjust_dt ${sf}    # its scalar is the elapsed time [s]",
            "fix             integ tlsph smd/integrate_tlsph",
            f"timestep        {dt0:.6g}    # first step only; smd/adjust_dt sets the rest",
        ))

    def energy(self, c: DeckContext) -> Section:
        return Section("energy channels", tuple(_energy_commands(c)), note=(
            "ALLKE kinetic; ALLIE internal (stock lumps elastic, plastic, artificial viscous and\n"
            "hourglass work); ALLSE elastic strain energy from each particle's Cauchy stress,\n"
            "V (s:s/(4G) + p^2/(2K)); ALLPD = ALLIE - ALLSE (plastic plus numerical dissipation);\n"
            "ALLCE elastic contact energy (total only: contact is shared between two bodies);\n"
            "ETOTAL = ALLKE + ALLIE + ALLCE (per body group: ALLKE + ALLIE)."))

    def group_channels(self, group: str, bonding: bool) -> list[tuple[str, str]]:
        return [(f"{ch}_{group}", _VALUES[ch].format(g=group)) for ch in CHANNELS
                if ch != "ALLCE" or group == "total"]

    def writes(self, table) -> bool:
        return "ALLWK_total" not in table  # the coldspray engine books ALLWK

    def channel_notes(self, bonding: bool) -> dict[str, str]:
        return dict(NOTES)

    def friction_reason(self, friction: float) -> str:
        return "this engine has none"

    def seed_difference(self) -> str:
        return ("engine: the stock SMD engine has no thermal softening and runs Gamma0 = 0, so the "
                "high-velocity softening the seed relies on is absent")


def _moduli_variables(study) -> list[str]:
    """Per-atom shear and bulk moduli (Pa) from each body's material, for ALLSE."""
    gterms, kterms = [], []
    for p_group, mat in _group_materials(study):
        gterms.append(f"gmask({p_group})*${{G_{group_id(mat)}}}")
        kterms.append(f"gmask({p_group})*${{K_{group_id(mat)}}}")
    return ["variable        Gat atom " + "+".join(gterms),
            "variable        Kat atom " + "+".join(kterms)]


def _group_materials(study):
    seen = []
    for p in study.particles:
        g = group_id(p.material)
        if (g, p.material) not in seen:
            seen.append((g, p.material))
    seen.append(("substrate", study.substrate.material))
    return seen


def _energy_commands(c: DeckContext) -> list[str]:
    cmds = [
        "compute         ke all ke/atom",
        "compute         ie all smd/internal/energy",
        # contact energy as a global sum only: stock smd/tlsph keeps no per-atom energy, so
        # compute pe/atom under pair hybrid crashes; the total is all a balance needs
        "compute         cesum all pair smd/hertz",
        "compute         S all smd/tlsph/stress",
        "compute         vol all smd/vol",
        "compute         epl all smd/plastic/strain",
        "compute         dmg all smd/damage",
    ]
    cmds += _moduli_variables(c.study) + [
        "variable        pat atom -(c_S[1]+c_S[2]+c_S[3])/3",
        "variable        seat atom c_vol*(((c_S[1]+v_pat)^2+(c_S[2]+v_pat)^2+(c_S[3]+v_pat)^2"
        "+2*(c_S[4]^2+c_S[5]^2+c_S[6]^2))/(4*v_Gat)+v_pat^2/(2*v_Kat))",
    ]
    for g in c.groups:
        cmds += [
            f"compute         kesum_{g} {g} reduce sum c_ke",
            f"compute         iesum_{g} {g} reduce sum c_ie",
            f"compute         sesum_{g} {g} reduce sum v_seat",
            f"variable        ke_{g} equal c_kesum_{g}/${{thick}}",
            f"variable        ie_{g} equal c_iesum_{g}/${{thick}}",
            f"variable        se_{g} equal c_sesum_{g}/${{thick}}",
            f"variable        pd_{g} equal (c_iesum_{g}-c_sesum_{g})/${{thick}}",
        ]
        if g == "total":
            cmds += ["variable        ce_total equal c_cesum/${thick}",
                     "variable        et_total equal v_ke_total+v_ie_total+v_ce_total"]
        else:
            cmds.append(f"variable        et_{g} equal v_ke_{g}+v_ie_{g}    # no contact share")
    return cmds + particle_variables(c.study)
