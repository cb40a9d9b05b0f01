# SPDX-License-Identifier: GPL-2.0-or-later
"""`coldspray sensitivity`: R(v) and the window of variants with scaled numerics."""
import json
import math

import pytest

import coldspray
from coldspray.analysis.sensitivity import sensitivity_table
from coldspray.cli import main
from coldspray.workflow.config import parse_study

from conftest import elastic_study_text


def _study():
    text = elastic_study_text(end_time=10e-9).replace("velocities = [50.0]", "velocities = [20.0, 50.0, 80.0]")
    return parse_study(text, source="sens.toml")


@pytest.mark.lammps
def test_a_parameter_that_does_not_enter_the_physics_moves_nothing(tmp_path):
    # energy_tolerance only decides when a run is stopped: R must be bit-identical
    res = coldspray.sensitivity(_study(), tmp_path, keys=("energy_tolerance",), factors=(0.5,),
                                jobs=2, progress=False)
    var = res["variants"]["energy_tolerance-x0.5"]
    assert set(var["R"]) == {20.0, 50.0, 80.0}
    assert res["max_dR"] == 0.0 and res["within_tolerance"]
    saved = json.loads((tmp_path / "sensitivity.json").read_text())
    assert saved["variants"]["energy_tolerance-x0.5"]["dR"]["50"] == 0.0
    assert "energy_tolerance-x0.5" in sensitivity_table(res)


@pytest.mark.lammps
def test_the_time_step_factor_is_varied_in_the_deck(tmp_path):
    coldspray.sensitivity(_study(), tmp_path, keys=("timestep_safety",), factors=(0.5,), jobs=2,
                          progress=False)
    deck = (tmp_path / "timestep_safety-x0.5" / "v0050" / "in.lammps").read_text()
    assert "variable        sf       equal 0.05 " in deck


@pytest.mark.lammps
def test_the_contact_stiffness_is_varied_as_contact_dot_stiffness(tmp_path):
    # the penalty stiffness is numerical too: "contact.stiffness" scales [contact] stiffness
    base = _study()
    coldspray.sensitivity(base, tmp_path, keys=("contact.stiffness",), factors=(0.5,), jobs=2,
                          progress=False)
    def hertz(folder):
        line = next(ln for ln in (folder / "v0050" / "in.lammps").read_text().splitlines()
                    if "smd/hertz" in ln and ln.startswith("pair_coeff"))
        return float(line.split()[-1])
    assert hertz(tmp_path / "contact.stiffness-x0.5") == pytest.approx(0.5 * hertz(tmp_path / "base"), rel=1e-9)
    assert base.contact.stiffness > 0


def test_bad_keys_and_factors_are_refused_before_any_run(tmp_path, capsys):
    assert main(["sensitivity", "seed-2d", "--vary", "q9", "--out", str(tmp_path / "o")]) == 2
    assert "unknown numerics key 'q9'" in capsys.readouterr().err
    assert main(["sensitivity", "seed-2d", "--factors", "1", "--out", str(tmp_path / "o")]) == 2
    assert "--factors" in capsys.readouterr().err
    assert main(["sensitivity", "seed-2d", "--vary", "frames,damage", "--out", str(tmp_path / "o")]) == 2
    assert "cannot be scaled" in capsys.readouterr().err
    assert main(["sensitivity", "seed-2d", "--vary", "bonding.strain_threshold", "--out", str(tmp_path / "o")]) == 2
    assert "only keys of numerics, contact can be varied" in capsys.readouterr().err
    assert main(["sensitivity", "seed-2d", "--vary", "contact.stifness", "--out", str(tmp_path / "o")]) == 2
    assert "unknown contact key 'stifness'; allowed: friction, stiffness" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_a_variant_that_lost_a_velocity_is_out_of_tolerance(monkeypatch):
    from coldspray.analysis import sensitivity as sens
    curves = {"base": {300.0: 0.10, 500.0: 0.05, 700.0: 0.08},
              "same": {300.0: 0.10, 500.0: 0.05, 700.0: 0.08},
              "lost": {300.0: 0.10, 500.0: 0.05}}
    monkeypatch.setattr(sens, "_curve", lambda folder: curves[folder])
    res = sens.sensitivity({k: k for k in curves})
    assert res["variants"]["same"]["dR"] == {300.0: 0.0, 500.0: 0.0, 700.0: 0.0}
    assert math.isnan(res["variants"]["lost"]["dR"][700.0])
    assert not res["within_tolerance"]
    only = sens.sensitivity({"base": "base", "same": "same"})
    assert only["within_tolerance"] and only["max_dR"] == 0.0
    assert not sens.sensitivity({"base": "base"})["within_tolerance"]  # nothing was varied


