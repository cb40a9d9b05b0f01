# SPDX-License-Identifier: GPL-2.0-or-later
"""The workflow on the coldspray engine (the plugin that `pip install` builds): decks, runs,
every energy channel in study.h5, temperature in the dumps."""
import numpy as np
import pytest

from conftest import disc_study_text, elastic_study_text, load_bench
from coldspray.workflow.config import parse_study
from coldspray.workflow.lammps_env import plugin_dir
from coldspray.workflow.sweep import run_study
from coldspray.workflow.thermo import read_log

pytestmark = [pytest.mark.lammps,
              pytest.mark.skipif(plugin_dir() is None, reason="coldspray plugin not installed")]


def coldspray(text: str, friction: float = 0.0) -> str:
    text = text.replace('engine = "stock"', 'engine = "coldspray"')
    return text + f"\n[contact]\nfriction = {friction}\n"


def test_elastic_impact_conserves_energy_on_the_plugin(tmp_path):
    study = parse_study(coldspray(elastic_study_text()), source="e.toml")
    (case,) = run_study(study, tmp_path / "out", progress=False)
    assert case.status == "ok", case.cause
    e = case.energy["total"]
    assert case.energy_error < 0.005
    assert np.max(np.abs(e["ALLPD"])) == 0.0  # 20 GPa yield stress: no plasticity
    assert np.max(e["ALLSE"]) > 0.0 and np.max(e["ALLCE"]) > 0.0  # the impact loads both
    # every channel is the plugin's own thermo column (case_from_table would fill in zeros
    # for a missing ALLFD or ALLVD, so the stored arrays alone prove nothing)
    table = read_log(tmp_path / "out" / "v0050" / "log.lammps")
    for ch in ("ALLKE", "ALLSE", "ALLPD", "ALLVD", "ALLAE", "ALLFD", "ALLDMD", "ALLCE", "ALLWK", "ETOTAL"):
        assert f"{ch}_total" in table, ch
    # artificial viscosity (q1 = 1) dissipates part of the impact: ALLVD grows and never gives
    # energy back
    ke0 = e["ALLKE"][0]
    assert e["ALLVD"][-1] > 0.01 * ke0
    assert np.all(np.diff(e["ALLVD"]) >= -1e-12 * ke0)
    assert np.max(np.abs(table["ALLFD_total"])) == 0.0  # no friction asked, none booked


PLASTIC = disc_study_text("ti-on-ti64", "Ti", "Ti6Al4V", "[400.0]", "15e-9", depth="8e-6",
                          rest="[numerics]\nparticles_per_diameter = 8\nchunk_steps = 25\nframes = 2\n")


@pytest.fixture(scope="module")
def friction_pair(tmp_path_factory):
    out = tmp_path_factory.mktemp("friction")
    runs = {}
    for mu in (0.0, 0.3):
        study = parse_study(PLASTIC + f"[contact]\nfriction = {mu}\n", source="p.toml")
        runs[mu] = (study, out / f"mu{mu}", run_study(study, out / f"mu{mu}", progress=False)[0])
    return runs


def test_friction_dissipates_only_when_asked(friction_pair):
    (_, _, no), (_, _, yes) = friction_pair[0.0], friction_pair[0.3]
    assert no.status == yes.status == "ok", (no.cause, yes.cause)
    # the plugin's own columns (not zeros filled in by the workflow)
    no_log = read_log(friction_pair[0.0][1] / "v0400" / "log.lammps")
    yes_log = read_log(friction_pair[0.3][1] / "v0400" / "log.lammps")
    assert np.max(np.abs(no_log["ALLFD_total"])) == 0.0
    fd = yes_log["ALLFD_total"]
    assert fd[-1] > 1e-3 * yes_log["ALLKE_total"][0]  # a measurable share of the impact energy
    # friction only dissipates: ALLFD is the friction work less what the stick springs hold, so it
    # falls only by the Verlet error of that stored energy (measured: 2.4e-12 J/m once, 4e-9 of ALLFD)
    assert np.all(np.diff(fd) >= -1e-6 * fd[-1])
    assert yes.energy_error < 0.02


