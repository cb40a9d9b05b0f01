# SPDX-License-Identifier: GPL-2.0-or-later
"""What the hourglass control sees in a prescribed velocity (or displacement) field (pair
coldspray/tlsph, hgplastic dissipative, real LAMMPS): hourglass-lattice-2d.lammps, a 2D square
lattice, forces of one set-up force call (the hourglass force alone). All pairs plastic (the
dissipative control) unless a test says otherwise (the elastic-pair spring).

The pair's rate error is the mean of the errors seen from its two particles,
1/2 ((L_i x_ij - v_ij) + (L_j x_ij - v_ij)) . x_ij: the two-point trapezoidal (midpoint)
prediction of v_ij, exact for a velocity field of second order wherever the kernel gradient L is
(the corrected gradient is exact for linear fields everywhere, for quadratic ones only where the
neighbourhood is complete). Units SI: m, m/s, N per m of thickness."""
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "plugin"))
import testing_support as ts  # noqa: E402

pytestmark = [pytest.mark.plugin, pytest.mark.lammps, pytest.mark.usefixtures("plugin_built")]

L0 = 1.0e-6   # m, lattice spacing of the deck
NX = 16       # particles per side
U = 10.0      # m/s, velocity scale of the fields


def hourglass_force(field, frame, bx="sm"):
    """Positions [m], velocities [m/s] and hourglass force [N/m] per particle (all pairs plastic)."""
    x, v, f, _ = ts.hourglass_lattice_force(field, frame, bx=bx, nx=NX, l0=L0)
    return x, v, f


def rows_in(x, periodic_x=False):
    """Distance of each particle from the nearest free edge, in spacings (0.5: the edge row)."""
    side = NX * L0
    d = np.minimum(x[:, 1], side - x[:, 1])
    if not periodic_x:
        d = np.minimum(d, np.minimum(x[:, 0], side - x[:, 0]))
    return d / L0


def scaled(x):
    return x[:, 0] / (NX * L0), x[:, 1] / (NX * L0)


def quadratic(x):
    s, t = scaled(x)
    return np.stack([U * (t**2 + s * t + 0.2 * s), U * (s**2 - 0.5 * t**2 - 0.3 * t)], axis=1)


def affine(x):
    s, t = scaled(x)
    return np.stack([U * (t + 0.3 * s), -0.5 * U * s], axis=1)


def cubic(x):
    # curvature on the scale of a few spacings, about the lattice centre
    s, t = ((x[:, 0] - 0.5 * NX * L0) / (4 * L0), (x[:, 1] - 0.5 * NX * L0) / (4 * L0))
    return np.stack([U * t**3, U * s**2 * t], axis=1)


def odd_even(x):
    k = np.rint(x[:, 0] / L0 - 0.5) + np.rint(x[:, 1] / L0 - 0.5)
    return np.stack([U * (1 - 2 * (k % 2)), np.zeros(len(k))], axis=1)


@pytest.mark.parametrize("frame", ["reference", "current"])
def test_hourglass_control_tells_a_quadratic_field_from_an_odd_even_mode(frame):
    """Odd-even mode (the zero-energy pattern the kernel gradient hardly sees): a force on every
    particle, opposing its velocity. Affine field: no force anywhere. Quadratic field: no force
    (round-off) on the particles whose partners all have a complete kernel neighbourhood (three
    rows in from the free edges); at the edges the corrected gradient is first order only and the
    control does act. Cubic field: a force inside too (the midpoint rule's error is third order),
    so the zero of the quadratic field is its exactness, not a blind control."""
    x, v, f_hg = hourglass_force(odd_even, frame)
    scale = np.abs(f_hg).max()
    assert scale > 0.0
    assert np.all(np.linalg.norm(f_hg, axis=1) > 0.2 * scale)
    assert np.all(np.sum(f_hg * v, axis=1) < 0.0)

    inner = rows_in(x) > 3.0
    assert inner.sum() >= 64
    _, _, f_aff = hourglass_force(affine, frame)
    assert np.abs(f_aff).max() < 1e-12 * scale
    _, _, f_quad = hourglass_force(quadratic, frame)
    assert np.abs(f_quad[inner]).max() < 1e-12 * scale
    assert np.abs(f_quad[~inner]).max() > 1e-5 * scale
    _, _, f_cub = hourglass_force(cubic, frame)
    assert np.abs(f_cub[inner]).max() > 1e-5 * scale