def test_critical_changes_count_open_low_and_lost_critical_velocities_as_out_of_tolerance():
    from coldspray.analysis.sensitivity import add_critical
    pair = ("Cu-OFHC", "Cu-OFHC")
    base = {"base": "base", "tolerance": 0.05, "within_tolerance": True, "max_dR": 0.0, "max_d_edge": 0.0,
            "variants": {}}
    small = add_critical(dict(base), {"base": ({pair: 543.8}, 450.0), "a-x2": ({pair: 562.5}, 450.0)})
    assert small["critical"]["a-x2"]["Cu-OFHC on Cu-OFHC"]["d"] == pytest.approx(562.5 / 543.8 - 1)
    assert small["max_d_vcr"] == pytest.approx(0.0344, abs=1e-4) and small["within_tolerance"]
    # the measured hourglass rows of docs/numerics.md: at most 450 (open low) and 506.2 m/s
    hg = add_critical(dict(base), {"base": ({pair: 543.8}, 450.0), "hg-x0.5": ({pair: 450.0}, 450.0),
                                   "hg-x2": ({pair: 506.2}, 450.0)})
    assert hg["critical"]["hg-x0.5"]["Cu-OFHC on Cu-OFHC"]["open_low"]
    assert hg["max_d_vcr"] == math.inf and not hg["within_tolerance"]
    lost = add_critical(dict(base), {"base": ({pair: 581.2}, 450.0), "t-x2": ({pair: math.nan}, 450.0)})
    assert lost["max_d_vcr"] == math.inf and not lost["within_tolerance"]
    # a base whose own bracket is open low leaves nothing to compare with
    open_base = add_critical(dict(base), {"base": ({pair: 450.0}, 450.0), "a-x2": ({pair: 468.8}, 450.0)})
    assert open_base["max_d_vcr"] == math.inf and not open_base["within_tolerance"]
    text = sensitivity_table(dict(hg, variants={}))
    assert "hg-x0.5" in text and "at most 450" in text and "506.2 (-6.9%)" in text


