# SPDX-License-Identifier: GPL-2.0-or-later
"""bench/splat_extent.py: splat radius percentiles and the two flattening ratios, on point sets
whose radii are known."""
import numpy as np
import pytest
from conftest import load_bench


def _bench():
    return load_bench("splat_extent")


def _disc(n, radius, z, centre=(3e-6, -2e-6)):
    """n points spread uniformly over a disc of the given radius [m] at height z [m]."""
    rng = np.random.default_rng(1)
    r = radius * np.sqrt(rng.uniform(0.0, 1.0, n))
    phi = rng.uniform(0.0, 2.0 * np.pi, n)
    return np.column_stack([centre[0] + r * np.cos(phi), centre[1] + r * np.sin(phi), np.full(n, z)])


def test_flattening_of_a_splat_and_of_its_debris():
    se = _bench()
    start = _disc(2000, 8e-6, 10e-6)
    splat = _disc(2000, 12e-6, 0.0)
    # 8 fragments of the rim flown out to 20 um: they set the largest extent, not the 99th percentile
    phi = np.arange(8) * np.pi / 4
    splat[:8, :2] = np.column_stack([3e-6 + 20e-6 * np.cos(phi), -2e-6 + 20e-6 * np.sin(phi)])
    s = se.splat_extent(start, splat, vert=2)
    r0 = se.lateral_radii(start, 2).max()
    assert s["radius"][100] == pytest.approx(20e-6, rel=0.02)
    assert s["flat_max"] == pytest.approx(20e-6 / r0, rel=0.02)
    # the body: uniform over the disc, so 99 % of the points lie within sqrt(0.99) x 12 um
    assert s["flat_p99"] == pytest.approx(12e-6 * np.sqrt(0.99) / r0, rel=0.02)
    assert s["radius"][50] == pytest.approx(12e-6 * np.sqrt(0.5), rel=0.05)


def test_lateral_radii_ignore_the_vertical_axis():
    se = _bench()
    x = np.array([[1.0, 0.0, 5.0], [-1.0, 0.0, -5.0], [0.0, 2.0, 0.0], [0.0, -2.0, 1.0], [0.0, 0.0, 9.0]])
    r = se.lateral_radii(x, vert=2)
    assert r.tolist() == pytest.approx([1.0, 1.0, 2.0, 2.0, 0.0])
    r2d = se.lateral_radii(x[:, :2], vert=1)  # 2D: y is vertical, x the only lateral axis
    assert r2d.tolist() == pytest.approx([1.0, 1.0, 0.0, 0.0, 0.0])
