# SPDX-License-Identifier: GPL-2.0-or-later
"""bench/critical_velocity.py's studies: --set reaches [bonding] as well as [numerics], and a
run with other settings is the shipped study with exactly those lines changed."""
import pytest
from conftest import load_bench

import coldspray

# the elastic control of before, and the particle's own strain at 12 per diameter
ELASTIC_PARTICLE = ["hourglass_stiffness=elastic", "hourglass_viscous=1", "strain_measure=particle",
                    "bonding.kernel_passes=1"]


def test_set_changes_exactly_the_named_lines_and_names_a_folder_of_its_own():
    bench = load_bench("critical_velocity")
    base = coldspray.load_study("cu-cu-12um-bond")
    s = bench.study_for("cu-cu-12um-bond", 1.16, 12, ELASTIC_PARTICLE, [525.0, 562.5])
    assert (s.bonding.strain_measure, s.bonding.kernel_passes, s.bonding.strain_threshold) == ("particle", 1, 1.16)
    assert (s.numerics.hourglass_stiffness, s.numerics.hourglass_viscous) == ("elastic", 1.0)
    assert s.numerics.particles_per_diameter == 12 and s.velocities == (525.0, 562.5)
    assert s.name.startswith("cu-cu-12um-bond-set") and s.name != base.name
    a, b = s.setup(), base.setup()
    assert {k for k in a if a[k] != b[k]} == {"name", "bonding", "numerics"}
    # (a setup leaves out keys at their defaults, so the digests of earlier runs hold)
    changed = {k for k in a["numerics"].keys() | b["numerics"].keys()
               if a["numerics"].get(k) != b["numerics"].get(k)}
    assert changed == {"hourglass_stiffness", "hourglass_viscous", "particles_per_diameter"}
    # no --set: the shipped study under its own name (the folder earlier runs resume into)
    assert bench.study_for("cu-cu-12um-bond").name == base.name


def test_set_refuses_an_unknown_key_or_a_bad_value_naming_it():
    bench = load_bench("critical_velocity")
    with pytest.raises(SystemExit, match=r"--set bonding.passes=3: 'passes' is not a key of \[bonding\]"):
        bench.study_for("cu-cu-12um-bond", sets=["bonding.passes=3"])
    with pytest.raises(SystemExit, match=r"--set strain_measure=mean: .*bonding\.strain_measure"):
        bench.study_for("cu-cu-12um-bond", sets=["strain_measure=mean"])


def test_set_items_of_one_table_are_checked_together_in_any_order():
    # kernel_passes > 1 needs strain_measure = "kernel": given after it or before, the same study
    bench = load_bench("critical_velocity")
    one = bench.study_for("cu-cu-12um-bond", sets=["bonding.kernel_passes=5", "strain_measure=kernel"])
    two = bench.study_for("cu-cu-12um-bond", sets=["strain_measure=kernel", "bonding.kernel_passes=5"])
    assert (one.bonding.kernel_passes, one.bonding.strain_measure) == (5, "kernel")
    assert one.setup()["bonding"] == two.setup()["bonding"]


def test_threshold_and_ppd_are_not_given_twice():
    bench = load_bench("critical_velocity")
    with pytest.raises(SystemExit, match="strain_threshold either as --threshold or as --set"):
        bench.study_for("cu-cu-12um-bond", 1.2, sets=["strain_threshold=1.3"])
    with pytest.raises(SystemExit, match="particles_per_diameter either as --ppd"):
        bench.study_for("cu-cu-12um-bond", ppd=12, sets=["particles_per_diameter=10"])
