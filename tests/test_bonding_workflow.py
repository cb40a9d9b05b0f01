# SPDX-License-Identifier: GPL-2.0-or-later
"""The study's [bonding] table, the deck it writes, the per-particle bonded/rebounded outcome and
`coldspray critical` (issue 13 items 2 and 3)."""
import json
import math
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import coldspray
from coldspray import api
from coldspray.analysis import bonding as ab
from coldspray.analysis.dumps import read_frame
from coldspray.cli import main
from coldspray.workflow.config import parse_study
from coldspray.workflow.deck import build_deck
from coldspray.workflow.errors import StudyError
from coldspray.workflow.lammps_env import plugin_dir
from conftest import disc_study_text

CU = disc_study_text("cu-bond-2d", "Cu-OFHC", "Cu-OFHC", "[300.0, 700.0]", "12e-9",
                     rest="[contact]\nfriction = 0.3\n[numerics]\nparticles_per_diameter = 8\n"
                          "chunk_steps = 20\nframes = 1\n")
# strong bonds (they hold once formed), so the outcome is decided by the strain criterion alone
BOND = "\n[bonding]\nenabled = true\nstrain_threshold = 0.9\nstrength = 2e9\nfracture_energy = 1000.0\n"


def test_bonding_is_off_by_default_and_keeps_the_digest():
    plain = parse_study(CU, source="cu.toml")
    off = parse_study(CU + "\n[bonding]\nenabled = false\nstrain_threshold = 0.7\n", source="cu.toml")
    assert not plain.bonding.enabled
    assert plain.digest() == off.digest()
    assert parse_study(CU + BOND, source="cu.toml").digest() != plain.digest()
    assert not build_deck(plain, 500).bonding
    assert "bond_strain" not in build_deck(plain, 500).render()



def test_strain_measure_reaches_the_deck_and_particle_keeps_the_digest():
    bond = parse_study(CU + BOND, source="cu.toml")
    particle = parse_study(CU + BOND + 'strain_measure = "particle"\n', source="cu.toml")
    kernel = parse_study(CU + BOND + 'strain_measure = "kernel"\n', source="cu.toml")
    assert particle.digest() == bond.digest() != kernel.digest()
    style = [ln for ln in build_deck(kernel, 500).render().splitlines() if "coldspray/contact mu" in ln]
    assert style and style[0].rstrip().endswith("bondmeasure kernel")
    assert "bondmeasure kernel: the plastic strain compared with bond_strain" in build_deck(kernel, 500).render()
    assert "bondmeasure" not in build_deck(particle, 500).render()
    with pytest.raises(StudyError) as e:
        parse_study(CU + BOND + 'strain_measure = "mean"\n', source="cu.toml")
    assert "bonding.strain_measure" in str(e.value) and "'particle', 'kernel'" in str(e.value)
    two = parse_study(CU + BOND + 'strain_measure = "kernel"\nkernel_passes = 2\n', source="cu.toml")
    assert two.digest() != kernel.digest()
    assert "bondmeasure kernel bondpasses 2" in build_deck(two, 500).render()
    one = parse_study(CU + BOND + 'strain_measure = "kernel"\nkernel_passes = 1\n', source="cu.toml")
    assert one.digest() == kernel.digest()
    assert not [ln for ln in build_deck(one, 500).render().splitlines() if "bondpasses " in ln and "#" not in ln]
    with pytest.raises(StudyError) as e:
        parse_study(CU + BOND + 'kernel_passes = 3\n', source="cu.toml")
    assert "bonding.kernel_passes" in str(e.value) and 'strain_measure = "kernel"' in str(e.value)


def test_kernel_width_sets_the_passes_from_the_spacing_so_a_resolution_change_keeps_the_filter():
    """kernel_width [m] instead of kernel_passes: n is the nearest (w / (0.26 x support))^2, so
    the 1.11 um of 2 passes at 8 per diameter on a 12 um sphere (spacing 1.5 um) is 3 passes at
    10 per diameter, 5 at 12 and 8 at 16: the filter of the runs in docs/numerics.md."""
    import coldspray
    from coldspray.api import with_bonding, with_numerics
    from coldspray.workflow.bonding import PASS_WIDTH, kernel_passes
    base = with_bonding(coldspray.load_study("cu-cu-12um-bond"), strain_measure="kernel", kernel_passes=1,
                        kernel_width=1.11e-6)
    got = {}
    for ppd in (8, 10, 12, 16):
        s = with_numerics(base, particles_per_diameter=ppd)
        n = kernel_passes(s.bonding, s.spacing, s.numerics.kernel_factor)
        got[ppd] = n
        # the width the passes give is within half a pass of the one asked for
        width = n ** 0.5 * PASS_WIDTH * s.numerics.kernel_factor * s.spacing
        assert abs(width - 1.11e-6) <= 0.5 * width / n ** 0.5
        assert f"bondmeasure kernel bondpasses {n}" in build_deck(s, 600).render()
    assert got == {8: 2, 10: 3, 12: 5, 16: 8}
    # the same deck as the passes given by hand, and its own digest (its resolution is in the set-up)
    hand = with_bonding(coldspray.load_study("cu-cu-12um-bond"), strain_measure="kernel", kernel_passes=2)
    assert build_deck(hand, 600).render() == build_deck(with_numerics(base, particles_per_diameter=8), 600).render()
    assert hand.digest() != base.digest()
    # a coarse study never gets fewer than one pass
    assert kernel_passes(with_bonding(base, kernel_width=1e-9).bonding, 1.5e-6, 2.01) == 1
    with pytest.raises(StudyError, match=r"bonding\.kernel_width.*strain_measure = \"kernel\""):
        parse_study(CU + BOND + "kernel_width = 1e-6\n", source="cu.toml")
    with pytest.raises(StudyError, match=r"bonding\.kernel_width.*give one of them"):
        parse_study(CU + BOND + 'strain_measure = "kernel"\nkernel_passes = 2\nkernel_width = 1e-6\n',
                    source="cu.toml")
    with pytest.raises(StudyError, match=r"bonding\.kernel_width"):
        parse_study(CU + BOND + 'strain_measure = "kernel"\nkernel_width = -1e-6\n', source="cu.toml")


