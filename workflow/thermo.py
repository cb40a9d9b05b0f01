# SPDX-License-Identifier: GPL-2.0-or-later
"""Thermo tables from log.lammps, parsed here so that reading results never imports LAMMPS.

The deck runs in chunks, so a log holds many runs; each run repeats the last row of the one
before. `read_log` joins them into one table, one row per step; a run that starts at an earlier
step than the one before it (resume.lammps appended after a kill) replaces the rows after its
start. Units are those of the deck
(LAMMPS `units si`).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import StudyError

# channels a body group may carry in the thermo output, in Abaqus names
CHANNELS = ("ALLKE", "ALLIE", "ALLSE", "ALLPD", "ALLFD", "ALLVD", "ALLAE", "ALLDMD", "ALLCE",
            "ALLWK", "ALLTW", "ETOTAL", "ALLBE", "ALLBD", "ALLVDF", "ALLAEF")

# Interface diagnostics per body (coldspray engine; workflow.deck writes them), over the body's
# SPH particles in contact with another body now: count, mean plastic strain, mean and highest
# temperature, mean von Mises stress, mean plastic strain rate, highest speed across the impact.
INTERFACE_UNITS = {"IFN": "1", "IFEP": "1", "IFT": "K", "IFTMAX": "K", "IFQ": "Pa",
                   "IFRATE": "1/s", "IFJET": "m/s"}

# Interface bonding per body (coldspray engine with [bonding] enabled): SPH bonds the body's
# particles hold now (a bond between two bodies counts once for each), and their contact pairs
# now (overlapping or bonded partners of another body). Bonded area fraction = IFBONDS / IFPAIRS.
BOND_UNITS = {"IFBONDS": "1", "IFPAIRS": "1"}


def _runs(lines):
    """Yield (columns, rows) per run: a header line starting with "Step", then numeric rows.

    A run ends at "Loop time of"; lines that are not rows of the header's width (warnings, a
    last line cut short by a killed run) are skipped.
    """
    columns, rows = None, []
    for line in lines:
        words = line.split()
        if not words:
            continue
        if words[0] == "Step":
            if columns and rows:
                yield columns, rows
            columns, rows = words, []
        elif columns is not None:
            if line.startswith("Loop time of"):
                if rows:
                    yield columns, rows
                columns, rows = None, []
            elif len(words) == len(columns):
                try:
                    rows.append([float(w) for w in words])
                except ValueError:
                    pass  # e.g. a warning of exactly the header's width
    if columns and rows:
        yield columns, rows


def read_log(path: str | Path) -> dict[str, np.ndarray]:
    """Column name -> array over steps (float64), rows sorted by step, duplicates dropped."""
    path = Path(path)
    if not path.is_file():
        raise StudyError("no such log file", source=str(path))
    with path.open(errors="replace") as handle:
        runs = list(_runs(handle))
    if not runs:
        raise StudyError("holds no thermo output (did the run start?)", source=str(path))
    keys = runs[-1][0]
    table_rows: dict[float, list[float]] = {}
    for columns, rows in runs:
        if columns != keys:
            continue  # a run with other columns (e.g. a different deck appended)
        # a run that starts before the last step so far continues from a checkpoint: the rows
        # the killed run had written after it are superseded (a log resumed by hand)
        for step in [s for s in table_rows if s > rows[0][0]]:
            del table_rows[step]
        for row in rows:
            table_rows[row[0]] = row
    steps = sorted(table_rows)
    table = np.array([table_rows[s] for s in steps], dtype=np.float64)
    return {k: table[:, j] for j, k in enumerate(keys)}


def energy_groups(columns) -> list[str]:
    """Body groups present in a thermo table (from columns named CHANNEL_group)."""
    groups = []
    for name in columns:
        head, _, group = name.partition("_")
        if head == "ALLKE" and group and group not in groups:
            groups.append(group)
    return groups


def particle_labels(columns) -> list[str]:
    labels = []
    for name in columns:
        if name.startswith("VX_p"):
            labels.append(name[4:])
    return labels
