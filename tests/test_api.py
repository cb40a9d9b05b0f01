# SPDX-License-Identifier: GPL-2.0-or-later
"""The Python API (coldspray/__init__.py): overrides are validated as the study file is, and a
run folder opens with its energies, partitions, R, window and per-particle outcomes."""
import dataclasses
import inspect

import numpy as np
import pytest

import coldspray
from coldspray import StudyError


def test_every_public_name_has_a_docstring():
    for name in coldspray.__all__:
        obj = getattr(coldspray, name)
        if isinstance(obj, str):  # __version__, DEFAULT_STUDY: described in the package docstring
            assert name in coldspray.__doc__, name
            continue
        assert inspect.getdoc(obj), name
        if inspect.isclass(obj):
            fields = {f.name for f in dataclasses.fields(obj)} if dataclasses.is_dataclass(obj) else set()
            for attr, member in vars(obj).items():
                if attr in fields:  # a dataclass field: described in the class docstring
                    assert attr in obj.__doc__, f"{name}.{attr}"
                elif not attr.startswith("_"):
                    doc = member.fget.__doc__ if isinstance(member, property) else member.__doc__
                    assert doc, f"{name}.{attr}"


def test_load_study_by_name_and_with_overrides():
    study = coldspray.load_study("seed-2d", velocities=[500, 700.5],
                                 numerics={"particles_per_diameter": 12, "q1": 0.5})
    assert study.velocities == (500.0, 700.5)
    assert study.numerics.particles_per_diameter == 12 and study.numerics.q1 == 0.5
    assert "overridden" in study.text  # the stored config says what was changed
    base = coldspray.load_study("seed-2d")
    assert study.digest() != base.digest()
    assert coldspray.with_numerics(base, q1=1.0).digest() == base.digest()  # same value, same run


@pytest.mark.parametrize("kwargs,field,message", [
    ({"velocities": [5000]}, "velocities", "out of range; allowed: >= 10 and <= 3000 m/s"),
    ({"velocities": []}, "velocities", "at least one velocity"),
    ({"numerics": {"particles_per_diameter": 2}}, "numerics.particles_per_diameter", "out of range"),
    ({"numerics": {"q1": "high"}}, "numerics.q1", "must be a number"),
    ({"numerics": {"particles_per_diamter": 12}}, "numerics.particles_per_diamter",
     "did you mean 'particles_per_diameter'"),
])
def test_bad_overrides_are_refused_with_the_field_named(kwargs, field, message):
    with pytest.raises(StudyError, match=message) as info:
        coldspray.load_study("seed-2d", **kwargs)
    assert info.value.field == field


def test_unknown_study_lists_the_shipped_ones():
    with pytest.raises(StudyError, match="seed-2d") as info:
        coldspray.load_study("seed-9d")
    assert "shipped" in str(info.value)


def test_run_study_refuses_bad_process_counts_before_running(tmp_path):
    study = coldspray.load_study("seed-2d", velocities=[500])
    for kwargs, field in (({"jobs": -1}, "--jobs"), ({"np": 0}, "--np"), ({"partitions": -2}, "--partitions")):
        with pytest.raises(StudyError) as info:
            coldspray.run_study(study, tmp_path / "out", progress=False, **kwargs)
        assert info.value.field == field
    assert not (tmp_path / "out").exists()


def test_deck_of_one_case(tmp_path):
    study = coldspray.load_study("seed-2d")
    text = coldspray.build_deck(study, 700).render()
    path = coldspray.write_deck(study, 700, tmp_path / "in.lammps")
    assert path.read_text() == text and "700" in text