def test_a_changed_library_bond_value_changes_a_bonding_digest_only(monkeypatch):
    """A bonding study that leaves strength and fracture energy unset takes them from
    lammps_inputs/bonding.toml, so its digest holds the resolved values: a folder or an outcome
    table built with another library is stale, and the resume refusal names the changed value.
    A study without bonding (the seed studies) keeps its digest."""
    import copy

    from coldspray import lammps_inputs
    from coldspray.workflow import bonding as wb
    from coldspray.workflow.config import load_study
    from coldspray.workflow.sweep import setup_differences
    bonded = parse_study(CU + "\n[bonding]\nenabled = true\n", source="cu.toml")
    own = parse_study(CU + BOND, source="cu.toml")  # strength and fracture energy its own
    plain = parse_study(CU, source="cu.toml")
    seed = load_study(lammps_inputs.path("studies/seed-3d.toml"))
    before = [s.digest() for s in (bonded, own, plain, seed)]
    old_setup = bonded.setup()
    gc = wb.bonding_data()["fracture_energy"]["Cu-OFHC"]["value"]
    changed = copy.deepcopy(wb.bonding_data())
    changed["fracture_energy"]["Cu-OFHC"]["value"] = 2.0 * gc
    monkeypatch.setattr(wb, "bonding_data", lambda: changed)
    assert f"bond_energy {2.0 * gc:.10g}" in build_deck(bonded, 500).render()  # what the digest guards
    after = [s.digest() for s in (bonded, own, plain, seed)]
    assert after[0] != before[0] and after[1:] == before[1:]
    assert setup_differences(old_setup, bonded.setup()) == [
        f"bonding.pairs.Cu-OFHC/Cu-OFHC.fracture_energy: {gc:.10g} in the folder, {2.0 * gc:.10g} in this run"]

@pytest.mark.parametrize("extra, match", [
    ("strenght = 1e8", "unknown key.*did you mean 'strength'"),
    ("strength = -1e8", "bonding.strength: value -1e.08 Pa is out of range"),
    ("fracture_energy = 0", "bonding.fracture_energy: value 0 J/m\\^2 is out of range"),
    ("strain_threshold = -0.1", "bonding.strain_threshold"),
    ("enabled = 1", "must be true or false"),
])
def test_bonding_values_are_checked(extra, match):
    head = "" if extra.startswith("enabled") else "enabled = true\n"
    with pytest.raises(StudyError, match=match):
        parse_study(CU + "\n[bonding]\n" + head + extra + "\n", source="cu.toml")


def test_bonding_needs_the_coldspray_engine_and_known_strengths():
    stock = CU.replace('engine = "coldspray"', 'engine = "stock"').replace("friction = 0.3", "friction = 0.0")
    with pytest.raises(StudyError, match="bonding.enabled: needs engine = 'coldspray'"):
        parse_study(stock + "\n[bonding]\nenabled = true\n", source="cu.toml")
    from coldspray.workflow import materials as mat
    library = mat.load_library()
    library["Cu2"] = library["Cu-OFHC"]
    text = CU.replace('material = "Cu-OFHC"\ndiameter', 'material = "Cu2"\ndiameter')
    with pytest.raises(StudyError, match="'Cu2' has no tensile strength"):
        parse_study(text + "\n[bonding]\nenabled = true\n", source="cu.toml", library=library)
    with pytest.raises(StudyError, match=r"bonding.fracture_energy: .*'Cu2' has no fracture energy.*"
                                         r"set bonding.fracture_energy \[J/m\^2\]"):
        parse_study(text + "\n[bonding]\nenabled = true\nstrength = 2e8\n", source="cu.toml", library=library)
    ok = parse_study(text + "\n[bonding]\nenabled = true\nstrength = 2e8\nfracture_energy = 5.0\n",
                     source="cu.toml", library=library)
    assert (ok.bonding.strength, ok.bonding.fracture_energy) == (2e8, 5.0)


