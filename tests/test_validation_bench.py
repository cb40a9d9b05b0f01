# SPDX-License-Identifier: GPL-2.0-or-later
"""bench/validation.py's restitution table and the settling check of a measured e."""
import numpy as np
import pytest
from conftest import load_bench

from coldspray.analysis import validation as val
from coldspray.analysis.restitution import SETTLE_WINDOW, restitution_drift
from coldspray.workflow.materials import load_library


def _bench():
    return load_bench("validation")


def _rebound(t, v0, t_turn, t_off, v_off):
    """Vertical velocity [m/s]: v0 < 0 until t_turn, a linear push-off to v_off at t_off [s],
    then free flight at v_off."""
    return np.interp(t, [0.0, t_turn, t_off], [v0, 0.0, v_off])


def test_drift_is_zero_after_the_particle_left_and_the_push_rate_before():
    t = np.linspace(0.0, 60e-9, 601)
    left = _rebound(t, -300.0, 40e-9, 48e-9, 15.0)
    assert restitution_drift(t, left) == pytest.approx(0.0, abs=1e-12)
    # still pushed off at the end: e rises by (15 / 300) x window / (push time) over the window
    late = _rebound(t, -300.0, 52e-9, 62e-9, 15.0)
    assert restitution_drift(t, late) == pytest.approx(0.05 * SETTLE_WINDOW / 10e-9, rel=1e-9)
    # held back after the peak: negative
    held = np.where(t > 50e-9, 15.0 - 1e8 * (t - 50e-9), _rebound(t, -300.0, 40e-9, 50e-9, 15.0))
    assert restitution_drift(t, held) == pytest.approx(-1e8 * SETTLE_WINDOW / 300.0, rel=1e-9)
    assert np.isnan(restitution_drift(t[:20], left[:20]))  # shorter than the window


def test_restitution_table_of_the_law_itself_has_no_deviation_and_its_exponent():
    bench = _bench()
    law = val.restitution_law("Cu", load_library()["Cu-OFHC"])
    vs = [300.0, 450.0, 600.0, 900.0]
    rows = bench.restitution_table(law, vs, [law(v) for v in vs], [0.0] * 4)
    assert len(rows) == 1 + 4 + 2
    for row in rows[1:5]:
        assert "+0.0%" in row and "settled, ok" in row
    assert "all rebounds (4): -0.500" in rows[5] and "settled rebounds (4): -0.500" in rows[6]


def test_restitution_table_flags_a_rebound_still_under_way_and_leaves_it_out_of_the_settled_fit():
    bench = _bench()
    law = val.restitution_law("Cu", load_library()["Cu-OFHC"])
    vs = [300.0, 450.0, 600.0, 900.0]
    es = [law(300.0), law(450.0), 0.5 * law(600.0), 0.5 * law(900.0)]
    # the two fast ones still rising by more than 5 % of e over the window
    des = [0.0, -0.04 * es[1], 0.2 * es[2], 0.06 * es[3]]
    rows = bench.restitution_table(law, vs, es, des)
    assert "settled, ok" in rows[1] and "settled, ok" in rows[2]
    assert "rising, OUTSIDE 30 %" in rows[3] and "rising, OUTSIDE 30 %" in rows[4]
    assert "-50.0%" in rows[3]
    assert "settled rebounds (2): -0.500" in rows[6]
    k_all = val.fitted_exponent(vs, es)
    assert f"all rebounds (4): {k_all:+.3f}" in rows[5] and k_all < -0.6
    falling = bench.restitution_table(law, vs[:2], es[:2], [0.0, -0.1 * es[1]])
    assert "falling" in falling[2] and "settled rebounds: fewer than two" in falling[4]


def test_bad_velocities_are_refused_naming_the_option_before_anything_runs(capsys):
    bench = _bench()
    with pytest.raises(SystemExit):
        bench.main(["--only", "cu", "--velocities", "450,6o0", "--out", "/nonexistent/never"])
    assert "--velocities '450,6o0'" in capsys.readouterr().err


