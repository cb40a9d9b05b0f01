# SPDX-License-Identifier: GPL-2.0-or-later
"""Interface bonding of pair coldspray/contact (issue 13, items 2 and 8), real LAMMPS with the
plugin on plugin/examples/bond-pull-2d.lammps: two elastic 10 x 5 blocks bonded along their
interface (bond_strain 0: every touching pair bonds at the first force evaluation, 10 bonds of
area l0 x 1 m), the bottom rows held, the top rows pulled up at V = 0.25 m/s by fix coldspray/setvel (the sudden
start sends a stress wave of rho c V = 5 MPa, 5 % of sigma_c, through the blocks).
The reaction force is the pulled rows' work rate, F = d(ALLWK)/dt / v; the interface strength
is Fc = 10 sigma_c l0 and the fracture work of all bonds G_c x 10 l0."""
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "plugin"))
import testing_support as ts  # noqa: E402

pytestmark = [pytest.mark.plugin, pytest.mark.lammps, pytest.mark.usefixtures("plugin_built")]
V = 0.25
NAMES = ["t", "wk", "bd", "be", "etot", "bonds", "conts", "ylow"]


def start(**kw):
    lmp = ts.load_deck("bond-pull-2d.lammps", **kw)
    return lmp


def set_pull(lmp, v):
    lmp.command("unfix pull")
    lmp.command(f"fix pull pull coldspray/setvel 0 {v} 0")
    lmp.command("run 0 post no")  # a fix was replaced: set it up before `run ... pre no`


def pull(lmp, nsteps, chunk, v=V):
    """Run in chunks; rows of NAMES after each chunk and the reaction force of each chunk."""
    rows = [[ts.var(lmp, n) for n in NAMES]]
    done = 0
    while done < nsteps:
        lmp.command(f"run {chunk} pre no post no")
        done += chunk
        rows.append([ts.var(lmp, n) for n in NAMES])
    r = {n: np.array([row[k] for row in rows]) for k, n in enumerate(NAMES)}
    r["F"] = np.diff(r["wk"]) / np.diff(r["t"]) / v if v else np.zeros(len(rows) - 1)
    return r


def test_bonds_form_only_above_the_strain_threshold():
    lmp = start()
    assert ts.var(lmp, "bonds") == 10.0  # every touching interface pair of the top block
    assert ts.var(lmp, "conts") == 10.0
    elastic = start(eb=0.2)  # elastic blocks never reach plastic strain 0.2: no bond
    assert ts.var(elastic, "bonds") == 0.0
    assert ts.var(elastic, "conts") == 10.0


def test_bonding_keywords_are_checked():
    lmp = ts.new_lammps()
    so, _ = ts.build_plugin()
    with pytest.raises(Exception, match="bonding needs"):
        lmp.commands_string("\n".join([
            f"plugin load {so}", "units si", "atom_style smd", "region b block 0 1 0 1 0 1",
            "create_box 1 b", "pair_style coldspray/contact",
            "pair_coeff * * E 1e11 bond_strain 0.5"]))


def test_bond_holds_below_its_strength_through_neighbour_rebuilds():
    lmp = start()
    fc = ts.var(lmp, "Fc")
    set_pull(lmp, V)
    r = pull(lmp, 12000, 100)
    k = int(np.argmax(r["F"] > 0.8 * fc))  # first chunk above 80 % of the strength
    assert k > 0
    lmp2 = start()
    set_pull(lmp2, V)
    pull(lmp2, 100 * k, 100)  # the same pull, stopped there
    set_pull(lmp2, 0.0)
    lmp2.command("neigh_modify every 1 delay 0 check no")  # rebuild the lists every step
    lmp2.command("run 0 post no")
    before = ts.var(lmp2, "bonds")
    h = pull(lmp2, 6000, 200, v=0.0)
    assert before == 10.0
    assert np.all(h["bonds"] == 10.0)  # held, through 6000 list rebuilds
    assert np.max(h["bd"]) == 0.0  # and undamaged: the traction never reached sigma_c
    assert np.max(h["be"]) > 0.0
    # still loaded: the bonds' elastic energy ~ 1/2 T u0 A at T ~ 0.8 sigma_c
    sc, l0, e = 100e6, 1e-6, 100e9
    u0 = sc * l0 / e
    full = 10 * 0.5 * sc * u0 * l0
    assert 0.3 * full < h["be"][-1] < full


