# SPDX-License-Identifier: GPL-2.0-or-later
"""Connected pieces of a cloud of SPH particles: points closer than a radius are linked.

analysis.erosion uses it for fragments of a particle and for what is still attached to the
substrate block. A cell list of cell size `radius` finds the close pairs, label propagation with
pointer jumping the components; no scipy. Positions in m (any unit works, the same for both).
"""
from __future__ import annotations

import itertools

import numpy as np


def clusters(x: np.ndarray, radius: float) -> np.ndarray:
    """Connected-component label of each point (n, d): points closer than `radius` are linked.
    Labels are the smallest index of the component. Cell list + label propagation (no scipy)."""
    n = len(x)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    i, j = close_pairs(x, radius)
    lab = np.arange(n)
    while True:
        old = lab.copy()
        np.minimum.at(lab, i, lab[j])
        np.minimum.at(lab, j, lab[i])
        lab = lab[lab]  # pointer jumping: follow the chain to its root
        if np.array_equal(lab, old):
            break
    while not np.array_equal(lab, lab[lab]):
        lab = lab[lab]
    return lab


def close_pairs(x, r):
    """Index pairs (i < j) of points closer than r, from a cell list of cell size r."""
    if len(x) == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    d = x.shape[1]
    c = np.floor((x - x.min(axis=0)) / r).astype(np.int64)
    m = int(c.max()) + 3
    c += 1  # so that offset -1 stays >= 0
    key = np.zeros(len(x), dtype=np.int64)
    for a in range(d):
        key = key * m + c[:, a]
    order = np.argsort(key, kind="stable")
    sk = key[order]
    out_i, out_j = [], []
    for off in itertools.product((-1, 0, 1), repeat=d):
        shift = 0
        for a in range(d):
            shift = shift * m + off[a]
        lo = np.searchsorted(sk, key + shift, "left")
        hi = np.searchsorted(sk, key + shift, "right")
        cnt = hi - lo
        if not cnt.any():
            continue
        ii = np.repeat(np.arange(len(x)), cnt)
        start = np.repeat(lo, cnt)
        step = np.arange(cnt.sum()) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        jj = order[start + step]
        keep = (ii < jj) & (np.sum((x[ii] - x[jj]) ** 2, axis=1) < r * r)
        out_i.append(ii[keep])
        out_j.append(jj[keep])
    return np.concatenate(out_i), np.concatenate(out_j)


def pairs_between(a: np.ndarray, b: np.ndarray, r: float):
    """Index pairs (i of a, j of b) of points closer than r (close_pairs over both sets together)."""
    i, j = close_pairs(np.vstack([a, b]), r)
    cross = (i < len(a)) & (j >= len(a))  # i < j, so an a-b pair has its a point first
    return i[cross], j[cross] - len(a)


def largest(lab: np.ndarray) -> np.ndarray:
    """Mask of the largest component."""
    if len(lab) == 0:
        return np.zeros(0, bool)
    roots, counts = np.unique(lab, return_counts=True)
    return lab == roots[np.argmax(counts)]