def test_a_pair_takes_the_weaker_side_of_its_bond():
    """A bond is no stronger and no tougher than its weaker metal: an unlike pair takes the
    smaller UTS and the smaller fracture energy of its two materials (lammps_inputs/bonding.toml),
    a like pair its own, and a study's values replace both."""
    from coldspray.workflow.bonding import Bonding, bonding_data, pair_bond
    data = bonding_data()
    gc = {m: data["fracture_energy"][m]["value"] for m in ("Al", "Cu-OFHC")}
    uts = {m: data["tensile_strength"][m]["value"] for m in ("Al", "Cu-OFHC")}
    assert gc["Al"] < gc["Cu-OFHC"] and uts["Al"] < uts["Cu-OFHC"]
    b = Bonding(enabled=True)
    for i, j in (("Al", "Cu-OFHC"), ("Cu-OFHC", "Al")):
        assert (pair_bond(b, i, j).fracture_energy, pair_bond(b, i, j).strength) == (gc["Al"], uts["Al"])
    cu = pair_bond(b, "Cu-OFHC", "Cu-OFHC")
    assert (cu.fracture_energy, cu.strength) == (gc["Cu-OFHC"], uts["Cu-OFHC"])
    assert cu.critical_opening == pytest.approx(2.0 * gc["Cu-OFHC"] / uts["Cu-OFHC"])
    own = pair_bond(Bonding(enabled=True, strength=3e8, fracture_energy=50.0), "Al", "Cu-OFHC")
    assert (own.fracture_energy, own.strength) == (50.0, 3e8)
    with pytest.raises(StudyError, match="no tensile strength for 'Cu2'"):
        pair_bond(b, "Cu2", "Cu-OFHC")
    with pytest.raises(StudyError, match="no fracture energy for 'Cu2'"):
        pair_bond(Bonding(enabled=True, strength=3e8), "Cu2", "Cu-OFHC")


def test_deck_with_bonding_has_keywords_channels_and_counts():
    study = parse_study(CU + "\n[bonding]\nenabled = true\n", source="cu.toml")
    deck = build_deck(study, 500)
    text = deck.render()
    # from lammps_inputs/bonding.toml: the default threshold, Cu's UTS and fracture energy
    from coldspray.workflow.bonding import bonding_data
    data = bonding_data()
    eps, sc, gc = (data["defaults"]["strain_threshold"]["value"],
                   data["tensile_strength"]["Cu-OFHC"]["value"], data["fracture_energy"]["Cu-OFHC"]["value"])
    assert f"bond_strain {eps:.10g} bond_strength {sc:.10g} bond_energy {gc:.10g}" in text
    assert "+v_allbe_total+v_allbd_total-v_allwk_total" in text
    style = next(line for line in text.splitlines() if line.startswith("thermo_style"))
    names = deck.thermo_columns()
    assert len(style.split()[2:]) == len(names)
    assert {"ALLBE_total", "ALLBD_total", "IFBONDS_p1", "IFPAIRS_p1", "IFBONDS_substrate"} <= set(names)
    # the dumps carry the bonds and contact pairs of each SPH particle (where the bonds sit)
    assert "colname c_en[18] bonds colname c_en[19] contact_pairs" in deck.run.dump(0)
    plain = build_deck(parse_study(CU, source="cu.toml"), 500)
    assert "c_en[18]" not in plain.run.dump(0)


def test_critical_bracket_rules():
    assert ab.critical_bracket({300: False, 500: False, 700: True, 900: True}) == (500, 700)
    assert ab.critical_bracket({300: False, 500: True, 700: False, 900: True}) == (700, 900)
    lo, hi = ab.critical_bracket({300: True, 500: True})
    assert math.isnan(lo) and hi == 300
    lo, hi = ab.critical_bracket({300: False, 500: False})
    assert lo == 500 and math.isnan(hi)


def stand_in_runs(monkeypatch, study, bonds_from: float, erodes_from: float | None = None):
    """api.critical's runs replaced by stand-ins: each speed run is recorded (the list returned,
    new speeds only), its particle bonds from `bonds_from` [m/s] and its target erodes from
    `erodes_from` (None: stand-ins have no dumps, so no erosion). Returns (runs, open_results)."""
    from coldspray.analysis import erosion as er
    runs, store = [], {}

    def fake_run(s, out, **kw):
        runs.extend(v for v in s.velocities if (str(out), v) not in store)
        for v in s.velocities:
            store[(str(out), v)] = v
        (out / "study.h5").parent.mkdir(parents=True, exist_ok=True)
        (out / "study.h5").write_text("")

    def fake_open(folder):
        cases = [SimpleNamespace(velocity=v, status="ok", frames=[]) for (f, v) in store if f == str(folder)]
        return SimpleNamespace(cases=cases, folder=Path(folder), study=study)

    def fake_erosion(case, folder, s, bond_outcomes=None):
        if erodes_from is None:
            return None
        return SimpleNamespace(pair_eroding=lambda: {("Cu-OFHC", "Cu-OFHC"): case.velocity >= erodes_from})

    monkeypatch.setattr(api, "run_study", fake_run)
    monkeypatch.setattr(api, "open_results", fake_open)
    monkeypatch.setattr(ab, "outcomes", lambda case, s, folder=None: [
        ab.BondOutcome("1", "Cu-OFHC", "Cu-OFHC", case.velocity >= bonds_from, 1.0, 1, 1, 0.0)])
    monkeypatch.setattr(er, "case_erosion", fake_erosion)
    return runs, fake_open


