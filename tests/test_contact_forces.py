# SPDX-License-Identifier: GPL-2.0-or-later
"""analysis.contact_forces rebuilds the normal penalty force on a body from positions alone; on
the disc-impact deck (plugin/examples/disc-impact-2d.lammps, Ti6Al4V disc at 300 m/s, 2D per
metre of thickness) it must equal the disc's total force when friction is off (coldspray/tlsph's
internal forces sum to zero over a body), and with friction on the difference, the friction part,
must lie within the Coulomb bound mu sum |F_n|. SI units (N/m in 2D)."""
import os
import sys

import numpy as np
import pytest

from coldspray.analysis.contact_forces import normal_force

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "plugin"))
import testing_support as ts  # noqa: E402

pytestmark = [pytest.mark.plugin, pytest.mark.lammps, pytest.mark.usefixtures("plugin_built")]

L0 = 2.0e-6  # the deck's spacing [m]; contact radius L0 / 2
E = 114.4e9  # the deck's contact modulus [Pa]


def disc_forces(mu, steps=(300, 300, 300)):
    """(total force on the disc [N/m], NormalForce) after each chunk of the 300 m/s impact."""
    lmp = ts.load_deck("disc-impact-2d.lammps", plastic=1, v0=300)
    lmp.command(f"pair_coeff * * coldspray/contact E {E} mu {mu}")
    out = []
    for n_steps in steps:
        lmp.command(f"run {n_steps} post no")
        n = lmp.extract_global("nlocal")
        x = np.array(lmp.numpy.extract_atom("x")[:n, :2])
        f = np.array(lmp.numpy.extract_atom("f")[:n, :2])
        mol = np.array(lmp.numpy.extract_atom("molecule")[:n])
        out.append((f[mol == 1].sum(axis=0), normal_force(x, mol, 1, L0, E)))
    lmp.close()
    return out


def test_normal_force_is_the_whole_contact_force_without_friction():
    for total, nf in disc_forces(0.0)[1:]:
        assert nf.pairs > 0
        assert nf.total[1] > 0.0  # the substrate pushes the disc up
        assert np.allclose(total, nf.total, rtol=1e-9, atol=1e-9 * abs(nf.total[1]))
        assert nf.pushing_up + nf.pushing_down == pytest.approx(nf.total[1], rel=1e-12)


def test_friction_part_within_the_coulomb_bound():
    mu = 0.3
    for total, nf in disc_forces(mu)[1:]:
        friction = total - nf.total
        assert np.linalg.norm(friction) > 1e-3 * nf.total[1]  # friction acts while the disc spreads
        assert np.linalg.norm(friction) <= mu * nf.magnitude * (1 + 1e-9)