def test_end_time_and_speeds_make_a_study_of_their_own_name():
    bench = _bench()
    s = bench._study("cu-cu-3d", 0, velocities=[600.0, 750.0], end_time=90e-9)
    assert (s.name, s.end_time, s.velocities) == ("cu-cu-3d-90ns", 90e-9, (600.0, 750.0))
    assert 'end_time = 9e-08' in s.text  # in the text the folder stores, not only the object


def test_rebound_peak_is_the_push_off_speed_of_a_held_particle():
    from coldspray.analysis.restitution import rebound_peak
    t = np.linspace(0.0, 90e-9, 901)
    # pushed off to 13.3 m/s at 62 ns, then pulled back at 8e8 m/s^2: the end value is negative
    held = np.where(t > 62e-9, 13.3 - 8e8 * (t - 62e-9), _rebound(t, -600.0, 56e-9, 62e-9, 13.3))
    t_turn, e, tp = rebound_peak(t, held)
    assert t_turn == pytest.approx(56e-9, rel=1e-9)
    assert e == pytest.approx(13.3 / 600.0, rel=1e-9) and tp == pytest.approx(62e-9, rel=1e-9)
    assert -held[-1] / held[0] < 0.0
    # a particle that left keeps its peak: the end value
    left = _rebound(t, -300.0, 40e-9, 48e-9, 15.0)
    assert rebound_peak(t, left)[1] == pytest.approx(-left[-1] / left[0], rel=1e-12)
    # one that never turns has none
    assert all(np.isnan(rebound_peak(t, np.interp(t, [0.0, 90e-9], [-300.0, -1.0]))))


def test_peak_table_of_the_law_itself_has_no_deviation_and_its_exponent():
    bench = _bench()
    law = val.restitution_law("Cu", load_library()["Cu-OFHC"])
    vs = [300.0, 450.0, 600.0, 900.0]
    rows = bench.peak_table(law, vs, [(0.0, law(v), 50e-9) for v in vs], [60e-9] * 4)
    assert len(rows) == 1 + 4 + 1
    assert all("+0.0%" in r and "ok" in r and "still rising" not in r for r in rows[1:5])
    assert "-0.500" in rows[-1].split("(law")[0] and "(4 peaks" in rows[-1]
    # a peak at the end time is a rise cut short: flagged and left out of the exponent
    rows = bench.peak_table(law, vs, [(0.0, law(v), 58e-9 if v < 900 else 60e-9) for v in vs], [60e-9] * 4)
    assert "still rising at the end" in rows[4] and "(3 peaks" in rows[-1]


def test_set_reaches_the_checks_studies_into_folders_of_their_own():
    # `--set` changes the study each check runs (validated as in a file) and names a folder of
    # its own, so a run with the elastic control of before never resumes into the defaults' results
    bench = _bench()
    sets = ["hourglass_stiffness=elastic", "hourglass_viscous=1", "stiffness=0.3"]
    s = bench._study("cu-cu-3d", 0, velocities=[605.0], diameter=16.5e-6, sets=sets)
    assert (s.numerics.hourglass_stiffness, s.numerics.hourglass_viscous, s.contact.stiffness) == ("elastic", 1.0, 0.3)
    assert s.particles[0].diameter == pytest.approx(16.5e-6)
    plain = bench._study("cu-cu-3d", 0, velocities=[605.0], diameter=16.5e-6)
    assert plain.numerics.hourglass_stiffness == "tangent" and s.name != plain.name
    assert bench._study("cu-cu-3d", 0, sets=sets).name == bench._study("cu-cu-3d", 0, sets=sets).name
    with pytest.raises(SystemExit, match=r"--set hourglas=1: 'hourglas' is not a key of \[numerics\]"):
        bench._study("cu-cu-3d", 0, sets=["hourglas=1"])
    with pytest.raises(SystemExit, match=r"--set stiffness=-1: .*contact\.stiffness"):
        bench._study("cu-cu-3d", 0, sets=["stiffness=-1"])