def test_critical_bisects_to_a_known_threshold(tmp_path, monkeypatch):
    """api.critical on stand-in runs whose particle bonds from exactly 537 m/s."""
    study = parse_study(CU.replace("[300.0, 700.0]", "[300.0, 500.0, 900.0]") + BOND, source="cu.toml")
    runs, _ = stand_in_runs(monkeypatch, study, bonds_from=537.0)
    result = api.critical(study, tmp_path / "res", tol=10.0, progress=False)
    v = result["Cu-OFHC"]["Cu-OFHC"]
    assert 537.0 <= v <= 547.0
    first = list(runs)
    assert first[:3] == [300.0, 500.0, 900.0] and len(first) <= 3 + 7
    import json
    summary = json.loads((tmp_path / "res" / "summary.json").read_text())
    assert summary["critical_velocity"] == result
    assert summary["windows"]["simulation"]["Cu-OFHC"]["Cu-OFHC"]["v_cr"] == v
    assert summary["windows"]["schmidt"]["Cu-OFHC"]["v_cr"] == pytest.approx(489.9, abs=0.1)
    assert summary["bond_outcomes"]["300"]["1"]["outcome"] == "rebounded"
    assert summary["bond_outcomes"]["900"]["1"]["outcome"] == "bonded"
    # resumable: a second call runs nothing new
    runs.clear()
    assert api.critical(study, tmp_path / "res", tol=10.0, progress=False) == result
    assert runs == []


def test_critical_bisects_the_erosion_velocity_in_the_same_runs(tmp_path, monkeypatch, capsys):
    """api.critical on stand-in runs whose particle bonds from 537 m/s and whose target erodes
    from exactly 873 m/s: both brackets are bisected to --tol, the erosion one into summary.json's
    `erosion_velocity` and `erosion_bracket`, and the CLI prints it with its bracket."""
    study = parse_study(CU.replace("[300.0, 700.0]", "[300.0, 500.0, 1100.0]") + BOND, source="cu.toml")
    runs, fake_open = stand_in_runs(monkeypatch, study, bonds_from=537.0, erodes_from=873.0)
    result = api.critical(study, tmp_path / "res", tol=10.0, progress=False)
    assert 537.0 <= result["Cu-OFHC"]["Cu-OFHC"] <= 547.0
    summary = json.loads((tmp_path / "res" / "summary.json").read_text())
    v_er = summary["erosion_velocity"]["Cu-OFHC"]["Cu-OFHC"]
    lo, hi = summary["erosion_bracket"]["Cu-OFHC"]["Cu-OFHC"]
    assert hi == v_er and 873.0 <= v_er <= 883.0 and v_er - 10.0 <= lo < 873.0
    assert summary["windows"]["simulation"]["Cu-OFHC"]["Cu-OFHC"]["v_er"] == v_er
    assert lo in runs and v_er in runs  # the erosion bracket's ends were run, not interpolated
    # resumable: a second call runs nothing new
    runs.clear()
    api.critical(study, tmp_path / "res", tol=10.0, progress=False)
    assert runs == []
    from coldspray.cli import _print_erosion_velocity
    _print_erosion_velocity(fake_open(tmp_path / "res"), study, from_summary=True)
    assert f"erosion velocity: Cu-OFHC on Cu-OFHC: {v_er:g} m/s (bracket {lo:g}-{v_er:g} m/s" in capsys.readouterr().out


def test_critical_no_erosion_refines_only_the_critical_bracket(tmp_path, monkeypatch, capsys):
    """`coldspray critical --no-erosion` on the stand-ins of the test above: only v_cr is bisected
    (500-1100 m/s, so 800 m/s is its first step); the erosion bracket stays at what those runs
    give (800-1100 m/s), summary.json holds it and the CLI prints it."""
    text = CU.replace("[300.0, 700.0]", "[300.0, 500.0, 1100.0]") + BOND
    (tmp_path / "cu.toml").write_text(text)
    study = parse_study(text, source="cu.toml")
    runs, _ = stand_in_runs(monkeypatch, study, bonds_from=537.0, erodes_from=873.0)
    assert main(["critical", str(tmp_path / "cu.toml"), "--out", str(tmp_path / "res"), "--tol", "10",
                 "--no-erosion", "--quiet"]) == 0
    assert 800.0 in runs and not any(800.0 < v < 1100.0 for v in runs)  # no erosion bisection
    summary = json.loads((tmp_path / "res" / "summary.json").read_text())
    assert 537.0 <= summary["critical_velocity"]["Cu-OFHC"]["Cu-OFHC"] <= 547.0
    lo, hi = summary["erosion_bracket"]["Cu-OFHC"]["Cu-OFHC"]
    assert (lo, hi) == (800.0, 1100.0)
    assert "erosion velocity: Cu-OFHC on Cu-OFHC: 1100 m/s (bracket 800-1100 m/s" in capsys.readouterr().out


