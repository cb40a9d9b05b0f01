# SPDX-License-Identifier: GPL-2.0-or-later
"""`coldspray convergence` runs every resolution and reports how R(v) and the numerical channels
move; the order and Richardson estimates against analytic series."""
import json
import math

import pytest

from conftest import elastic_study_text
from coldspray.analysis.convergence import (TOLERANCE, power_order, richardson, settled_text, window_extrapolated,
                                            window_on, window_settled)
from coldspray.cli import main


def test_richardson_recovers_limit_and_order_at_unequal_ratios():
    # f = 0.02 + 0.3 h^1.5 at the spacings of 10, 15 and 20 particles per diameter (ratios 1.5, 1.33)
    h = [1 / 10, 1 / 15, 1 / 20]
    f0, p = richardson(h, [0.02 + 0.3 * x ** 1.5 for x in h])
    assert f0 == pytest.approx(0.02, rel=1e-9) and p == pytest.approx(1.5, rel=1e-9)
    # the same through a window edge that rises towards its limit (C < 0), in m/s
    f0, p = richardson(h, [1050 - 400 * x for x in h])
    assert f0 == pytest.approx(1050, rel=1e-9) and p == pytest.approx(1.0, rel=1e-9)


def test_richardson_refuses_non_monotone_and_power_order_slope():
    h = [1 / 10, 1 / 15, 1 / 20]
    assert richardson(h, [0.03, 0.02, 0.025]) is None  # oscillates: no order
    assert richardson(h[:2], [0.03, 0.02]) is None  # two resolutions cannot give f0 and p
    assert power_order(h, [0.9 * x for x in h]) == pytest.approx(1.0, rel=1e-12)  # ALLAE ~ 1/ppd
    assert power_order(h, [0.1, 0.1, 0.1]) == pytest.approx(0.0, abs=1e-12)  # does not converge
    assert math.isnan(power_order(h, [0.1, math.nan, 0.0]))


# mean R [1] by velocity [m/s]: ppd 15 at six velocities, ppd 20 at three with the same R there,
# so on their common velocities the window has not moved at all
R15 = {300.0: 0.0177, 500.0: 0.0181, 700.0: 0.0151, 900.0: 0.0150, 1000.0: 0.0070, 1100.0: 0.0062}
R20 = {v: R15[v] for v in (700.0, 900.0, 1100.0)}


def test_settled_verdict_compares_windows_of_the_common_velocities():
    s = window_settled({15: R15, 20: R20})
    assert s["between"] == [15, 20] and s["velocities"] == [700.0, 900.0, 1100.0]
    # R falls to its minimum at 1100 m/s; the lower edge is where the line 900 -> 1100 m/s crosses
    # 1.5 x R_min (R_min = 0.0062)
    thr = 1.5 * 0.0062
    lower = 900.0 + (0.0150 - thr) / (0.0150 - 0.0062) * 200.0
    for w in s["windows"]:
        assert w["lower"] == pytest.approx(lower, rel=1e-12) and w["velocities"] == [700.0, 900.0, 1100.0]
    assert s["shift"] == pytest.approx(0.0, abs=1e-9) and s["settled"] is True
    # from all six velocities the ppd-15 edge lies between 900 and 1000 m/s: 58 m/s from ppd 20's,
    # which the old verdict (each window from its own velocities) called still moving
    own = window_on(R15, R15)
    assert own["lower"] == pytest.approx(900.0 + (0.0150 - thr) / (0.0150 - 0.0070) * 100.0, rel=1e-12)
    assert abs(own["lower"] - lower) > TOLERANCE
    line, gap = settled_text(s)
    assert "on the velocities both finished (700, 900, 1100 m/s)" in line and ": settled" in line
    # the edge lies between 900 and 1100 m/s, a 200 m/s gap: the verdict says it is that coarse
    assert s["brackets"] == {"lower": [900.0, 1100.0], "upper": None}
    assert "lower edge between 900 and 1100 m/s" in gap and "add velocities inside the gap (-v)" in gap


