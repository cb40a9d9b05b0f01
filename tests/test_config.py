# SPDX-License-Identifier: GPL-2.0-or-later
"""Study validation: bad input is refused before LAMMPS starts, naming the field."""
import subprocess
import sys

import pytest

from coldspray import lammps_inputs
from coldspray.workflow.config import load_study, parse_study
from coldspray.workflow.errors import StudyError

SEED = lammps_inputs.path("studies/seed-2d.toml").read_text()


def refuse(text: str, *fragments: str):
    with pytest.raises(StudyError) as err:
        parse_study(text, source="bad.toml")
    msg = str(err.value)
    assert msg.startswith("bad.toml: "), msg
    for f in fragments:
        assert f in msg, msg
    return msg


def test_shipped_studies_are_valid():
    for path in lammps_inputs.studies().values():
        study = load_study(path)
        assert study.velocities and study.particles


def test_seed_layout_matches_fig1():
    s = load_study(lammps_inputs.path("studies/seed-2d.toml"))
    assert [p.material for p in s.particles] == ["Al"] * 3 + ["Ti"] * 3
    assert [p.label for p in s.particles] == ["1", "2", "3", "4", "5", "6"]
    top = min(p.centre[1] for p in s.particles[:3])
    assert top > max(p.centre[1] for p in s.particles[3:])  # Al above Ti
    # each Al particle sits over an interstice of the Ti row, not over a Ti centre
    ti_x = [p.centre[0] for p in s.particles[3:]]
    for al in s.particles[:3]:
        assert min(abs(al.centre[0] - x) for x in ti_x) == pytest.approx(0.5 * (10e-6 + 1e-6))
    assert s.velocities == (300.0, 500.0, 700.0, 900.0, 1000.0, 1100.0)
    assert s.end_time == 50e-9


def test_typo_in_a_field_is_named_with_a_suggestion():
    msg = refuse(SEED.replace("velocities =", "velocites ="), "study.velocites", "did you mean 'velocities'")
    assert "allowed keys" in msg


def test_unknown_material():
    refuse(SEED.replace('top_material = "Al"', 'top_material = "Unobtainium"'),
           "geometry.seed.top_material", "unknown material 'Unobtainium'", "Ti6Al4V")


def test_negative_diameter():
    refuse(SEED.replace("top_diameter = 10e-6", "top_diameter = -10e-6"),
           "geometry.seed.top_diameter", "-1e-05", "> 0")


def test_velocity_zero():
    refuse(SEED.replace("velocities = [300,", "velocities = [0,"), "study.velocities[0]", "value 0 m/s", ">= 10")


def test_wrong_type():
    refuse(SEED.replace("dimension = 2", 'dimension = "2"'), "study.dimension", "must be an integer")


def test_friction_needs_the_coldspray_engine():
    stock = lammps_inputs.path("studies/seed-2d-stock.toml").read_text()
    refuse(stock.replace("friction = 0.0", "friction = 0.3"), "contact.friction", "engine = 'coldspray'")


def test_overlapping_explicit_particles():
    text = SEED.replace('layout = "seed"', 'layout = "explicit"').split("[geometry.seed]")[0] + """
[[geometry.particles]]
material = "Al"
diameter = 10e-6
centre = [0.0, 6e-6]
[[geometry.particles]]
material = "Ti"
diameter = 10e-6
centre = [4e-6, 6e-6]
""" + SEED.split("stagger = 0.5")[1]
    refuse(text, "geometry.particles[1]", "overlaps particle 1")


def test_end_time_before_first_contact():
    refuse(SEED.replace("end_time = 50e-9", "end_time = 1e-12"), "study.end_time", "before the first contact")


