# SPDX-License-Identifier: GPL-2.0-or-later
"""Coulomb friction of pair coldspray/contact on the friction block (plugin/examples/
friction-block-2d.lammps: an elastic block pressed onto a held substrate by N per metre of
thickness): the tangential spring law (`tangential spring`, a stick spring per touching pair with
its history in fix NEIGH_HISTORY, Coulomb slip at mu F_n) against the older slip-rate cap
(`tangential rate`, |F_t| <= m_eff |v_t| / (2 dt)). SI units; 2D, per metre of thickness."""
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "plugin"))
import testing_support as ts  # noqa: E402

pytestmark = [pytest.mark.plugin, pytest.mark.lammps, pytest.mark.usefixtures("plugin_built")]

L0 = 1.0e-5  # substrate spacing of the deck [m]
KTR = 0.8  # the deck's ktratio (tangential / normal contact stiffness)
MU = 0.3  # the deck's friction coefficient


def settled_block(tang="spring", safety=0.1, load=0.0, **deck):
    """The block settled (damped) under its normal load and a tangential body force of `load` x
    mu N in total, then left undamped at rest. Every run after a fix is added or removed does a
    set-up (pre yes): a `pre no` run would not see the change."""
    lmp = ts.load_deck("friction-block-2d.lammps", v0=0, tang=tang, safety=safety, mu=MU, **deck)
    if load:
        lmp.command(f"variable fxp equal {load}*${{mu}}*${{N}}/${{nblk}}")
        lmp.command("fix push block addforce v_fxp 0.0 0.0")
    lmp.command("fix damp block viscous 50.0")
    lmp.command("run 1500 post no")
    lmp.command("unfix damp")
    lmp.command("velocity block set 0.0 0.0 NULL sum no units box")
    lmp.command("compute xb block reduce ave x")
    lmp.command("variable xb equal c_xb")
    lmp.command("run 0 post no")
    return lmp


def bottom_row(lmp):
    """Local indices of the block's lowest row (the particles the contact springs tie to the held
    substrate) and the largest normal overlap of a block-substrate pair [m]."""
    n = lmp.extract_global("nlocal")
    x = np.array(lmp.numpy.extract_atom("x")[:n, :2])
    mol = np.array(lmp.numpy.extract_atom("molecule")[:n])
    rc = np.array(lmp.numpy.extract_atom("contact_radius")[:n])
    blk, sub = np.where(mol == 1)[0], np.where(mol == 2)[0]
    ymin = x[blk, 1].min()
    row = blk[x[blk, 1] < ymin + 0.1 * L0]
    d = np.linalg.norm(x[blk][:, None, :] - x[sub][None, :, :], axis=2)
    delta = (rc[blk][:, None] + rc[sub][None, :]) - d
    return row, float(delta.max())


def row_x(lmp, row):
    n = lmp.extract_global("nlocal")
    return np.array(lmp.numpy.extract_atom("x")[:n, 0])[row]


def test_sliding_block_decelerates_at_mu_n_over_m():
    """Coulomb: a block sliding at 50 m/s under N decelerates at mu N / M (within the 3 % that the
    particle-scale roughness of the deck adds, as for the rate law)."""
    lmp = settled_block()
    lmp.command("velocity block set 50.0 NULL NULL sum no units box")
    lmp.command("run 0 post no")
    r = ts.run_chunks(lmp, 4800, 20, ["t", "vx"])
    t = np.array(r["t"]) - r["t"][0]
    vx = np.array(r["vx"])
    sel = t < 5.0e-7
    a = -np.polyfit(t[sel], vx[sel], 1)[0]
    assert vx[sel][-1] > 5.0
    assert abs(a / ts.var(lmp, "afric") - 1.0) < 0.03


def stick_slip(tang, load, nsteps=3000):
    lmp = settled_block(tang, load=load)
    row, dmax = bottom_row(lmp)
    x0 = row_x(lmp, row)
    r = ts.run_chunks(lmp, nsteps, 50, ["t", "vx", "xb", "fd"])
    return lmp, r, np.abs(row_x(lmp, row) - x0).max(), dmax