@pytest.mark.lammps
def test_open_results_of_a_run_folder(sweep_run):
    study, out, cases = sweep_run
    res = coldspray.open_results(out)
    assert res.velocities == [20.0, 50.0, 80.0] and res.name == study.name
    assert res.energy_unit == "J/m" and res.dimension == 2
    assert set(res.groups(50)) >= {"substrate", "total"}
    e, t = res.energies(50), res.time(50)
    assert len(t) == len(e["ALLKE"]) > 2 and t[-1] >= study.end_time * 0.99
    assert e["ALLKE"][0] > 0 and np.all(np.isfinite(e["ETOTAL"]))
    p = res.partition(50)
    assert p.group == "total" and p.ALLKE == pytest.approx(e["ALLKE"][-1])
    v, r = res.recovery()
    assert list(v) == res.velocities and np.all(r > 0)
    assert p.recovery == pytest.approx(r[1])
    w = res.window()
    assert w.describe() and w.rise == 0.5
    assert res.energy_balance_error(50) < study.numerics.energy_tolerance
    outcome = res.outcome(50)
    assert outcome is not None and len(outcome.particles) == 1
    with pytest.raises(KeyError, match="cases: 20, 50, 80"):
        res.case(60)
    assert coldspray.open_results(out / "study.h5").velocities == res.velocities


def test_with_numerics_finds_a_commented_table_header():
    from coldspray.workflow.config import parse_study
    base = coldspray.load_study("seed-2d")
    commented = parse_study(base.text.replace("[numerics]", "[numerics]  # resolution and numerics", 1),
                            source="c.toml")
    assert coldspray.with_numerics(commented, particles_per_diameter=15).numerics.particles_per_diameter == 15
    no_table = parse_study(base.text.split("[numerics]")[0], source="n.toml")
    assert coldspray.with_numerics(no_table, timestep_safety=0.05).numerics.timestep_safety == 0.05


def test_dry_run_writes_the_decks_and_estimates_each_case(tmp_path):
    study = coldspray.load_study("seed-2d", velocities=[500, 900])
    lines = []
    plan = coldspray.dry_run(study, tmp_path / "o", jobs=1, echo=lines.append)
    assert sorted(plan.decks) == [500.0, 900.0] and plan.done == () and plan.workers == 1
    for v, deck in plan.decks.items():
        assert deck == tmp_path / "o" / f"v{v:04.0f}" / "in.lammps"
        assert deck.read_text() == coldspray.build_deck(study, v).render()
        p = plan.plans[v]
        assert p.particles == plan.cost.particles
        assert abs(p.steps * p.dt - study.end_time) < p.dt  # steps to the end time at that step
    assert plan.plans[900.0].dt < plan.plans[500.0].dt  # CFL: h / (c + v)
    assert plan.text == "\n".join(lines) + "\n" and "2 case(s) valid, 2 to run" in plan.text
    assert not (tmp_path / "o" / "study.h5").exists()
    with pytest.raises(StudyError, match="above the limit of 100 particles"):
        coldspray.dry_run(study, tmp_path / "p", max_particles=100)
    assert not (tmp_path / "p").exists()


def test_jobscript_and_material_library_through_the_api(tmp_path):
    script = coldspray.jobscript("seed-2d", tmp_path / "o", np=4, scheduler="slurm", walltime="01:00:00")
    assert "#SBATCH --ntasks=4" in script and "#SBATCH --time=01:00:00" in script
    assert str(coldspray.study_path("seed-2d").resolve()) in script and "--np 4" in script
    with pytest.raises(StudyError, match="--np: value 0 is out of range"):
        coldspray.jobscript("seed-2d", np=0)
    ti = coldspray.material_library()["Ti6Al4V"]
    # lammps_inputs/materials.toml: 4.5 g/cm^3 (seed Table 1), read in SI as kg/m^3, with its source
    assert ti.density == pytest.approx(4500.0) and ti.sources["density"] == "seed Table 1"


