# SPDX-License-Identifier: GPL-2.0-or-later
"""What a reviewer would catch, on a crafted study folder (no LAMMPS): a window resting on one
point and open above, spall near the held layers, a particle still approaching, a headline R
dominated by the substrate; the report and the analyse table list every channel of the store
(including one this code has never heard of) with their sum beside ETOTAL."""
import html
import json
import re

import numpy as np
import pytest

from coldspray.analysis import review
from coldspray.analysis.critical import Window, find_window
from coldspray.analysis.report import build_report
from coldspray.analysis.sources import load
from coldspray.analysis.table import energy_table
from coldspray.cli import main
from coldspray.workflow.store import CaseData, Store, case_key

CONFIG = """
[study]
name = "crafted"
dimension = 2
velocities = [300, 700, 1100]
[geometry]
layout = "single"
[substrate]
material = "Ti6Al4V"
width = 20e-6
depth = 10e-6
fixed_layers = 2
"""
H = 1e-6  # lattice spacing [m]


def _lattice():
    """A 5 um disc (type 1) 0.5 um above a 20 x 10 um block (type 2) of 1 um spacing."""
    sub = np.array([(x, y) for x in np.arange(-9.5, 10, 1.0) for y in np.arange(-9.5, 0, 1.0)]) * 1e-6
    disc = np.array([(x, y) for x in np.arange(-2, 2.5, 1.0) for y in np.arange(-2, 2.5, 1.0)
                     if x * x + y * y <= 6.25]) * 1e-6 + np.array([0, 3e-6])
    return disc, sub


def _write_dump(path, disc, sub, dmg_sub, temp=None):
    n = len(disc) + len(sub)
    x = np.vstack([disc, sub])
    types = [1] * len(disc) + [2] * len(sub)
    dmg = np.concatenate([np.zeros(len(disc)), dmg_sub])
    t = np.full(n, 300.0) if temp is None else temp
    lines = ["ITEM: TIMESTEP", "0", "ITEM: NUMBER OF ATOMS", str(n), "ITEM: BOX BOUNDS mm mm pp",
             "-1.2e-05 1.2e-05", "-1.2e-05 8e-06", "-5e-07 5e-07",
             "ITEM: ATOMS id type mol x y z vx vy vz c_epl c_dmg c_ie temperature"]
    for k in range(n):
        lines.append(f"{k + 1} {types[k]} {types[k]} {x[k, 0]:.9e} {x[k, 1]:.9e} 0 0 0 0 "
                     f"{0.1 * (types[k] == 1):g} {dmg[k]:g} 0 {t[k]:g}")
    path.write_text("\n".join(lines) + "\n")


def _case(v, folder, r_sub, approach=False, spall=False):
    """One crafted case: R of the substrate r_sub (end = mean), 95 % of ALLSE in the substrate."""
    t = np.linspace(0, 50e-9, 101)
    one = np.ones_like(t)
    e0 = 1e-3 * (v / 100) ** 2
    ramp = np.minimum(1.0, t / 10e-9)  # the impact is over after 10 ns
    pd = 0.3 * e0 * ramp
    se_sub = r_sub * pd  # substrate: ALLPD = pd, ALLFD = 0
    se_p = se_sub / 19.0  # particle: 5 % of ALLSE
    energy = {"substrate": {"ALLSE": se_sub, "ALLPD": pd, "ALLFD": 0 * one},
              "1": {"ALLSE": se_p, "ALLPD": pd, "ALLFD": 0 * one}}
    ae, tw, new = 0.05 * e0 * ramp, -0.02 * e0 * ramp, 0.01 * e0 * ramp
    se = se_sub + se_p
    ke = e0 - 2 * pd - se - ae - tw - new
    energy["total"] = {"ALLKE": ke, "ALLSE": se, "ALLPD": 2 * pd, "ALLFD": 0 * one, "ALLAE": ae,
                       "ALLTW": tw, "ALLNEW": new, "ALLWK": 0 * one, "ETOTAL": e0 * one}
    vend = -0.1 * v if approach else 0.0
    vel = np.column_stack([0 * t, np.linspace(-v, vend, len(t))])
    cd = folder / case_key(v)
    cd.mkdir(parents=True, exist_ok=True)
    disc, sub = _lattice()
    _write_dump(cd / "dump.0.lammpstrj", disc, sub, np.zeros(len(sub)))
    dmg = np.where(sub[:, 1] < -8e-6, 1.0, 0.0) if spall else np.zeros(len(sub))
    _write_dump(cd / "dump.1.lammpstrj", disc - np.array([0, 0.5e-6]), sub, dmg,
                temp=np.concatenate([np.full(len(disc), 500.0 + v / 10), np.full(len(sub), 300.0)]))
    return CaseData(velocity=float(v), status="ok", cause="", wall_time=1.0, steps=100, end_time=50e-9,
                    time=t, step=np.arange(101), dt=np.full(101, 5e-10), energy=energy, energy_notes={},
                    velocity_of={"1": vel}, centre_of={"1": 3e-6 * one},
                    frames=[(0, 0, 0.0, "dump.0.lammpstrj"), (1, 100, 50e-9, "dump.1.lammpstrj")])