def test_allie_is_one_sum_of_the_stored_channels_everywhere(friction_pair):
    """ALLIE = ALLSE + ALLPD + ALLVD + ALLAE + ALLDMD + ALLTW, by hand from the stored channels of
    the run with friction: it is the engine's own ALLIE channel, and ALLAE / ALLIE is the same in
    summary.json, `coldspray convergence`'s numbers and bench/numerical_dissipation.py. Friction
    (ALLFD) is a measurable share here, so counting it in ALLIE would show."""
    import json

    from coldspray.analysis.convergence import case_numbers
    from coldspray.cli import main
    from coldspray.workflow.store import Store
    _, out, _ = friction_pair[0.3]
    case = Store(out / "study.h5").read_case(400.0)
    e = case.energy["total"]
    allie = e["ALLSE"] + e["ALLPD"] + e["ALLVD"] + e["ALLAE"] + e["ALLDMD"] + e["ALLTW"]
    e0 = e["ALLKE"][0]
    np.testing.assert_allclose(e["ALLIE"], allie, rtol=1e-12, atol=1e-12 * e0)
    assert e["ALLFD"][-1] > 1e-3 * allie[-1] and e["ALLAE"][-1] > 1e-3 * allie[-1]
    ratio = e["ALLAE"][-1] / allie[-1]
    assert main(["analyse", str(out)]) == 0
    (entry,) = json.loads((out / "summary.json").read_text())["cases"]
    assert entry["ALLIE"] == pytest.approx(allie[-1], rel=1e-12)
    assert entry["ALLAE_over_ALLIE"] == pytest.approx(ratio, rel=1e-12)
    assert case_numbers(case)["ALLAE_over_ALLIE"] == pytest.approx(ratio, rel=1e-12)
    bench = load_bench("numerical_dissipation")
    (row,) = bench.rows_of(out)
    assert row["ae_ie"] == pytest.approx(ratio, rel=1e-12)
    # its restitution column is the particle's e of summary.json (from the same stored velocity)
    (particle,) = entry["particles"]
    assert row["e"] == pytest.approx(particle["restitution"], rel=1e-12)


def test_plastic_impact_heats_the_particle(friction_pair):
    from coldspray.analysis.particles import case_outcome
    study, out, case = friction_pair[0.3]
    outcome = case_outcome(case, out / "v0400", study.dimension)
    (p,) = outcome.particles
    assert p.peak_plastic_strain > 0.05
    assert p.peak_temperature > 298.0 + 10.0  # plastic work into heat (Taylor-Quinney 0.9)
    assert case.energy["total"]["ALLPD"][-1] > 0.0


