# SPDX-License-Identifier: GPL-2.0-or-later
"""The normal (penalty) contact force on one body, rebuilt from a dump frame's positions.

pair coldspray/contact's penalty law depends on positions only: a pair of SPH particles of two
bodies closer than l0 = rc_i + rc_j pushes them apart with F_n = kfac E A_c / l0 (l0 - r) along the
line of centres (A_c = l0^2 in 3D, l0 x 1 m in 2D; the workflow sets rc = spacing / 2, so l0 is
the spacing). So a frame gives the normal part of the body's contact force exactly; the friction
part, which needs the stick springs' history, is the body's total contact force (its mass times
its centre-of-mass acceleration, from the store) less this. SI units: m, Pa, N (N per metre of
thickness in 2D)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .connectivity import pairs_between

# height bands above the body's lowest particle, in spacings: where on the body a force acts
BOTTOM_BAND = 1.5
WALL_BAND = 4.0


@dataclass(frozen=True)
class NormalForce:
    """Normal contact force [N] on a body along the last axis (the impact axis; positive away
    from the substrate), split by the direction each pair pushes the body and by where it acts."""
    total: np.ndarray  # (dim,) vector sum over the body's pairs
    pushing_up: float  # sum over pairs whose force on the body points away from the substrate
    pushing_down: float  # the rest: pairs whose other particle lies above the body's particle
    pairs_down: int  # how many pairs push down
    pairs: int  # pairs in contact
    magnitude: float  # sum of |F_n|: mu times it bounds the friction force
    bottom: float  # impact-axis part from the body's particles within BOTTOM_BAND spacings of its lowest one
    wall: float  # from BOTTOM_BAND to WALL_BAND spacings above it
    rim: float  # higher up


def normal_force(x: np.ndarray, mol: np.ndarray, body: int, spacing: float, modulus: float,
                 stiffness: float = 1.0) -> NormalForce:
    """The penalty contact force on the particles of molecule `body` from every other body.
    x (n, dim) positions [m], mol (n,) molecule IDs, spacing [m] (contact radius spacing / 2),
    modulus the pair's E [Pa] (the softer body's), stiffness the deck's kfac."""
    x = np.asarray(x, dtype=float)
    mol = np.asarray(mol)
    dim = x.shape[1]
    mine = mol == body
    xs, xo = x[mine], x[~mine]
    l0 = spacing
    k = stiffness * modulus * (l0 if dim == 3 else 1.0)  # kfac E A_c / l0
    ii, jj = pairs_between(xs, xo, l0)
    zero = np.zeros(dim)
    if not len(ii):
        return NormalForce(zero, 0.0, 0.0, 0, 0, 0.0, 0.0, 0.0, 0.0)
    d = xo[jj] - xs[ii]
    r = np.linalg.norm(d, axis=1)
    keep = r > 0.0
    ii, d, r = ii[keep], d[keep], r[keep]
    fn = k * (l0 - r)
    f = -(fn / r)[:, None] * d  # on the body's particle: away from the other one
    fz = f[:, -1]
    height = xs[ii, -1] - xs[:, -1].min()
    low, high = height < BOTTOM_BAND * l0, height >= WALL_BAND * l0
    return NormalForce(total=f.sum(axis=0), pushing_up=float(fz[fz > 0].sum()),
                       pushing_down=float(fz[fz < 0].sum()), pairs_down=int((fz < 0).sum()),
                       pairs=len(fn), magnitude=float(fn.sum()), bottom=float(fz[low].sum()),
                       wall=float(fz[~low & ~high].sum()), rim=float(fz[high].sum()))