def test_bond_separates_above_its_strength_and_books_the_fracture_work():
    lmp = start()
    fc, ga = ts.var(lmp, "Fc"), ts.var(lmp, "GA")
    set_pull(lmp, V)
    e0 = ts.var(lmp, "etot")  # after the pulled rows were set moving
    # pull until every bond has broken (the step count depends on the engine's CFL step), then
    # a little more so the blocks are clearly apart
    r = pull(lmp, 20000, 100)
    for _ in range(20):
        if r["bonds"][-1] == 0.0:
            break
        more = pull(lmp, 5000, 100)
        r = {k: np.concatenate([r[k], more[k][1:] if k != "F" else more[k]]) for k in r}
    more = pull(lmp, 4000, 100)
    r = {k: np.concatenate([r[k], more[k][1:] if k != "F" else more[k]]) for k in r}
    peak = float(np.max(r["F"]))
    assert 0.9 < peak / fc < 1.05  # the interface fails at its strength
    assert r["bonds"][-1] == 0.0  # every bond broke
    assert abs(r["bd"][-1] / ga - 1.0) < 0.01  # fracture work = G_c x bonded area
    assert r["be"][-1] == 0.0
    uc = 2 * 5.0 / 100e6
    assert r["ylow"][-1] > 0.5e-6 + uc  # the blocks are apart
    # energy balance, relative to the work done on the system
    drift = np.max(np.abs(r["etot"] - e0)) / r["wk"][-1]
    assert drift < 0.005


def test_bond_two_ranks_match_one_rank():
    prints = ["bd", "be", "wk", "etot", "bonds"]
    args = dict(nsteps=12000, vpull=V, px=1, py=2)  # ranks split at the interface: every bond crosses
    two = ts.run_deck_mpi("bond-pull-2d.lammps", 2, args, prints)
    one = ts.run_deck_mpi("bond-pull-2d.lammps", 1, dict(nsteps=12000, vpull=V), prints)
    assert one[0] > 0.0 and one[4] == 10.0  # mid-softening: damaged, not yet broken
    for a, b in zip(one, two):
        assert abs(a - b) <= 1e-6 * abs(a) + 1e-30



def test_bonds_migrate_with_their_atoms_between_ranks():
    """Everything moves sideways at 20 m/s across the x split of 2 ranks (about 3 um in 12000 steps,
    ~40 % of the bonded pairs change rank) while the top is pulled: same as one rank."""
    prints = ["bd", "be", "wk", "bonds", "xc"]
    args = dict(nsteps=12000, vpull=V, vx=20.0, bx="f", xpad=8)
    drv = dict(args, px=2, py=1)
    two = ts.run_deck_mpi("bond-pull-2d.lammps", 2, drv, prints)
    one = ts.run_deck_mpi("bond-pull-2d.lammps", 1, args, prints)
    assert one[4] > 2.5e-6  # the blocks' centre moved 2.5+ um across the split at x = 0
    assert one[0] > 0.0 and one[3] == 10.0
    for a, b in zip(one, two):
        assert abs(a - b) <= 1e-6 * abs(a) + 1e-30