def test_tangential_load_below_mu_n_sticks_above_it_slides():
    """Below mu N (0.5 mu N, applied while the block settles damped, then left undamped) the
    contact springs hold: the block's bottom row moves no more than the elastic stretch a contact
    spring can take, mu F_n / k_t = mu delta / ktratio (delta the largest overlap), and no more
    work is dissipated. Above mu N (1.5 mu N) the block slides and accelerates at (F - mu N) / M.
    The rate law creeps under the load below mu N (it needs a sliding velocity to make any
    friction force): the stick checks fail for it."""
    lmp, r, moved, dmax = stick_slip("spring", 0.5)
    bound = MU * dmax / KTR
    assert 0.0 < moved < bound
    fd = np.array(r["fd"])[len(r["fd"]) // 3:]  # after the partial slip of the first undamped steps
    assert fd[-1] - fd[0] < 0.01 * fd[0]  # no slip work while it holds

    _, rr, moved_rate, _ = stick_slip("rate", 0.5)
    fdr = np.array(rr["fd"])[len(rr["fd"]) // 3:]
    assert moved_rate > 5.0 * bound  # the rate law's creep, beyond any elastic stretch
    assert fdr[-1] - fdr[0] > 0.5 * fdr[0]

    lmp, r, _, _ = stick_slip("spring", 1.5, nsteps=2000)
    t = np.array(r["t"]) - r["t"][0]
    vx = np.array(r["vx"])
    late = t > 0.3 * t[-1]
    a = np.polyfit(t[late], vx[late], 1)[0]
    assert abs(a / (0.5 * ts.var(lmp, "afric")) - 1.0) < 0.05


TRAMP = 2.4e-7  # s: the load ramp of the step check, about 3000 steps at safety 0.1
GAMMA = 5.0  # kg/(m s) per particle: a light viscous damping of the block in the step check


def ramp_history(tang, safety):
    """A tangential load growing from 0 to 1.5 mu N over TRAMP: stick, then slip. Returns the
    block's mean x displacement [m] against the elapsed time [s] (the step set by `safety`)."""
    lmp = settled_block(tang, safety=safety)
    t0 = ts.var(lmp, "t")
    lmp.command(f"variable fxp equal 1.5*${{mu}}*${{N}}/${{nblk}}*(f_integ-{t0})/{TRAMP}")
    lmp.command("fix push block addforce v_fxp 0.0 0.0")
    if GAMMA:
        lmp.command(f"fix damp block viscous {GAMMA}")
    lmp.command("run 0 post no")
    x0 = ts.var(lmp, "xb")
    times, xs = [0.0], [0.0]
    while times[-1] < TRAMP:
        lmp.command("run 25 pre no post no")
        times.append(ts.var(lmp, "t") - t0)
        xs.append(ts.var(lmp, "xb") - x0)
    return np.array(times), np.array(xs)


def step_mismatch(tang):
    """Largest difference of the ramp's displacement history at safety 0.1 and 0.05, over its
    final value, and the history at 0.05 on a grid of times."""
    t1, x1 = ramp_history(tang, 0.1)
    t2, x2 = ramp_history(tang, 0.05)
    grid = np.linspace(0.1 * TRAMP, 0.98 * TRAMP, 45)
    a, b = np.interp(grid, t1, x1), np.interp(grid, t2, x2)
    return np.abs(a - b).max() / abs(b[-1]), b


def test_slip_history_does_not_depend_on_the_step():
    """The same stick-slip history (load ramp to 1.5 mu N) at the time step and at half of it: the
    spring law's displacement agrees within 1.5 % of its final value at every time (measured 0.56 %,
    the rate law 38 %; a light viscous damping of the block keeps its elastic ringing out); the rate law's
    does not (its stick limit removes half the sliding velocity per step, so a sticking interface
    creeps by an amount proportional to dt): this check fails for it."""
    m_spring, xs = step_mismatch("spring")
    assert xs[-1] > 5 * abs(xs[len(xs) // 3])  # it held, then slid
    assert m_spring < 0.015
    m_rate, _ = step_mismatch("rate")
    assert m_rate > 0.05 and m_rate > 3 * m_spring


def etotal(lmp):
    """ETOTAL of compute coldspray/energy plus the potential of the constant applied forces
    (fix addforce's scalar, -x.f summed): what their work took [J/m]."""
    return (lmp.extract_compute("en", 0, 1)[9] + lmp.extract_fix("press", 0, 0)
            + lmp.extract_fix("push", 0, 0))


def test_energy_balance_closes_with_the_spring():
    """Sliding at 10 m/s under 0.5 mu N sideways (net deceleration mu N / 2M) until it sticks:
    ETOTAL (the stored spring energy in ALLCE, only the slip dissipation in ALLFD) plus the loads'
    potential stays within 0.2 % of the block's initial kinetic energy, and ALLFD takes the kinetic
    energy and the load's work, mu N x the distance slid."""
    v0 = 10.0
    lmp = settled_block(load=0.5)
    lmp.command(f"velocity block set {v0} NULL NULL sum no units box")
    lmp.command("run 0 post no")
    e0, fd0, x0 = etotal(lmp), lmp.extract_compute("en", 0, 1)[5], ts.var(lmp, "xb")
    ke0 = 0.5 * ts.var(lmp, "M") * v0 ** 2
    worst = 0.0
    for _ in range(45):
        lmp.command("run 100 pre no post no")
        worst = max(worst, abs(etotal(lmp) - e0) / ke0)
    fd = lmp.extract_compute("en", 0, 1)[5] - fd0
    slid = ts.var(lmp, "xb") - x0
    assert abs(ts.var(lmp, "vx")) < 0.05 * v0  # stuck under the load
    assert abs(fd / (MU * ts.var(lmp, "N") * slid) - 1.0) < 0.05
    assert worst < 2e-3


def test_run_split_equals_one_run_with_history():
    """`run 20` + `run 280` equals `run 300` under a tangential load below mu N: the contact springs
    carry the load through the run boundary (fix NEIGH_HISTORY keeps each pair's displacement). A
    new pair_style (which starts with no history) at the same point differs by far more."""
    def final(split, fresh=False):
        lmp = settled_block(load=0.5)
        lmp.command("run 200 pre no post no")
        for k, n in enumerate(split):
            if fresh and k == 1:
                lmp.command("pair_style hybrid/overlay coldspray/tlsph coldspray/contact tangential spring")
                lmp.command("pair_coeff 1 1 coldspray/tlsph rho0 4500 E 114.4e9 nu 0.3 cp 612.0")
                lmp.command("pair_coeff 2 2 coldspray/tlsph rho0 4500 E 114.4e9 nu 0.3 cp 612.0")
                lmp.command(f"pair_coeff * * coldspray/contact E 114.4e9 mu {MU}")
            lmp.command(f"run {n}")
        n = lmp.extract_global("nlocal")
        order = np.argsort(np.array(lmp.numpy.extract_atom("id")[:n]))
        return np.array(lmp.numpy.extract_atom("x")[:n, 0])[order]

    one, split, fresh = final([300]), final([20, 280]), final([20, 280], fresh=True)
    assert np.abs(split - one).max() < 1e-3 * np.abs(fresh - one).max()


def test_spring_two_ranks_match_one_rank():
    """2 MPI ranks split at x = 0 through the block (a pair across the split is computed on both
    ranks, each with its own history) while the block slides across it and its pairs migrate:
    the same ALLFD, ALLCE, velocity and ETOTAL as one rank."""
    prints = ["fd", "ce", "vx", "etot"]
    extra = dict(v0=20.0, nsteps=3000)
    one = ts.run_deck_mpi("friction-block-2d.lammps", 1, extra, prints)
    two = ts.run_deck_mpi("friction-block-2d.lammps", 2, dict(extra, px=2), prints)
    assert one[0] > 0.0
    for a, b in zip(one, two):
        assert abs(a - b) <= 1e-6 * abs(a) + 1e-30


# ---- shear limit (`shearlimit flow`): |F_t| <= min(mu F_n, tau_max A_c) per pair ----
ASUB = 2.0e7  # Pa: flow stress of the Johnson-Cook perfectly plastic (B = C = 0) held substrate
E_CONTACT = 114.4e9  # Pa: the deck's contact modulus (kfac 1)


def pair_forces(lmp, tau):
    """Friction limit of every touching block-substrate pair from the positions, as the contact law
    states it: mu F_n = mu E A_c delta / l0 and tau A_c (tau = tau_max [Pa]), A_c = l0 (2D, per
    metre). Returns their sums over the pairs [N/m]: sum of mu F_n, sum of min(mu F_n, tau A_c)."""
    n = lmp.extract_global("nlocal")
    x = np.array(lmp.numpy.extract_atom("x")[:n, :2])
    mol = np.array(lmp.numpy.extract_atom("molecule")[:n])
    rc = np.array(lmp.numpy.extract_atom("contact_radius")[:n])
    blk, sub = np.where(mol == 1)[0], np.where(mol == 2)[0]
    l0 = rc[blk][:, None] + rc[sub][None, :]
    delta = l0 - np.linalg.norm(x[blk][:, None, :] - x[sub][None, :, :], axis=2)
    on = delta > 0.0
    mufn = MU * E_CONTACT * delta[on]  # E A_c / l0 with A_c = l0
    return float(mufn.sum()), float(np.minimum(mufn, tau * l0[on]).sum())


def sliding_deceleration(shear, pn, asub=ASUB, tang="spring"):
    """The settled block sliding at 50 m/s under the nominal pressure pn [Pa] for 1.5e-7 s, fitted
    while it slides faster than 5 m/s: its deceleration [m/s^2], the friction power ALLFD' over
    the sliding speed [N/m], the mean friction limits of pair_forces [N/m], the block's mass
    [kg/m], the largest drift of ETOTAL + the loads' potential over the initial kinetic energy,
    and the velocity history [m/s]."""
    lmp = settled_block(tang, shear=shear, pn=pn, asub=asub)
    lmp.command("velocity block set 50.0 NULL NULL sum no units box")
    lmp.command("run 0 post no")
    ke0 = 0.5 * ts.var(lmp, "M") * 50.0 ** 2
    e0, t0, tau = ts.var(lmp, "etot"), ts.var(lmp, "t"), asub / np.sqrt(3.0)  # von Mises shear yield
    t, vx, fd, lims, drift = [0.0], [ts.var(lmp, "vx")], [ts.var(lmp, "fd")], [pair_forces(lmp, tau)], 0.0
    while t[-1] < 1.5e-7:
        lmp.command("run 20 pre no post no")
        t.append(ts.var(lmp, "t") - t0)
        vx.append(ts.var(lmp, "vx"))
        fd.append(ts.var(lmp, "fd"))
        lims.append(pair_forces(lmp, tau))
        drift = max(drift, abs(ts.var(lmp, "etot") - e0) / ke0)
    t, vx, fd = np.array(t), np.array(vx), np.array(fd)
    sel = vx > 5.0
    a = -np.polyfit(t[sel], vx[sel], 1)[0]
    power = np.polyfit(t[sel], fd[sel], 1)[0] / np.mean(vx[sel])
    return a, power, np.mean(np.array(lims)[sel], axis=0), ts.var(lmp, "M"), drift, vx


def test_shear_limit_caps_friction_at_tau_max_area_above_it_and_is_inert_below():
    """Under 500 MPa (mu p = 150 MPa, 13 x tau_max = 11.5 MPa of the substrate) the sliding block
    decelerates at sum min(mu F_n, tau_max A_c) / M over its touching pairs (within 3 %), and the
    friction power over the sliding speed is that sum (within 3 %); nearly all pairs sit at the cap,
    so the block slows at less than a fifth of the mu N / M of Coulomb alone. Under
    the 50 MPa of the Coulomb checks with a substrate 10 x stronger (tau_max A_c above every pair's
    mu F_n) the limit changes no bit: Coulomb, as before. ETOTAL + the loads' potential stays within 0.5 % of the
    initial kinetic energy: the capped friction work is booked as slip in ALLFD. The rate law is
    capped the same way. (At 2 GPa the
    block's bottom row ploughs: the normal forces push it on by 6 % of the friction force.)"""
    a, power, (mufn, capped), mass, drift, vx = sliding_deceleration("flow", 5.0e8)
    assert vx[-1] > 5.0  # still sliding at the end
    assert abs(a * mass / capped - 1.0) < 0.03
    assert abs(power / capped - 1.0) < 0.03
    assert capped < 0.25 * mufn  # the cap, not Coulomb, holds the pairs: a fifth of mu N / M
    assert drift < 5e-3
    a_r, power_r, (_, capped_r), _, drift_r, _ = sliding_deceleration("flow", 5.0e8, tang="rate")
    assert abs(a_r * mass / capped_r - 1.0) < 0.03 and abs(power_r / capped_r - 1.0) < 0.03
    assert drift_r < 5e-3

    _, _, (mufn_b, capped_b), _, _, v_flow = sliding_deceleration("flow", 5.0e7, asub=10 * ASUB)
    *_, v_none = sliding_deceleration("none", 5.0e7, asub=10 * ASUB)
    assert capped_b == mufn_b  # no pair reaches the cap
    assert np.array_equal(v_flow, v_none)  # Coulomb, at mu N / M (test_sliding_block_decelerates_at_mu_n_over_m)