@pytest.fixture(scope="module")
def crafted_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("review") / "crafted"
    folder.mkdir()
    store = Store(folder / "study.h5")
    store.create(attrs={"study": "crafted", "engine": "coldspray", "dimension": 2, "energy_unit": "J/m",
                        "coldspray_version": "test", "lammps_version": "test", "digest": "x"},
                 config_text=CONFIG)
    # R falls over the whole range: the window is the sliver from the last crossing to 1100 m/s
    for v, r, kw in ((300, 0.30, dict(approach=True)), (700, 0.15, {}), (1100, 0.05, dict(spall=True))):
        store.write_case(_case(v, folder, r, **kw), "J/m")
    build_report(folder)  # once for the module: the tests read report.html
    return folder


@pytest.fixture
def crafted(crafted_folder):
    return crafted_folder


def _text(path):
    t = re.sub(r'src="data:[^"]+"', "", path.read_text())
    return html.unescape(re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", t)))


def test_report_flags_what_a_reviewer_would_catch(crafted):
    out = crafted / "report.html"
    text = _text(out)
    assert "rests on one studied velocity (1100 m/s)" in text
    assert "open above" in text and "at least 1100 m/s" in text
    assert "1100 m/s: 40 substrate particles failed (D >= 1) near the held bottom layers" in text
    assert "300 m/s: particle 1 (-30.0 m/s) still approaching" in text
    assert "dominated by one body: 95-95 % of ALLSE is in the substrate" in text
    parts = text[text.index("What each particle did"):text.index("Energy criterion against")]
    assert " approaching " in parts and " stays " not in parts and " rebounds " not in parts
    # numerical share next to the headline result
    head = text[text.index("Result"):text.index("What a reviewer")]
    assert "(ALLVD + ALLAE) / E0" in head and "5.0-5.0 %" in head
    # ALLAE / ALLIE by hand from the stored channels (ALLFD would not count; here it is 0)
    store = Store(crafted / "study.h5")
    ratios = []
    for v in (300, 700, 1100):
        e = store.read_case(float(v)).energy["total"]
        ratios.append(e["ALLAE"][-1] / (e["ALLSE"][-1] + e["ALLPD"][-1] + e["ALLAE"][-1] + e["ALLTW"][-1]))
    assert "ALLAE / ALLIE" in head and f"{100 * min(ratios):.1f}-{100 * max(ratios):.1f} %" in head


def test_report_energy_table_lists_every_channel_and_the_sum(crafted):
    text = _text(crafted / "report.html")
    sec = text[text.index("Energy partition at the end time"):text.index("What each particle did")]
    for ch in ("ALLKE", "ALLSE", "ALLPD", "ALLFD", "ALLAE", "ALLTW", "ALLNEW", "ALLWK", "ETOTAL"):
        assert f"{ch} [J/m]" in sec
    assert "sum [J/m]" in sec and "sum - ETOTAL [J/m]" in sec
    assert "sum = ALLKE + ALLSE + ALLPD + ALLFD + ALLAE + ALLTW - ALLWK + ALLNEW (not added: ETOTAL" in sec


def test_figures_have_captions_with_the_velocity(crafted):
    out = crafted / "report.html"
    caps = re.findall(r"<figcaption>(.*?)</figcaption>", out.read_text())
    alts = re.findall(r'<img alt="([^"]+)"', out.read_text())
    assert len(caps) == len(alts) and "fig2_time_sequence" in alts
    assert all("m/s" in html.unescape(c) for c in caps)
    seq = html.unescape(caps[alts.index("fig2_time_sequence")])
    assert "700 m/s" in seq and "0.0 ns" in seq and "50.0 ns" in seq
    e = html.unescape(caps[alts.index("fig3e_recovery_coefficient")])
    assert "open above" in e and "window 1" not in e


def test_open_window_label_does_not_claim_an_upper_edge():
    w = Window(1047.0, 1100.0, 1100.0, 0.01, 0.015, 0.5, False, True, False)
    assert "1047-1100" not in review.window_label(w)
    assert review.window_label(w) == "window from 1047 m/s to at least 1100 m/s (open above)"
    closed = Window(500.0, 900.0, 700.0, 0.01, 0.015, 0.5, False, False, False)
    assert review.window_label(closed) == "window 500-900 m/s"
    assert review.points_inside(closed, [300, 500, 700, 900, 1100]) == 3
    assert review.window_flags(closed, [300, 500, 700, 900, 1100]) == []


def test_an_edge_interpolated_across_a_wide_gap_is_flagged():
    # seed-2d's six speeds: R falls below 1.5 R_min between 900 and 1000 m/s (100 m/s apart)
    v = [300, 500, 700, 900, 1000, 1100]
    r = [0.0230, 0.0218, 0.0140, 0.0103, 0.0080, 0.0064]
    w = find_window(v, r)
    assert 900 < w.lower < 1000 and w.open_high
    flags = review.window_flags(w, v)
    (gap,) = [f for f in flags if "linear interpolation" in f]
    assert f"lower edge ({w.lower:.0f} m/s)" in gap and "between the studied 900 and 1000 m/s" in gap
    assert "100 m/s gap" in gap
    # the open upper edge is not flagged as interpolated, and speeds 25 m/s apart are not flagged
    assert not any("upper edge" in f and "interpolation" in f for f in flags)
    fine = [850, 875, 900, 925, 950, 1100]
    w2 = find_window(fine, [0.0140, 0.0120, 0.0100, 0.0090, 0.0080, 0.0064])
    assert not any("linear interpolation" in f for f in review.window_flags(w2, fine))


def test_analyse_table_lists_every_channel_and_summary_flags(crafted, capsys):
    table = energy_table(load(crafted))
    head = table.splitlines()[1].split()
    for ch in ("ALLKE", "ALLSE", "ALLPD", "ALLFD", "ALLAE", "ALLTW", "ALLNEW", "ALLWK", "ETOTAL", "sum",
               "sum-ETOTAL"):
        assert ch in head
    assert "approaching" in table and "stays" not in table
    assert main(["analyse", str(crafted)]) == 0
    data = json.loads((crafted / "summary.json").read_text())
    assert any("near the held bottom layers" in f for f in data["flags"])
    c = {x["velocity"]: x for x in data["cases"]}
    assert c[1100.0]["substrate_failed"]["near_held_layers"] == 40
    assert c[300.0]["particles"][0]["outcome"] == "approaching"
    assert c[700.0]["energy"]["total"]["ALLNEW"] == pytest.approx(0.01 * 1e-3 * 49)
    assert data["window"]["open_high"] and not data["window"]["flat"] and data["window"]["points_inside"] == 1


def test_r_window_is_an_option_of_report_and_analyse(crafted, tmp_path, capsys):
    import shutil
    copy = tmp_path / "copy"
    shutil.copytree(crafted, copy)
    assert main(["report", str(copy), "--r-window", "5e-9"]) == 0
    assert "over the last 5 ns" in _text(copy / "report.html")
    with pytest.raises(SystemExit) as exc:
        main(["analyse", str(copy), "--r-window", "-1"])
    assert exc.value.code == 2 and "--r-window" in capsys.readouterr().err
