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