def test_erosion_bracket_rules():
    from coldspray.analysis.erosion import erosion_bracket
    assert erosion_bracket({300: False, 700: False, 900: True, 1100: True}) == (700, 900)
    assert erosion_bracket({300: False, 700: True, 900: False, 1100: True}) == (300, 700)  # the lowest eroding
    lo, hi = erosion_bracket({300: True, 500: True})
    assert math.isnan(lo) and hi == 300
    lo, hi = erosion_bracket({300: False, 500: False})
    assert lo == 500 and math.isnan(hi)


def test_critical_needs_bonding():
    with pytest.raises(StudyError, match="needs \\[bonding\\] enabled"):
        api.critical(parse_study(CU, source="cu.toml"), "/nonexistent", progress=False)


@pytest.mark.lammps
@pytest.mark.skipif(plugin_dir() is None, reason="coldspray plugin not installed")
def test_a_real_impact_bonds_above_and_rebounds_below(tmp_path, capsys):
    """Cu on Cu, 2D, 8 per diameter, 12 ns: at 300 m/s the interface plastic strain stays below
    0.9 (no bond; 0.61 at the end time with the tangent hourglass control, 1.38 at 700 m/s), at
    700 m/s it passes it and the bonds hold; `coldspray critical` then bisects
    the bracket to 50 m/s with real runs, and a second call computes nothing new."""
    path = tmp_path / "cu.toml"
    path.write_text(CU + BOND)
    study = coldspray.load_study(path)
    coldspray.run_study(study, tmp_path / "res", jobs=2, progress=False)
    res = coldspray.open_results(tmp_path / "res")
    slow, fast = res.bond_outcome(300.0)[0], res.bond_outcome(700.0)[0]
    assert slow.state == "rebounded" and slow.bonds == 0
    assert fast.state == "bonded" and fast.bonds > 0 and 0.0 < fast.area_fraction <= 1.0
    # 2D: each bond's area is l0 = 1 um per metre of depth, G_c 1000 J/m^2
    assert fast.bond_capacity == pytest.approx(fast.bonds * 1000.0 * 1e-6)
    assert fast.capacity_ratio < 1.0
    # the rule's velocity is the attached body's (the splat: most of the SPH particles), read from
    # the last dump; the centre of mass's is the thermo's, the mean over all of them (equal masses)
    last = read_frame(tmp_path / "res" / "v0700" / res.case(700.0).frames[-1][3])
    mine = last["type"] == 1
    assert 0.5 < fast.attached_fraction <= 1.0
    assert fast.centre_velocity == pytest.approx(float(np.mean(last["v"][mine][:, 1])), abs=0.01 * 700.0)
    # where the bonds sit: the dump's per-SPH-particle counts add up to the thermo's IFBONDS, and
    # the bonded zone lies within the splat (lateral distance at most its spread, ~2 R0 here)
    ring, none = res.bond_ring(700.0)["1"], res.bond_ring(300.0)["1"]
    assert 0 < ring.holders <= fast.bonds and 0.0 <= ring.inner <= ring.outer < 3.0
    last = read_frame(tmp_path / "res" / "v0700" / res.case(700.0).frames[-1][3])
    assert float(last["bonds"][last["type"] == 1].sum()) == pytest.approx(fast.bonds)
    assert none.holders == 0 and none.inner != none.inner
    # the bonded floor under the held particle is found; at this short end time the crater floor
    # still moves down (measured -62 m/s) and the holders press into it (-83 m/s): the held
    # interface does not open by more than the rebound rule's 2 % of the impact speed
    assert ring.floor_velocity < 0.0 and ring.holder_velocity < 0.0
    assert ring.opening_velocity < 0.02 * 700.0
    for v in (300.0, 700.0):
        e = res.energies(v)
        assert res.energy_balance_error(v) < 0.005  # ETOTAL with ALLBE + ALLBD closes
        assert "ALLBE" in e and "ALLBD" in e
    assert main(["critical", str(path), "--out", str(tmp_path / "res"), "--tol", "50", "--quiet"]) == 0
    out = capsys.readouterr().out
    m = re.search(r"critical velocity: Cu-OFHC on Cu-OFHC: ([0-9.]+) m/s", out)
    assert m, out
    v = float(m.group(1))
    assert 300.0 < v <= 700.0
    assert re.search(r"erosion velocity: Cu-OFHC on Cu-OFHC: (above )?[0-9.]+ m/s", out), out
    extra = sorted((tmp_path / "res" / "critical").glob("v*"))
    assert 1 <= len(extra) <= 4
    below = [float(p.name[1:]) for p in extra if float(p.name[1:]) < v]
    if below:  # the bracket [highest rebounded, v] is at most 50 m/s wide
        assert v - max(below) <= 50.0
    assert main(["critical", str(path), "--out", str(tmp_path / "res"), "--tol", "50", "--quiet"]) == 0
    assert sorted((tmp_path / "res" / "critical").glob("v*")) == extra
    assert main(["interface", str(tmp_path / "res")]) == 0
    out = capsys.readouterr().out
    assert "bonded" in out and "ring r/R0 [1]" in out
    assert re.search(r"^\s+700 .* bonded .* {0}-{1}".format(f"{ring.inner:6.2f}", f"{ring.outer:<6.2f}".strip()),
                     out, re.M), out
    # a later `coldspray analyse` rewrites summary.json but keeps what critical found
    assert main(["analyse", str(tmp_path / "res")]) == 0
    summary = json.loads((tmp_path / "res" / "summary.json").read_text())
    assert summary["critical_velocity"]["Cu-OFHC"]["Cu-OFHC"] == pytest.approx(v)
    assert summary["windows"]["simulation"]["Cu-OFHC"]["Cu-OFHC"]["v_cr"] == pytest.approx(v)
    held = summary["bond_outcomes"]["700"]["1"]
    assert held["outcome"] == "bonded" and held["separation_energy_over_bond_capacity"] < 1.0
    assert summary["bond_outcomes"]["300"]["1"]["separation_energy_over_bond_capacity"] in (None, 0.0)
    # the bonded ring travels into summary.json and the report as `coldspray interface` prints it
    assert held["bond_holders"] == ring.holders
    assert held["bonded_ring_inner_r_over_R0"] == pytest.approx(ring.inner)
    assert held["bonded_ring_outer_r_over_R0"] == pytest.approx(ring.outer)
    assert held["bonded_floor_velocity"] == pytest.approx(ring.floor_velocity)
    assert held["attached_velocity"] == pytest.approx(fast.final_velocity)
    assert held["centre_of_mass_velocity"] == pytest.approx(fast.centre_velocity)
    assert held["attached_fraction"] == pytest.approx(fast.attached_fraction)
    assert held["bond_holders_velocity"] == pytest.approx(ring.holder_velocity)
    loose = summary["bond_outcomes"]["300"]["1"]
    assert loose["bond_holders"] == 0 and loose["bonded_ring_inner_r_over_R0"] is None
    assert main(["report", str(tmp_path / "res")]) == 0
    page = (tmp_path / "res" / "report.html").read_text()
    assert "Bond outcome per particle" in page and "bonded area fraction [1]" in page
    assert "bonded ring r/R0 [1]" in page and f"{ring.inner:.2f}-{ring.outer:.2f}" in page
    assert "bonded floor / holders v [m/s]" in page and ab.floor_text(ring) in page


