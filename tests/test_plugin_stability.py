# SPDX-License-Identifier: GPL-2.0-or-later
"""The time step of pair coldspray/tlsph resolves an edge particle with few partners (the
strain-operator bound, plugin/README.md "CFL"): plugin/examples/edge-particle-2d.lammps, an
elastic 6 x 6 block with two extra particles beyond a corner: the inner one with 4 partners and an
ill-conditioned shape matrix, the outer one detached (2 partners, |det A| < 0.02: no stress), as
in seed-2d at 1000 m/s, where such a pair blew up at safety 0.4 (docs/numerics.md). Without the
bound the deck blew up at safety 1 (ETOTAL x 10^13 in 1000 steps)."""
import math
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "plugin"))
import testing_support as ts  # noqa: E402

pytestmark = [pytest.mark.plugin, pytest.mark.lammps, pytest.mark.usefixtures("plugin_built")]

L0 = 1.0e-6                     # particle spacing of the deck [m]
E, NU, RHO = 114.4e9, 0.3, 4500.0   # Pa, 1, kg/m^3
BV1 = 0.06                      # linear bulk viscosity (the engine's default)
EXTRA = [(5.904, 5.471), (6.065, 5.919)]    # the extra particles [l0]


def run(spur, sf, nsteps=1000):
    """(ETOTAL [J/m] after each 100 steps, from the start; the step [s] of each chunk)."""
    lmp = ts.load_deck("edge-particle-2d.lammps", spur=spur, sf=sf)
    r = ts.run_chunks(lmp, nsteps, 100, ["etot", "step_dt"])
    return np.array(r["etot"]), np.array(r["step_dt"][1:])


def opwave(points, i, h=2.01):
    """|s_i| + max_j V_j |B_i^T g_ij| [1/l0] of particle i (unit spacing and volumes): the change
    of its F per unit displacement of itself or of one partner, Wendland C2 kernel of support h;
    0 for a detached particle (fewer than 12 partners and |det A| < 0.02: no stress)."""
    A, gs, gl = np.zeros((2, 2)), np.zeros(2), []
    for j, p in enumerate(points):
        X = p - points[i]
        R = np.linalg.norm(X)
        if j == i or R >= h:
            continue
        q = R / h
        g = -20.0 * 7.0 / (math.pi * h * h) * q * (1.0 - q) ** 3 / h * X / R
        A += np.outer(X, g)
        gs += g
        gl.append(g)
    if len(gl) < 12 and abs(np.linalg.det(A)) < 0.02:
        return 0.0
    B = np.linalg.inv(A)
    return np.linalg.norm(B.T @ gs) + max(np.linalg.norm(B.T @ g) for g in gl)


def test_edge_particle_stays_bounded_at_safety_1():
    # the two extra particles start at 1.1 m/s; elastic, so ETOTAL stays put up to the
    # integration error (the block alone drifts 1.9 % at this safety)
    etot, _ = run(spur=1, sf=1.0)
    assert np.all(np.isfinite(etot))
    assert np.max(np.abs(etot / etot[0] - 1.0)) < 0.02


def test_step_is_the_bound_of_the_edge_particle():
    # the step at safety 1 is 2 / (c opwave) (sqrt(1 + xi^2) - xi) of the inner particle, xi =
    # l0 opwave / 2 x bv1 (it barely moves, so tr D ~ 0 and J ~ 1), c the dilatational speed
    pts = np.array([(x, y) for x in range(6) for y in range(6)] + EXTRA, float)
    k = max(opwave(pts, i) for i in range(len(pts))) / L0
    assert k * L0 > 7.0        # 20 x a particle inside the block (0.35 / l0)
    K, G = E / (3.0 * (1.0 - 2.0 * NU)), E / (2.0 * (1.0 + NU))
    c = math.sqrt((K + 4.0 * G / 3.0) / RHO)
    xi = 0.5 * L0 * k * BV1
    expect = 2.0 / (c * k) * (math.sqrt(1.0 + xi * xi) - xi)
    _, dt = run(spur=1, sf=1.0, nsteps=200)
    assert dt[0] == pytest.approx(expect, rel=1e-3)
    # at safety 0.2 the CFL step is below the bound, which then leaves the step alone
    _, dt_low = run(spur=1, sf=0.2, nsteps=200)
    assert dt_low[0] < expect and 5.0 * dt_low[0] > 2.5 * dt[0]


def test_bound_leaves_a_populated_body_alone():
    # the block alone (corner particles at opwave 2.1 / l0): the step is safety x CFL
    _, dt1 = run(spur=0, sf=1.0, nsteps=200)
    _, dt05 = run(spur=0, sf=0.5, nsteps=200)
    assert dt1[0] == pytest.approx(2.0 * dt05[0], rel=1e-6)


def twin_pair_energies(nsteps=40, gap=1.0e-3, speed=0.5):
    """hourglass-lattice-2d.lammps, 8 x 8, every pair plastic (the dissipative hourglass control),
    with one more particle `gap` spacings from the centre particle, the two moving apart along x
    at +-speed [m/s], everything else at rest. {ke, ae, etot} [J/m] after each step."""
    lmp = ts.load_deck("hourglass-lattice-2d.lammps", nx=8, twin=gap)
    lmp.command("compute en all coldspray/energy")
    for name, k in (("ke", 1), ("ae", 5), ("etot", 10)):
        lmp.command(f"variable {name} equal c_en[{k}]")
    n = lmp.extract_global("nlocal")
    x = np.array(lmp.numpy.extract_atom("x")[:n, :2])
    centre = 4.5 * L0
    near = np.flatnonzero(np.hypot(x[:, 0] - centre, x[:, 1] - centre) < 0.01 * L0)
    assert len(near) == 2
    v = lmp.numpy.extract_atom("v")
    st = lmp.extract_fix("integ", 1, 2)
    for i in range(n):
        st[i][ts.HG_LATTICE_EP_COLUMN] = 0.01
    # v only: vest stays 0, so the set-up force call (whose work no kick books) has no hourglass
    # force, and the control acts from the first step on, booked
    for i in near:
        v[i, 0] = speed if x[i, 0] > centre + 0.25 * gap * L0 else -speed
    lmp.command("run 0 post no")
    r = ts.run_chunks(lmp, nsteps, 1, ["ke", "ae", "etot"])
    lmp.close()
    return {k: np.array(val) for k, val in r.items()}


def test_near_coincident_plastic_pair_is_damped_not_driven():
    # Two particles 1e-3 spacings apart in the reference (as two detached substrate particles that
    # had passed through each other and were made partners at a reference update, cu-cu-3d at 16
    # per diameter): their damper c ~ W(0) / R is ~ 5000 x a neighbour's. Unbounded, its explicit
    # kicks reversed and grew their relative velocity each step (the substrate's ALLKE x 3e4,
    # ALLAE < 0). Bounded (dt sum_j c_ij / m_i <= 1/2) the control only takes energy out: ALLAE
    # rises, ALLKE does not, and ETOTAL closes.
    e = twin_pair_energies()
    assert np.all(np.isfinite(e["etot"]))
    assert e["ke"].max() <= e["ke"][0] * (1.0 + 1e-9)
    assert np.all(np.diff(e["ae"]) >= -1e-12 * e["ke"][0])
    assert e["ae"][-1] > 0.5 * e["ke"][0]     # most of the pair's energy went into ALLAE
    assert np.max(np.abs(e["etot"] - e["etot"][0])) < 1e-6 * e["ke"][0]