def test_lmp_finds_the_plugin_through_the_entry_point(tmp_path):
    """The deck names no plugin path: the wheel's `lmp` launcher loads the styles through the
    lammps.plugins entry point that `pip install` registered."""
    import subprocess
    import sys
    from pathlib import Path

    from coldspray.workflow.deck import build_deck
    lmp = Path(sys.prefix) / "bin" / "lmp"
    if not lmp.exists():
        pytest.skip("no lmp launcher in this environment")
    deck = build_deck(parse_study(coldspray(elastic_study_text(end_time=2e-9)), source="e.toml"), 50.0)
    text = deck.render()
    assert "plugin load" not in text
    (tmp_path / "in.lammps").write_text(text)
    proc = subprocess.run([str(lmp), "-in", "in.lammps", "-screen", "none"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-1500:] + proc.stderr[-1500:]
    log = (tmp_path / "log.lammps").read_text()
    assert "coldspray: reached end time" in log and "Loaded 1 plugins from" in log


FAILING = disc_study_text("ti-on-ti64-fast", "Ti", "Ti6Al4V", "[1000.0]", "10e-9", depth="8e-6",
                          rest="[numerics]\nparticles_per_diameter = 8\nchunk_steps = 25\nframes = 2\n")


def test_failed_material_parts_of_the_numerical_channels(tmp_path):
    """ALLVDF and ALLAEF, the ALLVD and ALLAE held by failed SPH particles (D = 1), are parts of
    those channels: never larger than them, zero without failure, and not counted again in the
    balance (the stored channels still sum to ETOTAL)."""
    from coldspray.analysis.energy import channel_sum
    from coldspray.analysis.dumps import read_frame
    runs = {}
    for damage in ("true", "false"):
        study = parse_study(FAILING.replace("frames = 2\n", f"frames = 2\ndamage = {damage}\n"), source="f.toml")
        (case,) = run_study(study, tmp_path / damage, progress=False)
        assert case.status == "ok", case.cause
        runs[damage] = case
    e0 = runs["true"].energy["total"]["ALLKE"][0]
    for damage, case in runs.items():
        for g, e in case.energy.items():
            assert np.all(e["ALLVDF"] <= e["ALLVD"] + 1e-12 * e0), (damage, g)
            assert np.all(e["ALLAEF"] <= np.maximum(e["ALLAE"], 0.0) + 1e-12 * e0), (damage, g)
        np.testing.assert_allclose(channel_sum(case), case.energy["total"]["ETOTAL"], rtol=1e-9, atol=1e-9 * e0)
    # without damage nothing fails: the parts are zero while the channels are not
    off = runs["false"].energy["total"]
    assert off["ALLVD"][-1] > 1e-3 * e0 and np.max(np.abs(off["ALLVDF"])) == 0.0
    # with damage, SPH particles fail at 1000 m/s and hold a measurable part of ALLVD
    frame = read_frame(sorted((tmp_path / "true" / "v1000").glob("dump.*.lammpstrj"))[-1])
    assert np.count_nonzero(frame["c_dmg"] >= 1.0) > 0
    on = runs["true"].energy["total"]
    assert on["ALLVDF"][-1] > 0.1 * on["ALLVD"][-1]  # measured: 92 % (Ti at 1000 m/s, 8 per diameter)
    # summary.json carries the part beside the whole
    import json

    from coldspray.cli import main
    assert main(["analyse", str(tmp_path / "true")]) == 0
    (entry,) = json.loads((tmp_path / "true" / "summary.json").read_text())["cases"]
    assert entry["numerical_share_failed"] == pytest.approx((on["ALLVDF"][-1] + on["ALLAEF"][-1]) / e0, rel=1e-12)
    assert entry["numerical_share_failed"] < entry["numerical_share"]
    # and `coldspray convergence` reads the same number
    from coldspray.analysis.convergence import case_numbers
    assert case_numbers(runs["true"])["numerical_share_failed"] == pytest.approx(entry["numerical_share_failed"],
                                                                                 rel=1e-12)


@pytest.mark.slow
def test_shipped_seed_2d_runs_to_the_end_at_1100_ms(tmp_path):
    """The default study at its fastest impact, as `make demo` runs it: to 50 ns, energy closed
    within 1 %, every particle accounted for, and nothing left flying in the substrate (on the
    old 60 x 20 um block, damage from reflected waves left 0.26 J/m there)."""
    from coldspray import lammps_inputs
    from coldspray.workflow.config import load_study
    study = load_study(lammps_inputs.studies()["seed-2d"]).with_velocities([1100])
    (case,) = run_study(study, tmp_path / "out", progress=False)
    assert case.status == "ok", case.cause
    assert case.time[-1] >= study.end_time
    assert case.energy_error < 0.01
    e = case.energy
    assert e["substrate"]["ALLKE"][-1] < 0.05 * e["total"]["ALLKE"][0]
    assert min(e["total"]["ALLSE"]) >= 0.0


def test_grown_supports_get_the_skin_the_plugin_needs(tmp_path):
    """Partners are kept by atom tag, so the decks use a skin of h/4; with a grown support
    (support_growth g) the deck keeps the skin of (g - 1) h + 0.01 h it once needed (new partners
    came from a list built with the old radii; the plugin now searches them among its ghosts:
    ColdsprayEngine.skin_fraction says why the skin stays), and supportgrowth 1.5 runs through
    reference updates with no partner missing."""
    import subprocess
    import sys
    from pathlib import Path

    from coldspray.workflow.deck import build_deck
    lmp = Path(sys.prefix) / "bin" / "lmp"
    if not lmp.exists():
        pytest.skip("no lmp launcher in this environment")
    text = PLASTIC.replace("[numerics]\n", "[numerics]\nsupport_growth = 1.5\nreference_update = 0.05\n")
    study = parse_study(text + "[contact]\nfriction = 0.3\n", source="g.toml")
    deck = build_deck(study, 400.0).render()
    assert "neighbor        $(0.51*v_h) bin" in deck
    # f_integ[3]: reference updates so far, f_integ[5]: partners missing at builds, summed
    deck += '\nprint "UPDATES $(f_integ[3]) MISSING $(f_integ[5]) ETOTAL $(v_et_total) KE0 $(v_v0)"\n'
    (tmp_path / "in.lammps").write_text(deck)
    proc = subprocess.run([str(lmp), "-in", "in.lammps", "-screen", "none"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-1500:] + proc.stderr[-1500:]
    line = [x for x in (tmp_path / "log.lammps").read_text().splitlines() if x.startswith("UPDATES")][-1]
    updates, missing = float(line.split()[1]), float(line.split()[3])
    assert updates >= 1, "no reference update happened: the growth was not exercised"
    assert missing == 0


def test_damage_scope_keeps_the_powder_or_the_substrate_undamaged(tmp_path):
    """numerics.damage_scope: "substrate" leaves the powder particle without JC damage (no SPH
    particle of it fails at 1000 m/s, where 92 % of the Ti disc's ALLVD is in failed material with
    damage everywhere), "powder" the substrate; the deck says which body has no damage."""
    from coldspray.analysis.dumps import read_frame
    failed = {}
    for scope in ("substrate", "powder"):
        text = FAILING.replace("frames = 2\n", f'frames = 2\ndamage_scope = "{scope}"\n')
        study = parse_study(text, source="s.toml")
        (case,) = run_study(study, tmp_path / scope, progress=False)
        assert case.status == "ok", case.cause
        assert case.energy_error < 0.01
        deck = (tmp_path / scope / "v1000" / "in.lammps").read_text()
        assert f"# no JC damage (numerics.damage_scope = {scope})" in deck
        frame = read_frame(sorted((tmp_path / scope / "v1000").glob("dump.*.lammpstrj"))[-1])
        dmg, typ = frame["c_dmg"], frame["type"]
        failed[scope] = {"particle": int(np.count_nonzero(dmg[typ == 1] >= 1.0)),
                         "substrate": int(np.count_nonzero(dmg[typ == 2] >= 1.0)),
                         "particle_damage": float(np.max(dmg[typ == 1])),
                         "substrate_damage": float(np.max(dmg[typ == 2]))}
    assert failed["substrate"]["particle_damage"] == 0.0 and failed["substrate"]["substrate_damage"] > 0.0
    assert failed["powder"]["substrate_damage"] == 0.0 and failed["powder"]["particle"] > 0


def test_nonlocal_damage_closes_the_balance_and_books_the_release(tmp_path):
    """numerics.damage_width: D grows by the kernel average of the local increments (the deck's
    dmgpasses), applied after the step's stress; a particle that fails there releases its elastic
    energy into ALLDMD, and the energy balance holds as with the local law."""
    from coldspray.analysis.dumps import read_frame
    text = FAILING.replace("frames = 2\n", "frames = 2\ndamage_width = 1.5e-6\n")
    study = parse_study(text, source="n.toml")
    (case,) = run_study(study, tmp_path, progress=False)
    assert case.status == "ok", case.cause
    deck = (tmp_path / "v1000" / "in.lammps").read_text()
    assert " dmgpasses 8 " in deck  # (1.5 um / (0.26 x 2.01 x 1 um))^2 = 8.2: 8 um at 8 per diameter
    e = case.energy["total"]
    assert case.energy_error < 0.01
    assert e["ALLDMD"][-1] > 0.0
    frame = read_frame(sorted((tmp_path / "v1000").glob("dump.*.lammpstrj"))[-1])
    assert np.count_nonzero(frame["c_dmg"] >= 1.0) > 0