@pytest.mark.parametrize("frame", ["reference", "current"])
def test_hourglass_rate_of_periodic_ghosts_is_of_the_same_step(frame):
    """Periodic in x: the particles at the seam take the partners' velocity gradient (L with
    hgframe current, Fdot with reference) from ghosts through the forward communication. A field
    quadratic in y gives them no force (round-off), as it does inside: the ghosts' gradient is the
    one of this force call. (A stale or zero ghost gradient leaves a force of the size of the edge
    rows' in test_hourglass_control_tells_a_quadratic_field_from_an_odd_even_mode.)"""
    def curved_in_y(x):
        t = x[:, 1] / (NX * L0)
        return np.stack([U * t**2, -0.5 * U * t**2], axis=1)

    x, _, f_oe = hourglass_force(odd_even, frame, bx="p")
    scale = np.abs(f_oe).max()
    x, _, f = hourglass_force(curved_in_y, frame, bx="p")
    inner = rows_in(x, periodic_x=True) > 3.0
    seam = inner & ((x[:, 0] < 2.5 * L0) | (x[:, 0] > (NX - 2.5) * L0))
    assert seam.sum() >= 4 * (NX - 6)
    assert np.abs(f[inner]).max() < 1e-12 * scale
    assert np.abs(f[~inner]).max() > 1e-5 * scale  # the free edges in y still see it


def test_elastic_pair_spring_takes_the_midpoint_of_the_pair_too():
    """Pairs without plastic strain get the spring on 1/2 (F_i + F_j) X_ij - x_ij, the same
    two-point prediction for the displacement: a quadratic displacement field (largest 1e-3
    spacings) gives no spring force inside (round-off), an odd-even displacement of that size a
    restoring force on every particle."""
    a = 1e-3 * L0

    def still(x):
        return np.zeros_like(x)

    def quad_u(x):
        s, t = scaled(x)
        return a * np.stack([t**2 + s * t, s**2 - 0.5 * t**2], axis=1)

    def odd_even_u(x):
        return a / U * odd_even(x)

    x, _, f_oe, _ = ts.hourglass_lattice_force(still, nx=NX, l0=L0, displacement=odd_even_u, hg=10.0,
                                               plastic_strain=0.0)
    scale = np.abs(f_oe).max()
    assert scale > 0.0
    assert np.all(np.sum(f_oe * odd_even_u(x), axis=1) < 0.0)
    _, _, f_q, _ = ts.hourglass_lattice_force(still, nx=NX, l0=L0, displacement=quad_u, hg=10.0,
                                              plastic_strain=0.0)
    inner = rows_in(x) > 3.0
    assert np.abs(f_q[inner]).max() < 1e-9 * scale
    assert np.abs(f_q[~inner]).max() > 1e-5 * scale


def lattice_force(**kw):
    """Hourglass force [N/m] of the odd-even mode, all pairs plastic, in the order of the lattice."""
    _, v, f, _ = ts.hourglass_lattice_force(odd_even, "reference", nx=NX, l0=L0, **kw)
    return v, f


@pytest.mark.parametrize("mode, factor", [("product", 0.25), ("max", 0.5), ("failed", 1.0)])
def test_hourglass_damage_factor_of_a_pair(mode, factor):
    """hgdamage: D = 0.5 in every particle scales each pair's hourglass force by
    (1 - D_i)(1 - D_j) = 0.25 (product, the default), 1 - max(D_i, D_j) = 0.5 (max) or not at all
    until an end fails (failed, as the stress, which the plugin keeps whole up to D = 1)."""
    _, f0 = lattice_force(hgdm=mode)
    _, fd = lattice_force(hgdm=mode, state={"damage": 0.5})
    assert np.abs(f0).max() > 0.0
    np.testing.assert_allclose(fd, factor * f0, rtol=1e-12, atol=1e-12 * np.abs(f0).max())


