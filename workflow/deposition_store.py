# SPDX-License-Identifier: GPL-2.0-or-later
"""deposit.h5: one deposition run (the only deposition code touching h5py).

Layout (every dataset has a `units` attribute):
  /            attrs: format, study, digest, substrate_material, substrate_length [m],
               substrate_width [m], materials (JSON list: powder index -> material), fates (JSON:
               code -> name), wall_time [s], cpu_time [s], steps, checks, sim_time [s], kicked, substrate_erosions,
               rebounds_decided (rebounds that could bond or erode nowhere, decided at once),
               retired (buried splats taken out of LAMMPS), neighbour_builds (LAMMPS'),
               contacts, late_contacts (found deeper than 1.5 checks' flight),
               outcomes_source, outcomes_resolution, coldspray_version, lammps_version
  /config      the study TOML as given;  /outcomes  the outcome table TOML used
  /particles/  one entry per fed particle, in feed order:
               material [1] (powder index), diameter [m], mass [kg], feed_speed [m/s],
               aim_x, aim_y [m], fate [1], impacts [1], first_speed [m/s] (normal, first impact),
               first_target [1] and bond_target [1] (-1 substrate, else powder index; -2 none),
               position [m] (n x 3, splat sphere centre), base [m], cap_height [m],
               footprint [m] (splat footprint radius), sphere_radius [m]
  /series/     one entry per inserted batch: fed [1], resolved [1], coating_mass [kg],
               rebounded_mass [kg], eroded_mass [kg], top [m], sim_time [s], wall_time [s]
               and cpu_time [s] (since the run began), checks [1] (contact checks so far), in_lammps [1] (atoms
               in LAMMPS after the batch: flying particles and unburied splats)
Written to deposit.h5.PID.tmp and renamed, so a crash leaves no half file.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import h5py
import numpy as np

FORMAT = "coldspray-smd/deposit/1"

PARTICLE_UNITS = {
    "material": "1", "diameter": "m", "mass": "kg", "feed_speed": "m/s", "aim_x": "m", "aim_y": "m",
    "fate": "1", "impacts": "1", "first_speed": "m/s", "first_target": "1", "bond_target": "1",
    "position": "m", "base": "m", "cap_height": "m", "footprint": "m", "sphere_radius": "m",
}
SERIES_UNITS = {"fed": "1", "resolved": "1", "coating_mass": "kg", "rebounded_mass": "kg",
                "eroded_mass": "kg", "top": "m", "sim_time": "s", "wall_time": "s", "cpu_time": "s",
                "checks": "1",
                "in_lammps": "1"}


def write_deposit(path: Path, study, table, run, fates: dict, versions: dict) -> Path:
    path = Path(path)
    tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
    f = run.feed
    columns = {"material": f.material, "diameter": f.diameter, "mass": f.mass, "feed_speed": f.speed,
               "aim_x": f.x, "aim_y": f.y, "fate": run.fate, "impacts": run.impacts,
               "first_speed": run.first_speed, "first_target": run.first_target,
               "bond_target": run.bond_target, "position": run.position, "base": run.base,
               "cap_height": run.cap_height, "footprint": run.footprint,
               "sphere_radius": run.sphere_radius}
    try:
        with h5py.File(tmp, "w") as h:
            a = h.attrs
            a["format"], a["study"], a["digest"] = FORMAT, study.name, study.digest()
            a["substrate_material"] = study.substrate.material
            a["substrate_length"], a["substrate_width"] = study.substrate.length, study.substrate.width
            a["materials"] = json.dumps(list(study.powder_materials))
            a["densities"] = json.dumps([study.materials[m].density for m in study.powder_materials])
            a["fates"] = json.dumps({str(k): v for k, v in fates.items()})
            a["wall_time"], a["steps"], a["sim_time"] = run.wall_time, run.steps, run.sim_time
            a["cpu_time"] = run.cpu_time
            a["kicked"], a["substrate_erosions"] = run.kicked, run.substrate_erosions
            a["retired"], a["checks"] = run.retired, run.checks
            a["rebounds_decided"] = run.decided
            a["neighbour_builds"] = run.neighbour_builds
            a["contacts"], a["late_contacts"] = run.contacts, run.late_contacts
            a["outcomes_source"], a["outcomes_resolution"] = str(table.source), table.resolution
            for k, v in versions.items():
                a[k] = v
            h["config"] = study.text
            h["outcomes"] = Path(table.source).read_text() if table.source and Path(table.source).exists() else ""
            g = h.create_group("particles")
            for k, v in columns.items():
                g[k] = np.asarray(v)
                g[k].attrs["units"] = PARTICLE_UNITS[k]
            g = h.create_group("series")
            for k, v in run.series.items():
                g[k] = np.asarray(v)
                g[k].attrs["units"] = SERIES_UNITS[k]
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def read_deposit(path: Path) -> dict:
    """{"attrs": {...}, "particles": {name: array}, "series": {name: array}, "config", "outcomes"}."""
    with h5py.File(path, "r") as h:
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in h.attrs.items()}
        for k in ("materials", "densities", "fates"):
            attrs[k] = json.loads(attrs[k])
        if attrs.get("format") != FORMAT:
            raise ValueError(f"{path}: not a deposit file of format {FORMAT}")
        out = {"attrs": attrs,
               "particles": {k: h["particles"][k][()] for k in h["particles"]},
               "series": {k: h["series"][k][()] for k in h["series"]},
               "config": h["config"][()].decode(), "outcomes": h["outcomes"][()].decode()}
    return out