def test_with_bonding_sets_the_threshold_in_the_deck_and_refuses_a_bad_value():
    from coldspray import api
    base = coldspray.load_study("cu-cu-12um-bond")
    new = api.with_bonding(base, strain_threshold=1.25)
    assert new.bonding.strain_threshold == 1.25 and new.velocities == base.velocities
    assert "bond_strain 1.25 " in coldspray.build_deck(new, 575.0).render()
    assert new.digest() != base.digest()  # a different run: a resumed folder must not mix them
    with pytest.raises(StudyError, match=r"bonding\.strain_threshold.*-1"):
        api.with_bonding(base, strain_threshold=-1.0)


def test_with_table_validates_substrate_and_contact_values_as_a_file_would():
    # bench/numerical_dissipation.py --set goes through with_table: a bad sensitivity value is
    # refused with the field named before anything runs, not passed on to LAMMPS
    from conftest import load_bench

    from coldspray import api
    base = coldspray.load_study("seed-2d", velocities=[700.0])
    new = api.with_table(base, "contact", friction=0.2)
    assert new.contact.friction == 0.2 and new.velocities == base.velocities
    with pytest.raises(StudyError, match=r"contact\.friction"):
        api.with_table(base, "contact", friction=-0.5)
    bench = load_bench("numerical_dissipation")
    assert bench.study_with("seed-2d", [900.0], 20e-9, ["timestep_safety=0.05"]).numerics.timestep_safety == 0.05
    with pytest.raises(SystemExit, match=r"--set timestep_safety=5: .*numerics\.timestep_safety.*allowed"):
        bench.study_with("seed-2d", [900.0], 20e-9, ["timestep_safety=5"])


@pytest.mark.lammps
def test_dry_run_scales_its_estimate_by_the_cases_finished_in_the_folder(tmp_path):
    """After a real case the estimate of the others is the plan times that case's real over
    planned wall time (this machine, as loaded, and the step that shrank), and it says so."""
    from conftest import elastic_study_text
    from coldspray.workflow import cost
    from coldspray.workflow.config import parse_study
    first = parse_study(elastic_study_text(end_time=10e-9), source="elastic-2d.toml")  # 50 m/s
    study = parse_study(elastic_study_text(end_time=10e-9).replace("velocities = [50.0]", "velocities = [50.0, 80.0]"),
                        source="elastic-2d.toml")
    coldspray.run_study(first, tmp_path / "o", progress=False)
    case = coldspray.open_results(tmp_path / "o").case(50.0)
    factor = case.wall_time / cost.case_plan(study, 50.0).wall_time
    plan = coldspray.dry_run(study, tmp_path / "o", jobs=1)
    assert plan.done == (50.0,) and sorted(plan.plans) == [80.0]
    assert plan.plans[80.0].wall_time == pytest.approx(cost.case_plan(study, 80.0).wall_time * factor)
    assert f"times {factor:.2f}, the median of real over planned wall time of the 1 case(s) already " \
           "finished in this folder" in plan.text


def test_dissipation_table_keeps_long_study_names_whole():
    # bench/numerical_dissipation.py's table used to cut the study column at 22 characters, so
    # copies such as "cu-cu-12um-bond-threshold-1.32" lost the part that told them apart
    from conftest import load_bench
    bench = load_bench("numerical_dissipation")
    row = dict(study="cu-cu-12um-bond-threshold-1.32", v=637.5, status="ok", vd=0.0296, ae=0.1769,
               ae_ie=0.2, pd=0.6704, fd=0.0898, balance=1.2e-4, r_end=0.01, r_mean=0.01, r_min=0.01,
               r_max=0.01, tmax=900.0, e=0.01, de=0.0)
    failed = dict(row, study="short", status="failed", cause="blow-up")
    head, rule, line, bad = bench.table([row, failed]).splitlines()
    assert line.startswith("cu-cu-12um-bond-threshold-1.32 ")
    assert bad.startswith("short ") and "FAILED: blow-up" in bad
    # the columns line up under the header however long the name
    assert head.index("v [m/s]") + len("v [m/s]") == line.index("638") + 3