def _frame(ids, types, x, v, bonds):
    return {"id": np.asarray(ids), "type": np.asarray(types), "x": np.asarray(x, dtype=float),
            "v": np.asarray(v, dtype=float), "bonds": np.asarray(bonds, dtype=float)}


def test_the_bonded_floor_is_the_target_material_bonded_next_to_the_holders():
    """2D, spacing 1 um: particle (type 1) holders at y = 0.5 um move up at 4 m/s; the substrate
    (type 2) particles bonded right under them move up at 3 m/s (the floor springing back), a
    bonded substrate particle 5 spacings away (another particle's bond) at -20 m/s does not count,
    nor does an unbonded one next to them: the interface opens at 1 m/s."""
    l0 = 1e-6
    x0 = [[0.0, 1e-6, 0.0], [1e-6, 1e-6, 0.0], [0.0, 0.0, 0.0], [1e-6, 0.0, 0.0], [6e-6, 0.0, 0.0],
          [0.5e-6, -0.2e-6, 0.0]]
    types, ids = [1, 1, 2, 2, 2, 2], [1, 2, 3, 4, 5, 6]
    x1 = [[0.0, 0.5e-6, 0.0], [1e-6, 0.5e-6, 0.0], [0.0, -0.4e-6, 0.0], [1e-6, -0.4e-6, 0.0],
          [6e-6, -0.4e-6, 0.0], [0.5e-6, -0.6e-6, 0.0]]
    v1 = [[0, 4.0, 0], [0, 4.0, 0], [0, 3.0, 0], [0, 3.0, 0], [0, -20.0, 0], [0, -50.0, 0]]
    first = _frame(ids, types, x0, np.zeros((6, 3)), np.zeros(6))
    last = _frame(ids, types, x1, v1, [1, 1, 1, 1, 1, 0])
    ring = ab.bond_ring(first, last, 1, 2, spacing=l0)
    assert ring.holders == 2
    assert ring.holder_velocity == pytest.approx(4.0) and ring.floor_velocity == pytest.approx(3.0)
    assert ring.opening_velocity == pytest.approx(1.0) and ab.floor_text(ring) == "+3.0 / +4.0"
    # without the spacing (or without velocity columns) only the ring is known
    bare = ab.bond_ring(first, last, 1, 2)
    assert bare.holders == 2 and bare.floor_velocity != bare.floor_velocity and ab.floor_text(bare) == "-"