def test_cli_refuses_bad_study_with_exit_2_and_no_traceback(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(SEED.replace("velocities =", "velocites ="))
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "coldspray", "run", str(bad), "--out", str(out)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert "study.velocites" in proc.stderr and str(bad) in proc.stderr
    assert not out.exists()  # refused before anything was written


def test_digest_names_the_configuration():
    a = parse_study(SEED)
    b = parse_study(SEED.replace("# m/s", "# metres per second"))  # comments do not matter
    c = parse_study(SEED.replace("lateral_gap = 1e-6", "lateral_gap = 2e-6"))
    assert a.digest() == b.digest() != c.digest()


@pytest.mark.parametrize("key, before, other", [("hourglass_damage", "product", "failed"),
                                                ("hourglass_stiffness", "elastic", "tangent")])
def test_later_hourglass_keys_at_their_value_of_before_keep_the_digest(key, before, other):
    """A key at the value every case had before it existed computes what the engine did then, so
    that set-up is the one without the key; another value is another set-up, a changed default
    included: the "tangent" default (2026-12-25) must not share a digest with the "elastic" cases."""
    def with_key(value):
        return parse_study(SEED.replace("[numerics]\n", f'[numerics]\n{key} = "{value}"\n'))
    old, new = with_key(before), with_key(other)
    assert getattr(new.numerics, key) == other
    assert key not in old.setup()["numerics"] and new.setup()["numerics"][key] == other
    assert old.digest() != new.digest()
    # the study without the key computes with today's default, and has that set-up
    default = getattr(parse_study(SEED).numerics, key)
    assert parse_study(SEED).digest() == with_key(default).digest()
    # a folder of before refused for a run of the other value names what it was computed with
    from coldspray.workflow.sweep import setup_differences
    assert setup_differences(old.setup(), new.setup()) == [
        f"numerics.{key}: '{before}' in the folder (no key: its value then), '{other}' in this run"]
    assert setup_differences(new.setup(), old.setup()) == [
        f"numerics.{key}: '{other}' in the folder, '{before}' in this run (no key: its value then)"]


def test_friction_law_option_reaches_the_deck_and_rate_keeps_the_old_digest():
    """contact.tangential: the spring law (default) and its stiffness ratio are written into the
    pair style; the rate law computes what the engine did before the option existed, so it keeps
    the set-up (and digest) of a study without the keys; a bad value is refused naming both."""
    from coldspray.workflow.deck import build_deck

    def with_contact(extra):
        return parse_study(SEED.replace("[contact]\n", "[contact]\n" + extra))

    spring, rate = parse_study(SEED), with_contact('tangential = "rate"\n')
    soft = with_contact("tangential_stiffness = 0.5\n")
    assert spring.contact.tangential == "spring" and spring.contact.tangential_stiffness == 0.8
    assert "tangential" not in rate.setup()["contact"]
    assert len({spring.digest(), rate.digest(), soft.digest()}) == 3
    assert with_contact('tangential = "rate"\ntangential_stiffness = 0.5\n').digest() == rate.digest()
    def pair_lines(study):
        return "\n".join(line for sec in build_deck(study, 700.0).sections for line in sec.commands)

    assert "coldspray/contact mu ${mu} tangential spring ktratio 0.8" in pair_lines(spring)
    assert "tangential rate" in pair_lines(rate)
    assert "ktratio 0.5" in pair_lines(soft)
    refuse(SEED.replace("[contact]\n", '[contact]\ntangential = "stick"\n'),
           "contact.tangential", "'stick'", "'spring', 'rate'")


def test_shear_limit_option_reaches_the_deck_and_none_keeps_the_digest():
    """contact.shear_limit: "flow" puts `shearlimit flow` on the contact pair style and changes the
    set-up; "none" (Coulomb only, what the engine computed before the option) keeps the digest of a
    study without the key and writes nothing; a bad value is refused naming the allowed ones."""
    from coldspray.workflow.deck import build_deck

    def with_contact(extra):
        return parse_study(SEED.replace("[contact]\n", "[contact]\n" + extra))

    def pair_lines(study):
        return "\n".join(line for sec in build_deck(study, 700.0).sections for line in sec.commands)

    base, none, flow = parse_study(SEED), with_contact('shear_limit = "none"\n'), with_contact('shear_limit = "flow"\n')
    assert base.digest() == none.digest() != flow.digest()
    assert "shearlimit" not in pair_lines(none)
    assert "ktratio 0.8 shearlimit flow" in pair_lines(flow)
    refuse(SEED.replace("[contact]\n", '[contact]\nshear_limit = "tresca"\n'),
           "contact.shear_limit", "'tresca'", "'none', 'flow'")