def test_single_bond_3d_law_and_energy():
    """Two SPH particles in 3D with only coldspray/contact (no body), one held and one pulled
    apart at constant speed: the work done equals G_c l0^2 once the bond is gone, all of it in
    ALLBD, and the peak bond energy is the elastic triangle 1/2 sigma_c u0 l0^2."""
    l0, E, sc, gc = 1.0e-6, 100.0e9, 300.0e6, 2.0
    lmp = ts.new_lammps()
    so, _ = ts.build_plugin()
    lmp.commands_string("\n".join([
        "units si", "dimension 3", "boundary f f f", "atom_style smd", "atom_modify map array",
        "comm_modify vel yes", "newton off",
        "region box block -5e-6 5e-6 -5e-6 5e-6 -5e-6 5e-6 units box", "create_box 2 box",
        "create_atoms 1 single 0 0 0 units box", f"create_atoms 2 single 0 0 {0.9999 * l0} units box",
        "set type 1 mol 1", "set type 2 mol 2", f"set group all diameter {2 * l0}",
        f"set group all smd/contact/radius {0.5 * l0}", f"set group all volume {l0 ** 3}",
        "set group all smd/mass/density 8900", f"neighbor {l0} bin",
        "pair_style coldspray/contact mu 0",
        f"pair_coeff * * E {E} bond_strain 0 bond_strength {sc} bond_energy {gc}",
        "group a type 1", "group b type 2",
        "fix integ all coldspray/integrate safety 0.1",
        "fix hold a coldspray/setvel 0 0 0", "fix pull b coldspray/setvel 0 0 0.5",
        "compute en all coldspray/energy", "compute nb all reduce sum c_en[18]",
        "variable wk equal c_en[9]", "variable be equal c_en[12]", "variable bd equal c_en[13]",
        "variable ce equal c_en[8]", "variable bonds equal c_nb", "variable dz equal z[2]-z[1]",
        "thermo_style custom step v_dz v_bonds", "run 0 post no"]))
    assert ts.var(lmp, "bonds") == 2.0  # one bond, kept by both particles
    ce0 = ts.var(lmp, "ce")
    be_max, done = 0.0, 0
    while ts.var(lmp, "bonds") > 0 and done < 200000:
        lmp.command("run 200 pre no post no")
        done += 200
        be_max = max(be_max, ts.var(lmp, "be"))
    assert ts.var(lmp, "bonds") == 0.0
    uc = 2 * gc / sc
    assert ts.var(lmp, "dz") >= l0 + uc  # broke at full opening, not earlier
    area = l0 * l0
    assert ts.var(lmp, "bd") == pytest.approx(gc * area, rel=1e-9)
    # work of the pull = released contact energy + fracture work (kinetic energy is constant)
    assert ts.var(lmp, "wk") + ce0 == pytest.approx(gc * area, rel=1e-3)
    u0 = sc * l0 / E
    assert be_max == pytest.approx(0.5 * sc * u0 * area, rel=0.02)


def _rank_memory(lmp, log):
    """LAMMPS' "Per MPI rank memory allocation" of a `run 0` [MiB], read from its log file."""
    lmp.command(f"log {log}")
    lmp.command("run 0 post no")
    lmp.command("log none")
    line = next(ln for ln in open(log) if ln.startswith("Per MPI rank memory allocation"))
    return float(line.split("=")[1].split("|")[0])


def test_bond_slots_are_in_the_state_only_when_a_type_pair_bonds(tmp_path):
    """fix coldspray/integrate carries the 12 bond slots (36 columns a row) only in a run where some
    type pair bonds: the same blocks without bond keywords have 38 state columns, not 74, and LAMMPS
    reports 38 doubles a row of atom->nmax less memory (the slots, and the plastic strain and free
    slots pair coldspray/contact shares with the ghosts when it bonds)."""
    from lammps import LMP_SIZE_COLS, LMP_STYLE_ATOM
    text = open(os.path.join(ts.EXAMPLES, "bond-pull-2d.lammps")).read()
    bonding = "bond_strain ${eb} bond_strength ${sc} bond_energy ${Gc}"
    assert bonding in text
    plain = tmp_path / "no-bond-2d.lammps"
    plain.write_text(text.replace(bonding, ""))
    bonded, unbonded = start(), ts.load_deck(str(plain))
    assert ts.var(bonded, "bonds") == 10.0 and ts.var(unbonded, "bonds") == 0.0
    assert bonded.extract_fix("integ", LMP_STYLE_ATOM, LMP_SIZE_COLS) == 74
    assert unbonded.extract_fix("integ", LMP_STYLE_ATOM, LMP_SIZE_COLS) == 38
    nmax = bonded.extract_global("nmax")
    assert nmax == unbonded.extract_global("nmax")
    saved = _rank_memory(bonded, tmp_path / "bonded.log") - _rank_memory(unbonded, tmp_path / "plain.log")
    assert saved == pytest.approx(38 * 8 * nmax / 2**20, abs=0.01)  # printed to 4 digits


def _strained_blocks(bm, eb, rows, bp=1):
    """The bond-pull deck with the plastic strain of the `rows` rows of each block next to the
    interface set to 1 in the fix's state (elastic blocks keep it), then set up again: the setup
    force call forms the bonds. Returns lammps, positions [m], strains, types."""
    from lammps import LMP_STYLE_ATOM, LMP_TYPE_ARRAY
    lmp = start(eb=eb, bm=bm, bp=bp)
    n = lmp.get_natoms()
    x = lmp.numpy.extract_atom("x")[:n, :2].copy()
    typ = lmp.numpy.extract_atom("type")[:n].copy()
    ep = np.where(np.abs(x[:, 1]) < rows * 1.0e-6, 1.0, 0.0)
    lmp.numpy.extract_fix("integ", LMP_STYLE_ATOM, LMP_TYPE_ARRAY)[:n, 7] = ep  # ST_EP
    lmp.command("run 0 post no")
    return lmp, x, ep, typ