def test_a_verdict_on_speeds_closer_than_the_criterion_has_no_sampling_note():
    fine = {v: 0.0150 - (v - 900.0) / 200.0 * 0.0088 for v in (900.0, 920.0, 940.0, 960.0, 980.0, 1000.0)}
    fine[1000.0] = 0.0062
    s = window_settled({15: fine, 20: dict(fine)})
    assert s["settled"] is True and s["brackets"]["lower"] is not None
    assert s["brackets"]["lower"][1] - s["brackets"]["lower"][0] == pytest.approx(20.0)
    assert len(settled_text(s)) == 1


def test_no_verdict_with_fewer_than_three_common_velocities():
    s = window_settled({15: R15, 20: {300.0: 0.02, 500.0: 0.01, 700.0: 0.02}})
    assert s["velocities"] == [300.0, 500.0, 700.0]
    s = window_settled({15: R15, 20: {900.0: 0.02, 1000.0: 0.01, 1100.0: 0.02, 1200.0: 0.03}})
    assert s["velocities"] == [900.0, 1000.0, 1100.0] and s["settled"] is not None
    s = window_settled({15: R15, 20: {1000.0: 0.01, 1100.0: 0.02, 1200.0: 0.03, 1300.0: 0.04}})
    assert s["velocities"] == [1000.0, 1100.0] and s["settled"] is None and s["shift"] is None
    (line,) = settled_text(s)
    assert "no verdict" in line and "(1000, 1100 m/s)" in line and "fewer than 3 shared velocities" in line


def test_extrapolated_edges_use_the_velocities_all_three_share():
    # the lower edge moves as 1050 - 400 h (h = 1/ppd) when R is linear between 900 and 1100 m/s
    tables = {}
    for ppd in (10, 15, 20):
        lower = 1050.0 - 400.0 / ppd
        r_min = 0.0062
        r900 = r_min + 0.5 * r_min / (1.0 - (lower - 900.0) / 200.0)  # crosses 1.5 r_min at `lower`
        tables[ppd] = {700.0: 0.03, 900.0: r900, 1100.0: r_min}
    tables[10][500.0] = 0.001  # a velocity only ppd 10 has: it would move ppd 10's window
    x = window_extrapolated(tables)
    assert x["lower"]["velocities"] == [700.0, 900.0, 1100.0] and x["lower"]["ppds"] == [10, 15, 20]
    assert x["lower"]["value"] == pytest.approx(1050.0, rel=1e-9)
    assert x["lower"]["order"] == pytest.approx(1.0, rel=1e-6)
    assert x["upper"] is None  # open above: R has not risen by 1100 m/s


@pytest.mark.lammps

def test_convergence_runs_each_resolution(tmp_path, capsys):
    study = tmp_path / "s.toml"
    text = elastic_study_text(end_time=6e-9)
    study.write_text(text.replace("velocities = [50.0]", "velocities = [20.0, 50.0, 80.0]"))
    assert main(["convergence", str(study), "--ppd", "6,8", "--out", str(tmp_path / "c"), "--quiet",
                 "-j", "1"]) == 0
    out = capsys.readouterr().out
    assert "ppd   6:" in out and "ppd   8:" in out and "Window by resolution" in out
    assert "R = ALLSE / (ALLPD + ALLFD) [1] by resolution" in out and "mean over the last 10 ns" in out
    for ppd in (6, 8):
        assert (tmp_path / "c" / f"ppd{ppd}" / "study.h5").is_file()
    # the numerical channels per resolution and velocity, in the table and in convergence.json
    assert "ALLVD/E0" in out and "AE/ALLIE" in out and "No case failed at any resolution." in out
    data = json.loads((tmp_path / "c" / "convergence.json").read_text())
    assert data["ppds"] == [6, 8] and data["no_case_failed"] is True
    for ppd in ("6", "8"):
        for v in ("20", "50", "80"):
            case = data["cases"][ppd][v]
            assert case["status"] == "ok"
            assert 0.0 <= case["ALLAE_over_E0"] < 1.0 and 0.0 <= case["ALLVD_over_E0"] < 1.0
            assert case["energy_balance_error"] < 0.05 and case["R_mean"] > 0.0
    assert data["per_velocity"]["50"]["resolutions"] == [6, 8]
    assert data["units"]["ALLAE_over_E0"] == "1"


@pytest.mark.lammps
def test_convergence_needs_two_resolutions(capsys):
    assert main(["convergence", "seed-2d", "--ppd", "10"]) == 2
    assert "--ppd" in capsys.readouterr().err
