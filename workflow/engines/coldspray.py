# SPDX-License-Identifier: GPL-2.0-or-later
"""The coldspray engine: the project's plugin (plugin/, styles coldspray/tlsph, coldspray/contact,
coldspray/integrate, coldspray/setvel, coldspray/absorb, compute coldspray/energy), the default.

Every energy channel is accumulated per particle by compute coldspray/energy and summed per body
group in the deck. Energies in J (3D) or J/m (2D plane strain, LAMMPS' 2D mode); temperatures in K.
"""
from __future__ import annotations

from coldspray.version import __version__
from ..deck_parts import DeckContext, Section, contact_pairs, group_id, material_rows, particle_variables
from ..geometry import substrate_block
from .base import Engine

# columns of compute coldspray/energy (plugin/README.md)
COLUMNS = {"ALLSE": 1, "ALLPD": 2, "ALLVD": 3, "ALLAE": 4, "ALLFD": 5, "ALLDMD": 6,
           "ALLCE": 7, "ALLWK": 8, "ALLTW": 14}
# with [bonding] enabled, columns 16-19: ALLBE, ALLBD, bonds held, contact pairs
BOND_COLUMNS = {"ALLBE": 16, "ALLBD": 17}

# energy channels per body group in thermo order, and the thermo value of each
_VALUES = {"ALLKE": "v_ke_{g}", "ALLIE": "v_ie_{g}",
           **{n: f"v_{n.lower()}_{{g}}" for n in COLUMNS},
           "ETOTAL": "v_et_{g}", "TMAX": "c_tmax_{g}",
           "ALLVDF": "v_allvdf_{g}", "ALLAEF": "v_allaef_{g}"}
CHANNELS = tuple(_VALUES)
BOND_CHANNELS = tuple(BOND_COLUMNS)

# Interface diagnostics per body (their units: workflow.thermo.INTERFACE_UNITS), over the body's SPH
# particles in contact with another body now (contact energy > 0); the highest speed across the
# impact direction shows material jetting at the contact edge.
_INTERFACE_VALUES = {"IFN": "v_ifn_{b}", "IFEP": "v_ifep_{b}", "IFT": "v_ift_{b}",
                     "IFTMAX": "v_iftmax_{b}", "IFQ": "v_ifq_{b}", "IFRATE": "v_ifrate_{b}",
                     "IFJET": "v_ifjet_{b}"}
_BOND_VALUES = {"IFBONDS": "c_bnd_{b}[1]", "IFPAIRS": "c_bnd_{b}[2]"}  # units: thermo.BOND_UNITS
INTERFACE_QUANTITIES = tuple(_INTERFACE_VALUES) + tuple(_BOND_VALUES)

NOTES = {
    "ALLIE": "ALLSE + ALLPD + ALLVD + ALLAE + ALLDMD + ALLTW, each accumulated per particle by the plugin",
    "ALLSE": "recoverable elastic strain energy of the current stress, per particle from the plugin: "
             "V (s:s/(4G) + p^2/(2K)), K = rho0 c0^2",
    "ALLTW": "the rest of the elastic stress work (integrated work minus ALLSE), mostly the work of the "
             "Grueneisen energy term Gamma0 rho0 Em (no Abaqus counterpart): negative where hot material expands",
    "ALLPD": "plastic dissipation of the JC radial return",
    "ALLVD": "artificial-viscosity dissipation",
    "ALLAE": "hourglass-control (artificial) energy",
    "ALLFD": "Coulomb friction dissipation of coldspray/contact (slip work; with the spring law the "
             "energy its stick springs hold is in ALLCE)",
    "ALLDMD": "elastic energy released by fully damaged (JC failure) particles",
    "ALLCE": "elastic energy of coldspray/contact penalty contacts and of its tangential stick springs "
             "(contact.tangential = \"spring\")",
    "ALLWK": "work done by the held bottom layers (fix coldspray/setvel)",
    "ETOTAL": "ALLKE + ALLIE + ALLFD + ALLCE - ALLWK",
    "ALLVDF": "the part of ALLVD booked by SPH particles failed (JC damage D = 1) by then, including "
              "what they booked before they failed; not added again to ETOTAL",
    "ALLAEF": "the part of ALLAE booked by SPH particles failed (JC damage D = 1) by then; not added "
              "again to ETOTAL",
}
# interface bonding ([bonding] enabled): the two bond channels, and ETOTAL with them
BOND_NOTES = {
    "ETOTAL": "ALLKE + ALLIE + ALLFD + ALLCE + ALLBE + ALLBD - ALLWK",
    "ALLBE": "elastic energy of the cohesive bonds between bodies (pair coldspray/contact), current value",
    "ALLBD": "fracture work dissipated by the cohesive bonds (G_c x area for each fully broken bond)",
}

