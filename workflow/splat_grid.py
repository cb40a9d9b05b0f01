# SPDX-License-Identifier: GPL-2.0-or-later
"""A cell list of the deposition's splats (m): which splats can touch a point.

The runner asks, for each flying particle LAMMPS reports in contact, which splat it touches;
comparing it with every splat cost most of a contact check once the coating held thousands.
Splats never move, so cells are filled as they form and emptied when they leave LAMMPS.
Periodic in x and y (the substrate patch), open in z. Pure Python and numpy; SI units.
"""
from __future__ import annotations

import math

import numpy as np


def minimum_image(d, length: float, width: float):
    """Separations d [m] (last axis x, y, z) reduced to their nearest periodic image in x and y,
    in place; returns d."""
    d[..., 0] -= length * np.round(d[..., 0] / length)
    d[..., 1] -= width * np.round(d[..., 1] / width)
    return d


class SplatGrid:
    """Cells of edge at least `reach` [m] (the largest centre distance at which a free particle
    and a splat touch), so every splat touching a point is in the 27 cells about it."""

    def __init__(self, length: float, width: float, reach: float):
        self.L, self.W = length, width
        self.nx = max(1, int(length // reach))
        self.ny = max(1, int(width // reach))
        self.cx, self.cy, self.cz = length / self.nx, width / self.ny, reach
        self.cells: dict[tuple[int, int, int], set[int]] = {}
        self.where: dict[int, tuple[int, int, int]] = {}

    def _cell(self, p) -> tuple[int, int, int]:
        return (int(math.floor(p[0] / self.cx)) % self.nx, int(math.floor(p[1] / self.cy)) % self.ny,
                int(math.floor(p[2] / self.cz)))

    def add(self, ids, positions) -> None:
        """Splats ids (particle indices) at positions [m] (rows)."""
        for i, p in zip(ids, positions):
            c = self._cell(p)
            self.cells.setdefault(c, set()).add(int(i))
            self.where[int(i)] = c

    def remove(self, ids) -> None:
        for i in ids:
            c = self.where.pop(int(i), None)
            if c is not None:
                self.cells[c].discard(int(i))

    def near(self, p) -> np.ndarray:
        """Particle indices of the splats in the cells about point p [m] (a superset of those
        within `reach`)."""
        ix, iy, iz = self._cell(p)
        xs = {(ix + d) % self.nx for d in (-1, 0, 1)}
        ys = {(iy + d) % self.ny for d in (-1, 0, 1)}
        out: list[int] = []
        for a in xs:
            for b in ys:
                for c in (iz - 1, iz, iz + 1):
                    s = self.cells.get((a, b, c))
                    if s:
                        out.extend(s)
        return np.asarray(sorted(out), dtype=np.int64)

    def ids(self) -> np.ndarray:
        """Particle indices of the splats held, ascending."""
        return np.sort(np.fromiter(self.where, dtype=np.int64, count=len(self.where)))

    def __len__(self) -> int:
        return len(self.where)
