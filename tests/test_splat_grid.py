# SPDX-License-Identifier: GPL-2.0-or-later
"""The deposition's cell list of splats (workflow/splat_grid.py): every splat within reach of a
point is among those it returns, across the periodic sides, and removed splats are not.
Units: m."""
import numpy as np

from coldspray.workflow.splat_grid import SplatGrid, minimum_image


def test_near_holds_every_splat_within_reach_across_the_periodic_sides():
    rng = np.random.default_rng(3)
    L, W, reach = 400e-6, 300e-6, 28e-6
    pos = np.column_stack([rng.uniform(0, L, 3000), rng.uniform(0, W, 3000), rng.uniform(-20e-6, 150e-6, 3000)])
    g = SplatGrid(L, W, reach)
    g.add(np.arange(3000), pos)
    gone = np.arange(0, 3000, 7)
    g.remove(gone)
    alive = np.setdiff1d(np.arange(3000), gone)
    for p in np.column_stack([rng.uniform(-5e-6, L + 5e-6, 300), rng.uniform(0, W, 300),
                              rng.uniform(-30e-6, 160e-6, 300)]):
        d = pos[alive] - p
        d[:, 0] -= L * np.round(d[:, 0] / L)
        d[:, 1] -= W * np.round(d[:, 1] / W)
        within = set(alive[np.einsum("ij,ij->i", d, d) < reach ** 2].tolist())
        got = set(g.near(p).tolist())
        assert within <= got
        assert not got & set(gone.tolist())
    assert len(g) == len(alive)
    assert g.ids().tolist() == alive.tolist()  # the splats held, ascending
    # the cells are a small part of the patch: a look-up returns a few per cent of the splats
    assert len(g.near(pos[1])) < 0.15 * len(alive)


def test_minimum_image_is_the_nearest_periodic_copy():
    # brute force over the 9 images in x and y: the reduced separation is the shortest one, and
    # z (open) is untouched
    rng = np.random.default_rng(5)
    L, W = 400e-6, 300e-6
    d = rng.uniform(-1.2e-3, 1.2e-3, (500, 3))
    got = minimum_image(d.copy(), L, W)
    shifts = np.array([(i * L, j * W, 0.0) for i in range(-4, 5) for j in range(-5, 6)])
    best = np.min(np.linalg.norm(d[:, None, :] + shifts[None], axis=2), axis=1)
    assert np.allclose(np.linalg.norm(got, axis=1), best, rtol=1e-12)
    assert np.array_equal(got[:, 2], d[:, 2])
    assert np.all(np.abs(got[:, 0]) <= 0.5 * L * (1 + 1e-12)) and np.all(np.abs(got[:, 1]) <= 0.5 * W * (1 + 1e-12))