def test_an_open_bracket_says_which_field_to_extend():
    low = ab.describe_critical(700.0, [700.0, 900.0])
    assert low.startswith("at most 700 m/s") and "open low" in low
    assert "add a lower speed to the study's `velocities`" in low
    high = ab.describe_critical(math.nan, [300.0, 500.0])
    assert high.startswith("above 500 m/s") and "open high" in high and "`velocities`" in high
    assert ab.describe_critical(537.5, [300.0, 900.0]) == "537.5 m/s"
    # a torn speed between two held ones (the Al-on-Al outcome runs: 900 B, 1000 -, 1050 B): said
    bumpy = {700.0: False, 900.0: True, 1000.0: False, 1050.0: True, 1100.0: True}
    assert ab.critical_bracket(bumpy) == (1000.0, 1050.0)
    text = ab.describe_critical(1050.0, [700.0, 900.0, 1000.0, 1100.0], bumpy)
    assert text.startswith("1050 m/s (900 m/s also stays bonded, but 1000 m/s above it does not")
    assert ab.describe_critical(1050.0, [700.0, 1100.0], {700.0: False, 1050.0: True, 1100.0: True}) == "1050 m/s"
    # slower speeds bond, the fastest tears loose: not "no studied speed bonds"
    torn = ab.describe_critical(math.nan, [450.0, 750.0], {450.0: False, 543.75: True, 600.0: True, 750.0: False})
    assert torn.startswith("none: 543.75, 600 m/s stay bonded but the fastest speed run, 750 m/s, does not")
    assert "no studied speed bonds" not in torn
    assert ab.describe_critical(math.nan, [300.0, 500.0], {300.0: False, 500.0: False}).startswith("above 500 m/s")


@pytest.mark.lammps
@pytest.mark.skipif(plugin_dir() is None, reason="coldspray plugin not installed")
def test_critical_cli_says_the_bracket_is_open_low_when_the_slowest_speed_bonds(tmp_path, capsys):
    """Cu on Cu at 700 m/s alone (it bonds, as in the test above): nothing rebounds below it, so
    `coldspray critical` runs no bisection and says the bracket is open low and what to add."""
    path = tmp_path / "cu.toml"
    path.write_text(CU.replace("[300.0, 700.0]", "[700.0]") + BOND)
    assert main(["critical", str(path), "--out", str(tmp_path / "res"), "--tol", "50", "--quiet"]) == 0
    out = capsys.readouterr().out
    line = next(x for x in out.splitlines() if x.startswith("critical velocity: Cu-OFHC on Cu-OFHC: "))
    assert line.startswith("critical velocity: Cu-OFHC on Cu-OFHC: at most 700 m/s"), line
    assert "open low" in line and "add a lower speed to the study's `velocities`" in line
    assert not (tmp_path / "res" / "critical").exists()  # no bisection: there is no rebounding speed


def _end_case(study, velocity, end_v, bonds, pairs):
    """A finished case of `study` at `velocity` [m/s] whose particles end with vertical velocity
    end_v[label] [m/s] and hold bonds[label] bonds of pairs[label] contact pairs."""
    from coldspray.workflow.store import CaseData
    one = np.array([0.0, 1e-9])
    vel = {lab: np.array([[0.0, 0.0, -velocity], [0.0, 0.0, v]])[:, -study.dimension:]
           for lab, v in end_v.items()}
    iface = {f"p{lab}": {"IFBONDS": np.array([0.0, bonds[lab]]), "IFPAIRS": np.array([0.0, pairs[lab]])}
             for lab in end_v}
    return CaseData(velocity=velocity, status="ok", cause="", wall_time=1.0, steps=2, end_time=1e-9,
                    time=one, step=np.array([0, 1]), dt=one, energy={}, energy_notes={}, velocity_of=vel,
                    centre_of={}, frames=[], interface=iface)


