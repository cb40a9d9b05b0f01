# SPDX-License-Identifier: GPL-2.0-or-later
"""Dump frames through MDAnalysis, with the SMD columns as per-atom arrays.

Dumps are in SI (metres). MDAnalysis 2.x's LAMMPSDUMP reader shifts positions so that the box
starts at 0 and keeps them as float32 (relative precision ~6e-8, about 1e-12 m on a 10 um
particle); read_frame adds the box origin back, so positions are metres in the simulation frame.
"""
from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

SMD_COLUMNS = ("mol", "c_epl", "c_dmg", "c_ie")
# written by the coldspray engine: temperature [K]; plastic strain below the JC damage cut-off and
# the damage it withheld [1] (analysis.damage_cutoff); with bonding on, the bonds each SPH particle
# holds and its contact pairs [count] (analysis.bonding.bond_ring)
OPTIONAL_COLUMNS = ("temperature", "damage_cutoff_strain", "damage_withheld", "bonds", "contact_pairs")


def read_frame(path: str | Path) -> dict[str, np.ndarray]:
    """One dump file -> {'id', 'type', 'x' (n,3) [m], 'mol', 'c_epl' [1], 'c_dmg' [1], 'c_ie' [J]},
    'v' (n,3) [m/s] when the dump has vx vy vz, and 'temperature' [K] when the engine wrote it.
    The last few frames read are kept (the report reads each several times); treat the arrays
    as read-only."""
    p = Path(path)
    st = p.stat()
    return dict(_read_cached(str(p.resolve()), st.st_mtime_ns, st.st_size))


def first_and_last_frames(case, folder: Path, column: str = "c_dmg"):
    """(first, last) dump frames of a finished case in `folder`, or None when the case did not
    finish, its dumps are missing, or the last frame lacks `column` (e.g. the damage column)."""
    if case.status != "ok" or not case.frames:
        return None
    first, last = folder / case.frames[0][3], folder / case.frames[-1][3]
    if not (first.is_file() and last.is_file()):
        return None
    f0, f1 = read_frame(first), read_frame(last)
    return (f0, f1) if column in f1 else None


@functools.lru_cache(maxsize=16)
def _read_cached(path: str, mtime_ns: int, size: int) -> dict[str, np.ndarray]:
    return _read(path)


def _read(path) -> dict[str, np.ndarray]:
    header = _header(path)
    extra = [c for c in SMD_COLUMNS + OPTIONAL_COLUMNS if c in header]
    import logging
    import warnings

    # MDAnalysis logs an unrelated warning about netCDF4 (AMBER files) on import
    logging.getLogger("MDAnalysis").setLevel(logging.ERROR)
    import MDAnalysis as mda

    with warnings.catch_warnings():
        # dumps carry no masses and no time step (time is in frames.txt / study.h5)
        warnings.filterwarnings("ignore", message="Guessed all Masses")
        warnings.filterwarnings("ignore", message="Reader has no dt")
        u = mda.Universe(str(path), format="LAMMPSDUMP", lengthunit="m", timeunit="s",
                         additional_columns=extra, atom_style="id type x y z")
        ts = u.trajectory[0]
    out = {"id": u.atoms.ids.copy(), "type": u.atoms.types.astype(int)}
    out["x"] = ts.positions.astype(np.float64) + _box_origin(path)
    if ts.has_velocities:  # vx vy vz columns, read as written (m/s)
        out["v"] = ts.velocities.astype(np.float64)
    for col in extra:
        out[col] = np.asarray(ts.data[col], dtype=np.float64)
    return out


def _header(path) -> list[str]:
    with open(path) as fh:
        for line in fh:
            if line.startswith("ITEM: ATOMS"):
                return line.split()[2:]
    return []


def _box_origin(path) -> np.ndarray:
    with open(path) as fh:
        lines = [next(fh) for _ in range(8)]
    return np.array([float(lines[5 + k].split()[0]) for k in range(3)])
