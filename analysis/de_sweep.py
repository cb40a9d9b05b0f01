# SPDX-License-Identifier: GPL-2.0-or-later
"""Deposition efficiency against the mean particle velocity: one deposition run per mean speed
(coldspray deposit STUDY --mean-velocity 500,600,...), gathered into summary.json, the figure
de_vs_velocity.png and report.html. Reads each run's summary.json, never LAMMPS. Units: m/s; DE
and mass fractions 1.
"""
from __future__ import annotations

import base64
import html
import json
from pathlib import Path

from .strict_json import clean


def gather(runs: list[tuple[float, str, dict]], study_name: str, digest: str) -> dict:
    """runs: (mean velocity [m/s], run folder name, that run's summary) in any order."""
    runs = sorted(runs, key=lambda r: r[0])
    materials = list(runs[0][2]["deposition_efficiency"]) if runs else []
    de = {"mean_velocity_m_per_s": [v for v, _, _ in runs]}
    for k in materials:
        de[k] = [s["deposition_efficiency"][k] for _, _, s in runs]
    comp = {k: [s["coating_composition"]["mass_fraction"].get(k) for _, _, s in runs]
            for k in materials if k != "total"}
    return {"study": study_name, "digest": digest, "units": "velocities m/s; DE and mass fractions 1",
            "de_against_mean_velocity": de, "coating_mass_fraction_against_mean_velocity": comp,
            "runs": {f"{v:g}": name for v, name, _ in runs},
            "mass_balance_relative_error_max": max((s["mass_balance"]["relative_error"] for _, _, s in runs),
                                                   default=0.0)}


def figure(summ: dict, path: Path) -> Path:
    """de_vs_velocity.png: DE [1] total and per material against the mean velocity [m/s]; the
    legend outside the axes."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    de = summ["de_against_mean_velocity"]
    v = de["mean_velocity_m_per_s"]
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    for k, series in de.items():
        if k == "mean_velocity_m_per_s":
            continue
        style = dict(color="k", lw=2, marker="s") if k == "total" else dict(marker="o")
        ax.plot(v, series, label=f"{k} (by mass)" if k == "total" else k, **style)
    ax.set_xlabel("mean particle velocity [m/s]")
    ax.set_ylabel("deposition efficiency [1]")
    ax.set_ylim(-0.03, 1.03)
    ax.grid(alpha=0.3)
    ax.set_title(f"{summ['study']}: DE against mean velocity")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def write(folder: Path, summ: dict) -> tuple[Path, Path, Path]:
    """summary.json, figures/de_vs_velocity.png and report.html in folder."""
    folder = Path(folder)
    js = folder / "summary.json"
    js.write_text(json.dumps(clean(summ), indent=2, default=float, allow_nan=False))
    fig = figure(summ, folder / "figures" / "de_vs_velocity.png")
    de = summ["de_against_mean_velocity"]
    keys = [k for k in de if k != "mean_velocity_m_per_s"]
    head = "".join(f"<th>DE {html.escape(k)} [1]</th>" for k in keys)
    rows = "".join(
        f"<tr><td>{v:g}</td>" + "".join(f"<td>{de[k][i]:.3f}</td>" for k in keys)
        + f"<td><a href='{html.escape(summ['runs'][f'{v:g}'])}/report.html'>run</a></td></tr>"
        for i, v in enumerate(de["mean_velocity_m_per_s"]))
    img = base64.b64encode(fig.read_bytes()).decode()
    text = (f"<!doctype html><html><head><meta charset='utf-8'><title>DE against velocity "
            f"{html.escape(summ['study'])}</title></head><body><h1>Deposition efficiency against mean "
            f"velocity: {html.escape(summ['study'])}</h1><p>One deposition run (DEM on LAMMPS GRANULAR) "
            "per mean particle velocity; everything else as in the study. DE = deposited mass / fed "
            "mass.</p><img src='data:image/png;base64," + img + "'>"
            f"<table border='1'><tr><th>mean velocity [m/s]</th>{head}<th></th></tr>{rows}</table>"
            f"<p>largest mass-balance error over the runs: {summ['mass_balance_relative_error_max']:.1e}"
            "</p></body></html>")
    rep = folder / "report.html"
    rep.write_text(text)
    return js, fig, rep