@pytest.mark.parametrize("mode", ["product", "max", "failed"])
def test_failed_pairs_get_no_hourglass_force(mode):
    """Left half of the lattice failed (D = 1): a pair with a failed end gets no hourglass force
    in every hgdamage mode, so the particles whose partners (support 2.01 spacings) all lie in the
    failed half get none at all, and those whose partners all lie in the intact half get the force
    of the undamaged lattice."""
    half = 0.5 * NX * L0
    x, _, f0, _ = ts.hourglass_lattice_force(odd_even, "reference", nx=NX, l0=L0, hgdm=mode)
    _, _, fd, _ = ts.hourglass_lattice_force(odd_even, "reference", nx=NX, l0=L0, hgdm=mode,
                                             state={"damage": lambda X: (X[:, 0] < half).astype(float)})
    deep_failed = x[:, 0] < half - 2.1 * L0
    deep_intact = x[:, 0] > half + 2.1 * L0
    scale = np.abs(f0).max()
    assert deep_failed.sum() > 0 and deep_intact.sum() > 0
    assert np.linalg.norm(f0[deep_failed], axis=1).min() > 0.2 * scale  # it acts there without damage
    assert np.abs(fd[deep_failed]).max() == 0.0
    np.testing.assert_allclose(fd[deep_intact], f0[deep_intact], rtol=1e-12, atol=1e-12 * scale)


# Ti6Al4V JC strength (lammps_inputs/materials.toml, seed Table 1), SI
JC = dict(A=862e6, B=331e6, n=0.34, C=0.014, epdot0=1.0, m=0.8, Ttrans=298.0, Tmelt=1878.0)
E, NU = 114.4e9, 0.3  # the deck's elastic constants [Pa], [-]


@pytest.mark.parametrize("ep, epdot, T, bx", [(0.05, 1e6, 298.0, "sm"), (0.5, 1e7, 900.0, "sm"),
                                           (0.5, 1e7, 900.0, "p")])
def test_tangent_hourglass_stiffness_scales_yielding_pairs(ep, epdot, T, bx):
    """hgstiffness tangent: in a particle that yields (plastic strain rate > 0) the dissipative
    coefficient is scaled by sqrt(G_ep / G), G_ep = G H / (3G + H), H the JC hardening slope
    B n ep^(n-1) (1 + C ln(epdot/epdot0)) (1 - T*^m); a particle that does not yield (rate 0,
    elastic unloading) keeps the elastic damping. Periodic in x (bx p): the pairs across the seam
    read the factor of their ghosts (forward communication of the same force call)."""
    jc = '"' + " ".join(f"{k} {v!r}" for k, v in JC.items()) + '"'
    state = {"epdot": epdot, "temperature": T}
    _, f_el = lattice_force(plastic_strain=ep, state=state, jc=jc, bx=bx)
    _, f_tan = lattice_force(plastic_strain=ep, state=state, jc=jc, hgst="tangent", bx=bx)
    _, f_rest = lattice_force(plastic_strain=ep, state={"epdot": 0.0, "temperature": T}, jc=jc,
                              hgst="tangent", bx=bx)
    G = E / (2.0 * (1.0 + NU))
    Ts = (T - JC["Ttrans"]) / (JC["Tmelt"] - JC["Ttrans"])
    H = (JC["B"] * JC["n"] * ep ** (JC["n"] - 1.0) * (1.0 + JC["C"] * np.log(epdot / JC["epdot0"]))
         * (1.0 - Ts ** JC["m"] if Ts > 0 else 1.0))
    ratio = np.sqrt(H / (3.0 * G + H))
    assert 0.01 < ratio < 0.2
    np.testing.assert_allclose(f_tan, ratio * f_el, rtol=1e-10, atol=1e-12 * np.abs(f_el).max())
    np.testing.assert_allclose(f_rest, f_el, rtol=1e-12, atol=1e-12 * np.abs(f_el).max())