_HEAT_NOTE = (
    "\nHeat conduction (numerics.heat_conduction): Fourier conduction between the SPH partners of a\n"
    "body, kappa = the material's thermal_conductivity [W/(m K)]; none across the contact.")

_BOND_NOTE = (
    "\nBonding: a contact pair bonds when it overlaps and both SPH particles have plastic strain\n"
    ">= bond_strain (fresh metal: oxide broken up by interface stretching); a bonded pair carries a\n"
    "bilinear cohesive law (bond_strength sigma_c [Pa], bond_energy G_c [J/m^2]) on its opening\n"
    "beyond touching; ALLBE its elastic energy, ALLBD its fracture work (lammps_inputs/bonding.toml).")
_KERNEL_NOTE = (
    "\nbondmeasure kernel: the plastic strain compared with bond_strain is each particle's kernel\n"
    "average over its body partners, applied bondpasses times (plugin/README.md, \"Which strain\").")


class ColdsprayEngine(Engine):
    name = "coldspray"
    summary = "'coldspray' (the coldspray plugin: coldspray/tlsph + coldspray/contact)"
    needs_plugin = True
    has_checkpoints = True
    has_bonding = True
    time_fix = "integ"
    # 0.3: a usual Coulomb coefficient for Ti/Ti and Al/Ti in cold-spray FE models (seed studies)
    default_friction = 0.3
    # temperature [K]; plastic strain below the JC damage triaxiality cut-off and the damage it
    # withheld [1] (analysis.damage_cutoff: where the cut-off acts)
    dump_extra = ("c_en[9]", "c_en[20]", "c_en[21]")
    dump_rename = (" colname c_en[9] temperature colname c_en[20] damage_cutoff_strain"
                   " colname c_en[21] damage_withheld")
    materials_note = (
        "SI values from the coldspray-smd material library (sources: lammps_inputs/materials.toml).\n"
        "All of them act: JC strength with thermal softening, Us-Up EOS with Gamma0, JC damage.")
    # docs/benchmarks.md: plugin 1.4 us in 2D, 1.5 us in 3D per particle and step on one core
    seconds_per_particle_step = {2: 1.4e-6, 3: 1.5e-6}
    # the contact penalty is numerical too: halved, it moves R by up to 10 % on seed-2d (docs/numerics.md)
    sensitivity_keys = ("timestep_safety", "bulk_linear+bulk_quadratic", "hourglass+hourglass_viscous",
                        "contact.stiffness")

    def skin_fraction(self, numerics) -> float:
        """The plugin keeps body partners by atom tag (plugin/README.md), so the neighbour list
        needs only the support plus a skin for its rebuild check, h/4 (docs/benchmarks.md,
        "Memory"); with a grown support (support_growth g) the skin reaches (g - 1) h, and 0.01 h
        more, as it had to while new partners came from a list built with the old radii. Nothing
        needs that any more: coldspray/tlsph searches new partners among the ghosts, which reach
        its cutoff (the grown support g h) + skin, and coldspray/contact's cutoff does not grow.
        It is kept because a smaller skin rebuilds the lists at other steps (other atom orders, so
        other summation orders): the grown-support case of tests/test_engine_coldspray.py with
        h/4 had the same reference updates (49) and no partner missing, but positions 9e-15
        relative and velocities 6e-11 m/s off at 15 ns, not bit-identical to its 0.51 h."""
        g = numerics.support_growth
        return 0.25 if g <= 1.0 else max(0.25, round(g - 1.0 + 0.01, 6))

    def neighbour_exclusions(self, ntypes: int) -> tuple[str, ...]:
        """coldspray/tlsph keeps no neighbour list (it finds partners itself where it records
        them) and coldspray/contact acts between bodies (molecule IDs); the workflow's decks give
        each body its own type (workflow/deck.py), so pairs of one type are pairs within a body and
        are left out of the lists: they were most of the entries (docs/benchmarks.md, "Memory").
        Not valid for a deck with several bodies of one type."""
        pairs = " ".join(f"exclude type {t} {t}" for t in range(1, ntypes + 1))
        return (f"neigh_modify    {pairs}    # no pair style needs a list of same-type pairs",)

    def check_available(self, study) -> None:
        from ..errors import StudyError
        from ..lammps_env import plugin_dir
        if plugin_dir() is None:
            raise StudyError("engine 'coldspray' needs the compiled plugin, which is not installed "
                             "(coldspray/plugin/coldsprayplugin.so); reinstall with `pip install .` "
                             "or `make test`, or set engine = 'stock'", source=study.source,
                             field="study.engine")

    def version_text(self) -> str:
        return f"coldspray plugin {__version__}"

    def cfl_wave_speed(self, c_longitudinal: float, numerics) -> float:
        # pair coldspray/tlsph: safety * h / (c_L (1 + 1.2 q1) + v)
        return c_longitudinal * (1.0 + 1.2 * numerics.q1)

    def parameter_rows(self, c: DeckContext) -> list[str]:
        num, study = c.study.numerics, c.study
        rows = [f"variable        beta     equal {num.taylor_quinney:.10g}    # Taylor-Quinney "
                "fraction of plastic work into heat",
                f"variable        mu       equal {study.contact.friction:.10g}    # Coulomb friction "
                "between bodies",
                f"variable        refup    equal {num.reference_update:.10g}    # reference update "
                "when max |F - I| exceeds it",
                f"variable        bv1      equal {num.bulk_linear:.10g}    # bulk viscosity, linear "
                "(viscosity volumetric)",
                f"variable        bv2      equal {num.bulk_quadratic:.10g}    # bulk viscosity, quadratic",
                f"variable        hgv      equal {num.hourglass_viscous:.10g}    # dissipative viscous "
                "hourglass control of plastic pairs, x rho c" + (" x sqrt(G_ep/G) where yielding "
                                                                 "(hgstiffness tangent)"
                                                                 if num.hourglass_stiffness == "tangent" else "")]
        if num.damage:
            rows.append(f"variable        dcut     equal {num.damage_cutoff:.10g}    # no JC damage "
                        "below this stress triaxiality")
        return rows

    def material_rows(self, m, damage: bool) -> list[tuple[str, float, str]]:
        rows = material_rows(m)
        if damage:
            rows += [(f"d{i}", getattr(m, f"jc_d{i}"), f"JC failure constant d{i}") for i in range(1, 6)]
        return rows

    def interactions(self, c: DeckContext) -> Section:
        from ..bonding import kernel_passes, passes_for_width
        num = c.study.numerics
        passes = kernel_passes(c.study.bonding, c.study.spacing, num.kernel_factor)
        yn = {True: "yes", False: "no"}
        pair = ["pair_style      hybrid/overlay coldspray/tlsph refupdate ${refup} "
                f"refmeasure {num.reference_update_measure} refbodies {num.reference_update_bodies} "
                f"supportgrowth {num.support_growth:.10g}"
                + (f" dmgpasses {passes_for_width(num.damage_width, c.study.spacing, num.kernel_factor)}"
                   if num.damage and num.damage_width > 0.0 else "") + " &",
                f"                viscosity {num.viscosity} hgplastic {num.hourglass_plastic} "
                f"hgframe {num.hourglass_frame} hgflow {num.hourglass_flow:.10g} "
                f"hgdamage {num.hourglass_damage} hgstiffness {num.hourglass_stiffness} "
                f"vischeat {yn[num.viscous_heating]} frictionheat {yn[num.friction_heating]} &",
                "                coldspray/contact mu ${mu} "
                f"tangential {c.study.contact.tangential} ktratio {c.study.contact.tangential_stiffness:.10g}"
                + ("" if c.study.contact.shear_limit == "none" else f" shearlimit {c.study.contact.shear_limit}")
                + (f" bondmeasure {c.study.bonding.strain_measure}"
                   if c.bonding and c.study.bonding.strain_measure != "particle" else "")
                + (f" bondpasses {passes}" if c.bonding and passes > 1 else "")]
        for i, name in enumerate(c.body_materials, start=1):
            g = group_id(name)
            damaged = _damaged(num, i == c.sub_type)
            pair += [f"pair_coeff      {i} {i} coldspray/tlsph rho0 ${{rho_{g}}} E ${{E_{g}}} nu ${{nu_{g}}} "
                     f"cp ${{cp_{g}}} q1 ${{q1}} q2 ${{q2}} hg ${{hg}} bv1 ${{bv1}} bv2 ${{bv2}} hgv ${{hgv}} &",
                     f"                A ${{A_{g}}} B ${{B_{g}}} n ${{n_{g}}} C ${{C_{g}}} epdot0 ${{epdot0_{g}}} "
                     f"m ${{M_{g}}} Ttrans ${{T0_{g}}} Tmelt ${{Tm_{g}}} beta ${{beta}} &",
                     f"                c0 ${{c0_{g}}} s ${{s_{g}}} Gamma0 ${{Gam_{g}}}"
                     + _kappa(c, name) + (" &" if damaged else
                                          f"    # no JC damage (numerics.damage_scope = {num.damage_scope})"
                                          if num.damage else "")]
            if damaged:
                pair.append(f"                d1 ${{d1_{g}}} d2 ${{d2_{g}}} d3 ${{d3_{g}}} d4 ${{d4_{g}}} "
                            f"d5 ${{d5_{g}}} dcut ${{dcut}}")
        for i, j, e in contact_pairs(c):
            pair.append(f"pair_coeff      {i} {j} coldspray/contact E {e:.10g} kfac {c.study.contact.stiffness:.10g}"
                        + _bond_keywords(c, i, j))
        return Section("interactions", tuple(pair), note=(
            "coldspray/tlsph inside each body; coldspray/contact between bodies: penalty contact as\n"
            f"stiff as the softer body (x {c.study.contact.stiffness:g}) with Coulomb friction mu."
            + (_HEAT_NOTE if num.heat_conduction else "") + (_BOND_NOTE if c.bonding else "")
            + (_KERNEL_NOTE if c.bonding and c.study.bonding.strain_measure == "kernel" else "")))

    def integration(self, c: DeckContext) -> Section:
        rows = ["fix             integ all coldspray/integrate safety ${sf}    # its scalar is the elapsed time [s]"]
        sub = c.study.substrate
        note = ""
        if sub.absorbing_layer > 0.0:
            blk = substrate_block(c.study)
            cl = c.study.materials[sub.material].longitudinal_wave_speed
            cmax = sub.absorbing_damping * cl / sub.absorbing_layer
            faces = (f"{blk.lo[0]:.10g} {blk.hi[0]:.10g} {blk.lo[1]:.10g}" if c.dim == 2 else
                     f"{blk.lo[0]:.10g} {blk.hi[0]:.10g} {blk.lo[1]:.10g} {blk.hi[1]:.10g} {blk.lo[2]:.10g}")
            rows.append(f"fix             absorb substrate coldspray/absorb {cmax:.10g} {sub.absorbing_layer:.10g} "
                        f"{faces}    # damped layer, books its work (ALLWK)")
            note = (f"Absorbing layer {sub.absorbing_layer:g} m thick inside the substrate's bottom and sides:\n"
                    f"damping c = cmax (1 - d/thickness)^2, cmax = {sub.absorbing_damping:g} c_L / thickness "
                    f"(c_L = {cl:.0f} m/s).")
        rows.append("fix             hold held coldspray/setvel 0 0 0    # bottom layers held; books its work (ALLWK)")
        return Section("time integration", tuple(rows), note=note)

    def energy(self, c: DeckContext) -> Section:
        cmds = [
            "compute         ke all ke/atom",
            "compute         en all coldspray/energy    # per particle: se pd vd ae fd dmd ce wk T D ep p q tw",
            "compute         ie all smd/internal/energy",
            "compute         epl all smd/plastic/strain",
            "compute         dmg all smd/damage",
        ]
        columns = dict(COLUMNS, **(BOND_COLUMNS if c.bonding else {}))
        # where the numerical channels sit: their part in fully damaged (failed) material
        cmds += ['variable        failed atom "c_en[10] >= 1.0"    # JC failure: D = 1',
                 "variable        vdfail atom v_failed*c_en[3]",
                 "variable        aefail atom v_failed*c_en[4]"]
        for g in c.groups:
            cols = " ".join(f"c_en[{k}]" for k in columns.values())
            cmds += [f"compute         kesum_{g} {g} reduce sum c_ke",
                     f"compute         esum_{g} {g} reduce sum {cols}",
                     f"compute         tmax_{g} {g} reduce max c_en[9]",
                     f"compute         fsum_{g} {g} reduce sum v_vdfail v_aefail",
                     f"variable        allvdf_{g} equal c_fsum_{g}[1]",
                     f"variable        allaef_{g} equal c_fsum_{g}[2]"]
            for k, name in enumerate(columns, start=1):
                cmds.append(f"variable        {name.lower()}_{g} equal c_esum_{g}[{k}]")
            bond_terms = f"+v_allbe_{g}+v_allbd_{g}" if c.bonding else ""
            cmds += [f"variable        ke_{g} equal c_kesum_{g}",
                     f"variable        ie_{g} equal v_allse_{g}+v_allpd_{g}+v_allvd_{g}+v_allae_{g}"
                     f"+v_alldmd_{g}+v_alltw_{g}",
                     f"variable        et_{g} equal v_ke_{g}+v_ie_{g}+v_allfd_{g}+v_allce_{g}{bond_terms}-v_allwk_{g}"]
        cmds += particle_variables(c.study)
        cmds += _interface_commands(c)
        if c.bonding:
            cmds += _bond_count_commands(c)
        return Section("energy channels", tuple(cmds), note=(
            "Every channel is accumulated per particle by the plugin (compute coldspray/energy) and\n"
            "summed per body group. ALLSE is the recoverable elastic strain energy of the current stress,\n"
            "V (s:s/(4G) + p^2/(2K)) with K = rho0 c0^2. ALLTW is the rest of the elastic stress work,\n"
            "mostly the work of the Grueneisen energy term Gamma0 rho0 Em (heat turned into motion where\n"
            "hot material expands; no Abaqus counterpart). ALLIE = ALLSE + ALLPD + ALLVD + ALLAE + ALLDMD +\n"
            "ALLTW; ETOTAL = ALLKE + ALLIE + ALLFD + ALLCE - ALLWK is conserved. TMAX: hottest particle [K].\n"
            "ALLVDF, ALLAEF: the parts of ALLVD and ALLAE held by SPH particles failed (JC D = 1) by then\n"
            "(what they booked before failing included); parts, not added again to ETOTAL.\n"
            "IF*_<body>: interface diagnostics over the body's SPH particles in contact now (count, mean\n"
            "plastic strain, mean and highest temperature [K], mean von Mises stress [Pa], mean plastic\n"
            "strain rate [1/s], highest speed across the impact direction [m/s])."))

    def group_channels(self, group: str, bonding: bool) -> list[tuple[str, str]]:
        rows = [(f"{ch}_{group}", _VALUES[ch].format(g=group)) for ch in CHANNELS]
        if bonding:
            rows += [(f"{ch}_{group}", f"v_{ch.lower()}_{group}") for ch in BOND_CHANNELS]
        return rows

    def body_channels(self, labels, bonding: bool) -> list[tuple[str, str]]:
        bodies = interface_bodies(labels)
        rows = [(f"{q}_{b}", v.format(b=b)) for b in bodies for q, v in _INTERFACE_VALUES.items()]
        if bonding:
            rows += [(f"{q}_{b}", v.format(b=b)) for b in bodies for q, v in _BOND_VALUES.items()]
        return rows

    def writes(self, table) -> bool:
        return "ALLWK_total" in table  # only this engine books the work of held layers

    def channel_notes(self, bonding: bool) -> dict[str, str]:
        return dict(NOTES, **BOND_NOTES) if bonding else dict(NOTES)

    def friction_reason(self, friction: float) -> str:
        return f"this study uses mu = {friction:g}"

    def seed_difference(self) -> str:
        return "engine: SPH against the seed's Lagrangian FE (C3D8R) with Abaqus contact"


