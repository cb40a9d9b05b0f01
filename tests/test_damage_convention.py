# SPDX-License-Identifier: GPL-2.0-or-later
"""The sign convention of the JC damage constant d3, per material, and the damage switches."""
import math

import pytest

from coldspray import lammps_inputs
from coldspray.workflow.config import parse_study
from coldspray.workflow.deck import build_deck
from coldspray.workflow.errors import StudyError
from coldspray.workflow.materials import load_library

SEED = lammps_inputs.path("studies/seed-2d.toml").read_text()


def failure_strain(m, eta):
    """JC85's bracket d1 + d2 exp(d3 eta), the form the engine uses."""
    return m.jc_d1 + m.jc_d2 * math.exp(m.jc_d3 * eta)


@pytest.mark.parametrize("name", ["Al", "Ti", "Ti6Al4V", "Cu-OFHC"])
def test_failure_strain_falls_with_triaxiality_for_every_library_metal(name):
    lib = load_library()
    if name not in lib:
        pytest.skip(f"{name} not in the library")
    m = lib[name]
    assert failure_strain(m, 1.0) < failure_strain(m, 0.0) < failure_strain(m, -1 / 3)


def test_table1_signs_are_kept_as_printed_beside_the_correction():
    lib = load_library()
    assert lib["Al"].jc_d3 == -1.142 and lib["Al"].printed["jc_d3"] == 1.142
    assert lib["Ti"].jc_d3 == -0.48 and lib["Ti"].printed["jc_d3"] == 0.48
    assert lib["Ti6Al4V"].jc_d3 == -0.5 and "jc_d3" not in lib["Ti6Al4V"].printed
    assert "Abaqus" in lib["Al"].notes["jc_d3"]


def _with_numerics(text, lines):
    return text.replace("[numerics]", "[numerics]\n" + lines, 1)


def test_as_printed_runs_table1_signs_and_changes_the_digest():
    base = parse_study(SEED)
    printed = parse_study(_with_numerics(SEED, 'damage_d3 = "as-printed"'))
    assert printed.materials["Al"].jc_d3 == 1.142
    assert printed.materials["Ti"].jc_d3 == 0.48
    assert printed.materials["Ti6Al4V"].jc_d3 == -0.5
    assert printed.digest() != base.digest()
    deck = build_deck(printed, 700.0).render()
    assert "variable        d3_Al          equal 1.142" in deck


def test_damage_off_writes_no_failure_constants():
    deck = build_deck(parse_study(_with_numerics(SEED, "damage = false")), 700.0).render()
    assert " d1 ${d1_" not in deck and "dcut" not in deck
    on = build_deck(parse_study(SEED), 700.0).render()
    assert " d1 ${d1_Al}" in on and "dcut ${dcut}" in on
    assert "variable        dcut     equal -0.3333333333" in on


def test_damage_cutoff_reaches_the_deck_and_is_range_checked():
    deck = build_deck(parse_study(_with_numerics(SEED, "damage_cutoff = -1000.0")), 700.0).render()
    assert "variable        dcut     equal -1000" in deck
    with pytest.raises(StudyError, match="numerics.damage_cutoff"):
        parse_study(_with_numerics(SEED, "damage_cutoff = 0.5"))
    with pytest.raises(StudyError, match="numerics.damage_d3.*'consistent', 'as-printed'"):
        parse_study(_with_numerics(SEED, 'damage_d3 = "abaqus"'))


def test_ti_damage_bench_variants_are_the_settings_they_name():
    """bench/ti_damage_options.py (docs/validation.md, Ti on Ti): every variant is a valid study
    with its setting applied; the printed-sign rows really run Table 1's +0.48 for Ti."""
    from conftest import load_bench

    from coldspray import api
    bench = load_bench("ti_damage_options")
    base = api.load_study(bench.STUDY, velocities=[900.0])
    assert base.materials["Ti"].jc_d3 == -0.48 and base.numerics.damage_cutoff == pytest.approx(-1 / 3)
    for name, values in bench.VARIANTS.items():
        study = api.with_numerics(base, **values) if values else base
        for key, value in values.items():
            assert getattr(study.numerics, key) == value, (name, key)
        printed = values.get("damage_d3") == "as-printed"
        assert study.materials["Ti"].jc_d3 == (0.48 if printed else -0.48), name
