# SPDX-License-Identifier: GPL-2.0-or-later
"""analysis.particles.attached_body: the flattening ratio measures the splat that holds together,
not the jet fragments that left it (docs/validation.md, "How: the 2.32 is jet debris")."""
import numpy as np

from coldspray.analysis.particles import ATTACH_LINK, attached_body


def _lattice(n, spacing, origin=(0.0, 0.0, 0.0)):
    g = np.arange(n) * spacing
    pts = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    return pts + np.asarray(origin)


def test_fragments_beyond_the_link_are_left_out():
    l0 = 1.375e-6  # m, the spacing of a 16.5 um sphere at 12 per diameter
    body = _lattice(6, l0)
    # a rim tip 3 spacings beyond the body's edge, and a pair of fragments 5 spacings out (linked
    # to each other but not to the body)
    tip = np.array([[5 * l0 + 3 * l0, 0.0, 0.0]])
    pair = np.array([[0.0, 5 * l0 + 5 * l0, 0.0], [0.0, 5 * l0 + 6 * l0, 0.0]])
    x = np.vstack([body, tip, pair])
    mask = attached_body(x, ATTACH_LINK * l0)
    assert mask[:len(body)].all() and not mask[len(body):].any()
    # the extent the flattening reads: the body's 5 spacings, not the 11 to the far fragment
    assert np.ptp(x[mask][:, 1]) == np.ptp(body[:, 1])


def test_a_stretched_but_connected_rim_stays_attached():
    l0 = 1.0e-6
    body = _lattice(4, l0)
    # a chain of rim particles 1.9 spacings apart (a stretched jet still within the kernel's reach)
    chain = np.array([[3 * l0 + 1.9 * l0 * k, 0.0, 0.0] for k in range(1, 6)])
    x = np.vstack([body, chain])
    assert attached_body(x, ATTACH_LINK * l0).all()


def test_the_largest_cluster_wins():
    l0 = 1.0e-6
    small, big = _lattice(2, l0), _lattice(3, l0, origin=(20e-6, 0.0, 0.0))
    mask = attached_body(np.vstack([small, big]), ATTACH_LINK * l0)
    assert not mask[:len(small)].any() and mask[len(small):].all()