def interface_bodies(labels) -> list[str]:
    """The bodies with interface diagnostics: every particle, then the substrate."""
    return [f"p{lab}" for lab in labels] + ["substrate"]


def _damaged(num, substrate: bool) -> bool:
    """Whether JC damage acts in a body: numerics.damage, limited by numerics.damage_scope."""
    if not num.damage:
        return False
    return num.damage_scope == "all" or (num.damage_scope == "substrate") == substrate


def _interface_commands(c: DeckContext) -> list[str]:
    lateral = "sqrt(vx*vx)" if c.dim == 2 else "sqrt(vx*vx+vy*vy)"
    cmds = ['variable        ic atom "c_en[7] > 0"    # in contact with another body now',
            "variable        icep atom v_ic*c_en[11]",
            "variable        ict atom v_ic*c_en[9]",
            "variable        icq atom v_ic*c_en[13]",
            "variable        icrate atom v_ic*c_en[15]",
            f"variable        icjet atom v_ic*{lateral}"]
    # One reduction over all bodies (chunk = molecule ID: particle i and the substrate, type and
    # molecule ID alike, workflow.deck), not one per body: each reduction over atom-style
    # variables holds a per-atom buffer (docs/benchmarks.md, "Memory").
    cmds += ["compute         body all chunk/atom molecule    # chunk m = body m (molecule ID)",
             "compute         ifs all reduce/chunk body sum v_ic v_icep v_ict v_icq v_icrate",
             "compute         ifx all reduce/chunk body max v_ict v_icjet"]
    for m, b in enumerate(interface_bodies(p.label for p in c.study.particles), start=1):
        cmds += [f"variable        ifn_{b} equal c_ifs[{m}][1]"]
        for k, name in ((2, "ep"), (3, "t"), (4, "q"), (5, "rate")):
            cmds.append(f"variable        if{name}_{b} equal c_ifs[{m}][{k}]/(c_ifs[{m}][1]+(c_ifs[{m}][1]==0))")
        cmds += [f"variable        iftmax_{b} equal c_ifx[{m}][1]",
                 f"variable        ifjet_{b} equal c_ifx[{m}][2]"]
    return cmds


def _kappa(c: DeckContext, material: str) -> str:
    """pair_coeff keyword of the thermal conductivity [W/(m K)] with numerics.heat_conduction."""
    if not c.study.numerics.heat_conduction:
        return ""
    return f" kappa {c.study.materials[material].thermal_conductivity:.10g}"


def _bond_keywords(c: DeckContext, i: int, j: int) -> str:
    if not c.bonding:
        return ""
    from ..bonding import pair_bond
    pb = pair_bond(c.study.bonding, c.body_materials[i - 1], c.body_materials[j - 1])
    return (f" &\n                bond_strain {pb.strain_threshold:.10g} bond_strength {pb.strength:.10g}"
            f" bond_energy {pb.fracture_energy:.10g}")


def _bond_count_commands(c: DeckContext) -> list[str]:
    """Per body: SPH bonds held now and contact pairs now (IFBONDS / IFPAIRS; bonded area
    fraction = IFBONDS / IFPAIRS)."""
    return [f"compute         bnd_{b} {b} reduce sum c_en[18] c_en[19]"
            for b in interface_bodies(p.label for p in c.study.particles)]