def test_a_particle_stays_bonded_only_if_its_bonds_can_stop_it():
    """Cu 12 um on Cu, 3D, 20 bonds of G_c 3.58 J/m^2 over l0^2 = (1.5 um)^2 each: a capacity of
    20 x 3.58 x 2.25e-12 = 1.61e-10 J stops a sphere of 8960 x pi/6 x (12 um)^3 = 8.11e-12 kg
    moving away at up to sqrt(2 x 1.61e-10 / 8.11e-12) = 6.3 m/s, below the rebound rule's 2 % of
    600 m/s (12 m/s): between the two only the bonds' capacity decides."""
    from coldspray.workflow.bonding import pair_bond
    study = coldspray.load_study("cu-cu-12um-bond")
    assert study.spacing == pytest.approx(1.5e-6)
    m = study.materials["Cu-OFHC"].density * math.pi / 6.0 * 12e-6 ** 3
    gc = pair_bond(study.bonding, "Cu-OFHC", "Cu-OFHC").fracture_energy
    cap = 20 * gc * 1.5e-6 ** 2
    v_hold = math.sqrt(2.0 * cap / m)
    assert 1.0 < v_hold < 12.0  # well below the 2 % rule, so the capacity test is the one tried
    for v_end, state in ((0.9 * v_hold, "bonded"), (1.1 * v_hold, "rebounded"), (-3.0, "bonded")):
        o, = ab.outcomes(_end_case(study, 600.0, {"1": v_end}, {"1": 20}, {"1": 40}), study)
        assert o.state == state, (v_end, o)
        assert o.bond_capacity == pytest.approx(cap)
        assert o.separation_energy == pytest.approx(0.5 * m * max(v_end, 0.0) ** 2)
        assert o.area_fraction == pytest.approx(0.5)
    o, = ab.outcomes(_end_case(study, 600.0, {"1": 1.0}, {"1": 0}, {"1": 40}), study)
    assert o.state == "rebounded" and o.capacity_ratio == math.inf
    o, = ab.outcomes(_end_case(study, 600.0, {"1": 13.0}, {"1": 1e6}, {"1": 1e6}), study)
    assert o.state == "rebounded" and o.capacity_ratio < 1.0  # the 2 % rule still applies


def test_jetted_fragments_do_not_pull_a_bonded_splat_off():
    """Cu 12 um on Cu, 20 bonds: a particle whose centre of mass rises at 10 m/s (above the 6.3
    m/s its bonds can stop) because a fifth of it flies off as fragments, while its attached
    body, 0.8 of it, moves up at 0.5 m/s, stays bonded: the separation energy is the attached
    body's, 1/2 (0.8 m) 0.5^2. The same body rising at 10 m/s does not stay."""
    study = coldspray.load_study("cu-cu-12um-bond")
    m = study.materials["Cu-OFHC"].density * math.pi / 6.0 * 12e-6 ** 3
    case = _end_case(study, 750.0, {"1": 10.0}, {"1": 20}, {"1": 40})
    o, = ab.outcomes(case, study)  # no dumps: the centre of mass stands in
    assert o.state == "rebounded" and o.attached_fraction == 1.0 and o.final_velocity == 10.0
    o, = ab.outcomes(case, study, bodies={"1": (0.8, 0.5)})
    assert o.state == "bonded" and o.final_velocity == 0.5 and o.centre_velocity == 10.0
    assert o.separation_energy == pytest.approx(0.5 * 0.8 * m * 0.25)
    o, = ab.outcomes(case, study, bodies={"1": (0.8, 10.0)})
    assert o.state == "rebounded" and o.separation_energy == pytest.approx(0.5 * 0.8 * m * 100.0)


def test_the_attached_body_is_the_largest_cluster_of_the_particle():
    """2D, spacing 1.5 um (cu-cu-12um-bond's): a 3 x 2 block of the particle (type 1) at rest
    and two fragments 10 spacings away at +100 m/s give an attached share of 6/8 at 0 m/s; the
    substrate (type 2) moving at -5 m/s is not the particle's."""
    study = coldspray.load_study("cu-cu-12um-bond")
    l0 = study.spacing
    block = [[i * l0, j * l0, 0.0] for i in range(3) for j in range(2)]
    frags = [[20 * l0, 10 * l0, 0.0], [20 * l0, 11 * l0, 0.0]]
    sub = [[i * l0, -l0, 0.0] for i in range(3)]
    x = np.array(block + frags + sub)
    v = np.zeros_like(x)
    v[6:8, 2] = 100.0
    v[8:, 2] = -5.0
    types = np.array([1] * 8 + [2] * 3)
    frame = {"id": np.arange(1, 12), "type": types, "x": x, "v": v}
    (frac, vel), = ab.frame_bodies(frame, study).values()
    assert frac == pytest.approx(6 / 8) and vel == pytest.approx(0.0)


def test_the_separation_speed_is_taken_against_the_particle_it_landed_on():
    """seed-3d: an Al particle above a Ti particle that both move up at 10 m/s is not separating
    from it (no separation energy), one that moves up alone is."""
    study = coldspray.load_study("seed-3d")
    from coldspray.analysis.interface import target_bodies
    below = target_bodies(study)
    al = next(p.label for p in study.particles if below[p.label] != "substrate")
    ti = below[al]
    speeds = {p.label: 0.0 for p in study.particles}
    bonds = {p.label: 5 for p in study.particles}
    together = ab.outcomes(_end_case(study, 700.0, {**speeds, al: 10.0, ti: 10.0}, bonds, bonds), study)
    alone = ab.outcomes(_end_case(study, 700.0, {**speeds, al: 10.0}, bonds, bonds), study)
    pick = {o.label: o for o in together}
    assert pick[al].separation_energy == 0.0 and pick[al].state == "bonded"
    m = study.materials[pick[al].material].density * math.pi / 6.0 * next(
        p.diameter for p in study.particles if p.label == al) ** 3
    assert {o.label: o for o in alone}[al].separation_energy == pytest.approx(0.5 * m * 100.0)