def _wendland_average(x, ep, typ, h, passes=1):
    """Shepard average with the 2D Wendland C2 kernel of support h over each particle's body
    (equal volumes), applied `passes` times, computed here independently of the plugin."""
    r = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
    q = r / h
    w = np.where(q < 1.0, (1.0 - q) ** 4 * (1.0 + 4.0 * q), 0.0) * (typ[:, None] == typ[None, :])
    for _ in range(passes):
        ep = w @ ep / w.sum(axis=1)
    return ep


def test_kernel_strain_measure_reads_the_averaged_field():
    # uniform strain: the average is the strain itself, so both measures bond at 0.98, neither at 1.02
    for bm in ("particle", "kernel"):
        assert ts.var(_strained_blocks(bm, 0.98, rows=5)[0], "bonds") == 10.0
        assert ts.var(_strained_blocks(bm, 1.02, rows=5)[0], "bonds") == 0.0
    # strain 1 in the interface row only: its particles' own strain is 1, their kernel average
    # (support 2.01 spacings) about 0.85, bracketed from an independent computation
    lmp, x, ep, typ = _strained_blocks("kernel", 0.0, rows=1)
    iface = np.abs(x[:, 1]) < 1.0e-6
    bar = _wendland_average(x, ep, typ, 2.01e-6)[iface]
    assert 0.8 < bar.min() <= bar.max() < 0.9
    lo, hi = 0.99 * bar.min(), 1.01 * bar.max()
    assert ts.var(_strained_blocks("kernel", lo, rows=1)[0], "bonds") == 10.0
    assert ts.var(_strained_blocks("kernel", hi, rows=1)[0], "bonds") == 0.0
    assert ts.var(_strained_blocks("particle", hi, rows=1)[0], "bonds") == 10.0
    # two passes (bondpasses 2): a wider average, lower again at the interface row
    bar2 = _wendland_average(x, ep, typ, 2.01e-6, passes=2)[iface]
    assert bar2.max() < bar.min()
    lo2, hi2 = 0.99 * bar2.min(), 1.01 * bar2.max()
    assert ts.var(_strained_blocks("kernel", lo2, rows=1, bp=2)[0], "bonds") == 10.0
    assert ts.var(_strained_blocks("kernel", hi2, rows=1, bp=2)[0], "bonds") == 0.0
    assert ts.var(_strained_blocks("kernel", hi2, rows=1)[0], "bonds") == 10.0  # one pass: above it


def test_bondmeasure_keywords_are_checked():
    with pytest.raises(Exception, match="bondmeasure must be particle or kernel"):
        start(bm="mean")
    with pytest.raises(Exception, match="bondpasses must be 1-100"):
        start(bm="kernel", bp=0)


@pytest.mark.parametrize("passes", [1, 2])
def test_kernel_measure_two_ranks_match_one_rank(passes):
    """bondmeasure kernel on plugin/examples/disc-impact-2d.lammps (Ti disc at 500 m/s, plastic,
    bond_strain 0.1): the ranks split at x = 0, through the disc and its contact, so averages there
    take partners that are ghosts. Measured: 12 bonds, ETOTAL equal to all 15 printed digits;
    leaving the ghost partners out of the average moves ETOTAL by 1e-5 relative. Two passes: the
    second reads the first's averages of the ghosts, forwarded between them."""
    args = dict(v0=500, nsteps=1500, eb=0.1 if passes == 1 else 0.08, bm="kernel", bp=passes, py=1)
    one = ts.run_deck_mpi("disc-impact-2d.lammps", 1, dict(args, px=1), ["bonds", "etot"])
    two = ts.run_deck_mpi("disc-impact-2d.lammps", 2, dict(args, px=2), ["bonds", "etot"])
    assert one[0] > 0 and two[0] == one[0]
    assert two[1] == pytest.approx(one[1], rel=1e-9)