@pytest.mark.lammps
def test_critical_sensitivity_of_a_parameter_outside_the_physics_is_zero(tmp_path, capsys):
    """`coldspray sensitivity --critical` on the small 2D bonding disc: energy_tolerance only
    decides when a run is stopped, so v_cr must not move; the table and the report show it."""
    from conftest import disc_study_text
    text = disc_study_text("cu-bond-2d", "Cu-OFHC", "Cu-OFHC", "[300.0, 700.0]", "12e-9",
                           rest="[contact]\nfriction = 0.3\n[numerics]\nparticles_per_diameter = 8\n"
                                "chunk_steps = 20\nframes = 1\n") \
        + "\n[bonding]\nenabled = true\nstrain_threshold = 0.9\nstrength = 2e9\nfracture_energy = 1000.0\n"
    (tmp_path / "cu.toml").write_text(text)
    out = tmp_path / "sens"
    assert main(["sensitivity", str(tmp_path / "cu.toml"), "--vary", "energy_tolerance", "--factors", "0.5",
                 "--critical", "--tol", "200", "--out", str(out), "--quiet", "-j", "2"]) == 0
    printed = capsys.readouterr().out
    saved = json.loads((out / "sensitivity.json").read_text())
    v0 = saved["critical"]["base"]["Cu-OFHC on Cu-OFHC"]["v_cr"]
    assert 300.0 < v0 <= 700.0  # bonds at 700 m/s, not at 300 (test_bonding_workflow)
    assert saved["critical"]["energy_tolerance-x0.5"]["Cu-OFHC on Cu-OFHC"] == {"v_cr": v0, "d": 0.0, "open_low": False}
    assert saved["max_d_vcr"] == 0.0 and saved["units"]["v_cr"] == "m/s"
    assert "Critical velocity v_cr [m/s] from interface bonding" in printed and "v_cr 0.0%" in printed
    assert list((out / "base" / "critical").glob("v*"))  # the 300-700 bracket is wider than 200: bisected
    # -j 2 ran the two bisections side by side in worker processes; one at a time (-j 1) resumes
    # the same folders and finds the same v_cr without running anything again
    mtimes = {p: p.stat().st_mtime_ns for p in out.rglob("study.h5")}
    assert main(["sensitivity", str(tmp_path / "cu.toml"), "--vary", "energy_tolerance", "--factors", "0.5",
                 "--critical", "--tol", "200", "--out", str(out), "--quiet", "-j", "1"]) == 0
    capsys.readouterr()
    assert json.loads((out / "sensitivity.json").read_text())["critical"] == saved["critical"]
    assert {p: p.stat().st_mtime_ns for p in out.rglob("study.h5")} == mtimes
    assert main(["report", str(out / "base")]) == 0
    page = (out / "base" / "report.html").read_text()
    assert "<h2>Numerical sensitivity</h2>" in page and "energy_tolerance-x0.5" in page


def test_critical_sensitivity_needs_bonding(tmp_path, capsys):
    assert main(["sensitivity", "seed-2d", "--critical", "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert "bonding.enabled" in capsys.readouterr().err and not (tmp_path / "o").exists()


@pytest.mark.parametrize("name", ["seed-2d", "seed-2d-stock", "cu-cu-12um-bond"])
def test_every_default_key_scales_a_number_of_the_shipped_studies(name):
    # the default set of each engine must run on its shipped studies (no "unknown key" after a
    # change of defaults); on the coldspray engine it includes the contact penalty
    from coldspray import api
    study = coldspray.load_study(name)
    keys = api.SENSITIVITY_KEYS[study.engine]
    for group in keys:
        for key in group.split("+"):
            table, field = api._sensitivity_key(study, key)
            assert isinstance(getattr(getattr(study, table), field), (int, float))
    if study.engine == "coldspray":
        assert "contact.stiffness" in keys


def test_variants_scale_the_coldspray_contact_penalty_and_name_numerics_keys_one_way():
    # on the coldspray engine the penalty is the contact pair's kfac; "numerics.KEY" and "KEY"
    # are one variant (one folder), so either spelling resumes the same run
    from coldspray import api
    study = coldspray.load_study("seed-2d", velocities=[700.0])
    var = api.sensitivity_variants(study, ["contact.stiffness", "numerics.timestep_safety"], [0.5])
    assert set(var) == {"contact.stiffness-x0.5", "timestep_safety-x0.5"}

    def kfacs(s):
        text = api.build_deck(s, 700.0).render()
        return {float(ln.split("kfac")[1].split()[0]) for ln in text.splitlines()
                if ln.startswith("pair_coeff") and "coldspray/contact" in ln}
    assert kfacs(study) == {study.contact.stiffness}
    assert kfacs(var["contact.stiffness-x0.5"]) == {0.5 * study.contact.stiffness}
    assert var["timestep_safety-x0.5"].numerics.timestep_safety == 0.5 * study.numerics.timestep_safety
