# SPDX-License-Identifier: GPL-2.0-or-later
"""The window rule on synthetic R(v) curves, and the Schmidt et al. (2006) estimate."""
import math

import numpy as np
import pytest

from coldspray.analysis.critical import find_window, schmidt_critical_velocity
from coldspray.workflow.materials import load_library

V = np.array([300, 500, 700, 900, 1000, 1100], dtype=float)


def test_clear_minimum_gives_a_closed_window():
    r = np.array([0.30, 0.10, 0.08, 0.10, 0.25, 0.40])
    w = find_window(V, r)
    assert w.v_min == 700 and w.threshold == pytest.approx(0.12)
    # crossings by linear interpolation: 300-500 at 0.12 -> 490; 900-1000 at 0.12 -> 913.3
    assert w.lower == pytest.approx(300 + (0.12 - 0.30) * 200 / (0.10 - 0.30))
    assert w.upper == pytest.approx(900 + (0.12 - 0.10) * 100 / (0.25 - 0.10))
    assert not (w.open_low or w.open_high or w.flat)


def test_flat_curve_claims_no_window():
    w = find_window(V, np.full(6, 0.1) + np.array([0, 0.01, -0.01, 0.005, 0, 0.01]))
    assert w.flat and "no window" in w.describe()


def test_noisy_curve_keeps_the_contiguous_region_and_reports_the_other_dip():
    r = np.array([0.11, 0.30, 0.09, 0.10, 0.30, 0.35])
    w = find_window(V, r)
    assert w.v_min == 700 and 500 < w.lower < 700 and 900 < w.upper < 1000
    assert any("300 m/s" in n for n in w.notes)


def test_monotonic_curve_has_an_open_edge():
    r = np.array([0.5, 0.3, 0.2, 0.12, 0.10, 0.09])
    w = find_window(V, r)
    assert w.v_min == 1100 and w.open_high and not w.open_low
    assert w.upper == 1100 and "at least 1100 m/s" in w.describe()


def test_too_few_points():
    with pytest.raises(ValueError, match="at least 3"):
        find_window([300, 500], [0.1, 0.2])


def test_schmidt_formula_by_hand():
    al = load_library()["Al"]
    est = schmidt_critical_velocity(al)
    by_hand = math.sqrt(1.2 * 4 * 90e6 * 1.0 / 2700.0 + 0.3 * 898.2 * (916.0 - 293.0))
    assert est.v_crit == pytest.approx(by_hand, rel=1e-12)
    assert 500 < est.v_crit < 700  # the order of the critical velocities measured for Al powders
    assert "ASM" in est.tensile_source


def test_onset_strain_takes_the_weaker_side_of_the_best_cross_body_pair():
    from coldspray.analysis.bonding import onset_strain
    s = 1.0e-6  # m, lattice spacing
    x = [[0, 0, 0], [0, 0, 0.98 * s], [3 * s, 0, 0], [3 * s, 0, 1.05 * s], [9 * s, 0, 0]]
    types = [1, 2, 1, 2, 2]
    ep = [2.0, 0.8, 1.5, 1.2, 5.0]
    # in contact (closer than the two contact radii, 0.5 spacing each): only (2.0, 0.8) -> 0.8;
    # the strained pair 1.05 spacings apart does not touch, so the criterion cannot bond it
    # (a reach of 1.1 spacings counts it: 1.2); the far substrate particle with 5.0 touches
    # nothing; same-body neighbours never count
    assert onset_strain(x, types, ep, s) == 0.8
    assert onset_strain(x, types, ep, s, reach=1.1) == 1.2
    assert onset_strain(x, [1, 1, 1, 1, 1], ep, s) == 0.0
