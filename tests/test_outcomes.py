# SPDX-License-Identifier: GPL-2.0-or-later
"""`coldspray outcomes`: the build spec, the impact studies it generates, the rows built from
impact records, the shipped table's provenance, and the real builder end to end on a cheap 2D
spec (issue 16 item 2). Units: SI (m, m/s)."""
from __future__ import annotations

import math
import re
import textwrap

import numpy as np
import pytest

from coldspray import api
from coldspray.analysis.outcome_build import ImpactRecord, StudyRuns, pair_row
from coldspray.cli import main
from coldspray.workflow import outcome_spec as osp
from coldspray.workflow.errors import StudyError
from coldspray.workflow.lammps_env import plugin_dir
from coldspray.workflow.outcome_table import load_outcomes, parse_outcomes, published_path, render_outcomes

SHIPPED_PAIRS = {("Al", "Ti6Al4V"), ("Ti", "Ti6Al4V"), ("Al", "Ti"), ("Ti", "Al"), ("Al", "Al"), ("Ti", "Ti")}
SIZE_LAW = {"exponent": 0.19, "source": "published: Dowding et al. 2020"}
RESTITUTION = {"exponent": 0.5, "source": "assumed: e ~ v^-1/2"}

# Cheap: 2D discs of 8 um at 8 per diameter, 12 ns (seconds per case); a low threshold with
# strong bonds so Al bonds on Al between 300 and 700 m/s (as the Cu check of test_bonding_workflow)
CHEAP = textwrap.dedent("""
    format = "coldspray-smd/outcomes-build/1"
    description = "cheap 2D check"
    [impact]
    dimension = 2
    block_width = 3.0
    block_depth = 1.25
    damped_layer = 0
    standoff = 0.1e-6
    frames = 1
    [bonding]
    strain_threshold = 0.5
    strain_threshold_source = "test: strong bonds at a low threshold"
    strength = 2e9
    fracture_energy = 1000.0
    [size_law]
    exponent = 0.19
    source = "published: Dowding et al. 2020"
    [[pair]]
    particle = "Al"
    target = "Al"
    velocities = [300, 700]
    diameters = [8e-6]
    tolerance = 200
    end_time = 12e-9
    [[pair]]
    particle = "Ti"
    target = "Ti6Al4V"
    velocities = [300, 700]
    diameters = [8e-6]
    tolerance = 200
    end_time = 12e-9
    """)


# -- the spec and the studies it generates ---------------------------------------------------

def test_shipped_spec_generates_one_bonding_study_per_pair():
    spec = osp.load_spec()
    cal = api.load_study("cu-cu-12um-bond")
    assert {(p.particle, p.target) for p in spec.pairs} == SHIPPED_PAIRS
    for pair in spec.pairs:
        assert pair.diameters == (10e-6, 20e-6)  # the seed blend's median and coarse tail
        # 6 ns per um of diameter: 60 ns at 10 um exactly (the digest of the 10 um runs), 120 at 20
        assert [osp.impact_study(spec, pair, d).end_time for d in pair.diameters] == [60e-9, 120e-9]
        big = osp.impact_study(spec, pair, 20e-6)
        assert big.substrate.width == pytest.approx(60e-6) and big.particles[0].diameter == 20e-6
        s = osp.impact_study(spec, pair, 10e-6)
        assert s.layout == "single" and s.dimension == 3 and s.bonding.enabled
        # the criterion and friction law the Cu/Cu calibration study ships, not retuned per pair
        assert s.bonding.strain_threshold == cal.bonding.strain_threshold == 1.2
        assert (s.bonding.strain_measure, s.bonding.kernel_passes) == (cal.bonding.strain_measure,
                                                                       cal.bonding.kernel_passes) == ("kernel", 2)
        assert s.contact.tangential == cal.contact.tangential
        assert s.particles[0].material == pair.particle and s.substrate.material == pair.target
        assert s.particles[0].diameter == 10e-6 and s.numerics.particles_per_diameter == 8
        # block 3 x 3 x 1.5 diameters, damped layer of 3 spacings (1.25 um), as the *-bond studies
        assert s.substrate.width == pytest.approx(30e-6) and s.substrate.depth == pytest.approx(15e-6)
        assert s.substrate.absorbing_layer == pytest.approx(3 * 10e-6 / 8)
        assert s.velocities == tuple(float(v) for v in pair.velocities)
    # the shipped bonding studies' set-up at another diameter: Al on Al differs from
    # al-al-10um-bond only in its name and description (block lengths to rounding: 3 x 10e-6 m)
    same = api.load_study("al-al-10um-bond")
    mine = osp.impact_study(spec, next(p for p in spec.pairs if (p.particle, p.target) == ("Al", "Al")), 10e-6)
    a, b = same.setup(), mine.setup()
    differ = {k for k in a if a[k] != b[k]}
    # same friction law, threshold and bond values as the shipped study (the calibration's)
    assert differ <= {"name", "description", "substrate"}, differ
    assert mine.contact.tangential == same.contact.tangential == "spring"
    assert a["bonding"] == b["bonding"] and a["contact"] == b["contact"]
    for key, value in a["substrate"].items():
        assert b["substrate"][key] == (value if isinstance(value, str) else pytest.approx(value, rel=1e-12))


def test_spec_kernel_strain_reaches_every_generated_study():
    text = CHEAP.replace("strain_threshold = 0.5\n", 'strain_threshold = 0.5\nstrain_measure = "kernel"\n'
                         "kernel_passes = 3\n")
    spec = osp.parse_spec(text, source="k.toml")
    for pair in spec.pairs:
        s = osp.impact_study(spec, pair, pair.diameters[0])
        assert (s.bonding.strain_measure, s.bonding.kernel_passes) == ("kernel", 3)
    plain = osp.parse_spec(CHEAP, source="p.toml")
    s = osp.impact_study(plain, plain.pairs[0], plain.pairs[0].diameters[0])
    assert (s.bonding.strain_measure, s.bonding.kernel_passes) == ("particle", 1)
    assert "strain_measure" not in osp.study_text(plain, plain.pairs[0], plain.pairs[0].diameters[0])


def test_a_pair_refined_keeps_the_kernel_width_with_its_own_passes():
    """Al on Al at 12 per diameter with 5 passes beside the spec's 8 per diameter and 2 passes:
    the kernel strain spans the same physical width (passes ~ resolution squared)."""
    text = CHEAP.replace("strain_threshold = 0.5\n", 'strain_threshold = 0.5\nstrain_measure = "kernel"\n'
                         "kernel_passes = 2\n")
    text = text.replace("tolerance = 200\nend_time = 12e-9\n[[pair]]",
                        "tolerance = 200\nparticles_per_diameter = 12\nkernel_passes = 5\n"
                        "end_time = 12e-9\n[[pair]]", 1)
    spec = osp.parse_spec(text, source="k.toml")
    refined, other = spec.pairs
    a = osp.impact_study(spec, refined, refined.diameters[0])
    b = osp.impact_study(spec, other, other.diameters[0])
    assert (a.numerics.particles_per_diameter, a.bonding.kernel_passes) == (12, 5)
    assert (b.numerics.particles_per_diameter, b.bonding.kernel_passes) == (8, 2)
    assert "12 SPH particles per diameter (kernel strain 5 passes)" in osp.table_resolution(spec)


@pytest.mark.parametrize("change, field, words", [
    (("velocities = [300, 700]", "velocities = [5, 700]"), "pair[0].velocities[0]", ["5 m/s", ">= 10"]),
    (("dimension = 2", "dimension = 4"), "impact.dimension", ["4", "<= 3"]),
    (("tolerance = 200", "tolerence = 200"), "pair[0].tolerence", ["did you mean 'tolerance'"]),
    (('particle = "Ti"\ntarget = "Ti6Al4V"', 'particle = "Al"\ntarget = "Al"'), "pair[1]",
     ["Al on Al is listed twice"]),
    (("[size_law]\nexponent = 0.19\n", "[size_law]\n"), "size_law.exponent", ["required"]),
    (("end_time = 12e-9", "end_time = 12e-9\nend_time_per_um = 1.5e-9"), "pair[0].end_time",
     ["end_time", "end_time_per_um", "not both"]),
    (('target = "Al"', 'target = "Alu"'), "pair[0]", ["generates is refused", "substrate.material",
                                                       "unknown material 'Alu'"]),
    (("strain_threshold = 0.5\n", "strain_threshold = 0.5\nkernel_passes = 3\n"), "bonding.kernel_passes",
     ["3 needs strain_measure", '"kernel"', "only 1"]),
    (("tolerance = 200\nend_time = 12e-9\n[[pair]]", "tolerance = 200\nkernel_passes = 4\nend_time = 12e-9\n[[pair]]"),
     "pair[0].kernel_passes", ["4 needs [bonding] strain_measure", '"kernel"']),
    (("strain_threshold = 0.5\n", 'strain_threshold = 0.5\nstrain_measure = "mean"\n'),
     "bonding.strain_measure", ["'mean'", "particle", "kernel"]),
])
def test_bad_spec_names_file_field_value_and_what_is_allowed(tmp_path, change, field, words):
    assert change[0] in CHEAP
    text = CHEAP.replace(*change)
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(StudyError) as err:
        osp.load_spec(path)
    msg = str(err.value)
    assert msg.startswith(f"{path}: {field}: "), msg
    for w in words:
        assert w in msg, msg


# -- rows from impact records (no LAMMPS) --------------------------------------------------

def runs(records, d=10e-6, name="s"):
    return StudyRuns(name=name, digest="0123456789abcdef", resolution="3D, 8 SPH particles per diameter",
                     diameter=d, records=tuple(ImpactRecord(*r) for r in records))


def test_row_takes_the_bonded_end_of_the_bracket_and_fits_the_rebounds():
    # e = 0.2 (v / 500)^-0.7 on the rebounds; bonds from 900 m/s; erodes from 1200 m/s
    e = lambda v: 0.2 * (v / 500.0) ** -0.7  # noqa: E731
    recs = [(600, False, e(600), 1.3, False), (800, False, e(800), 1.5, False), (850, False, e(850), 1.5, False),
            (900, True, -0.001, 1.9, False), (1000, True, 0.0, 2.1, False), (1200, True, 0.0, 2.4, True)]
    row = pair_row("Al", "Ti", [runs(recs)], SIZE_LAW, RESTITUTION, schmidt_vcr=572.6)
    assert not row.vcr_open_high
    assert float(row.v_cr(10e-6)) == pytest.approx(900.0, rel=1e-4)
    assert row.vcr_n == 0.19 and "taken from published: Dowding" in row.vcr_source
    assert "bracket 850-900 m/s" in row.vcr_source and row.vcr_source.startswith("simulated: study s 0123456789abcdef")
    assert row.ver_ratio == pytest.approx(1200.0 / 900.0, rel=1e-3)
    assert row.restitution_exponent == pytest.approx(0.7, rel=1e-3)
    assert float(row.restitution_at(700.0)) == pytest.approx(e(700.0), rel=1e-3)
    assert "fitted over 3 rebounds" in row.restitution_source
    assert row.flattening == 1.9 and "at 900 m/s" in row.flattening_source
    # bond probability: a step at v_cr, zero from v_er on
    assert list(row.bond_probability([850.0, 901.0, 1199.0, 1201.0], 10e-6)) == [0.0, 1.0, 1.0, 0.0]


def test_a_pair_that_never_bonds_says_so_and_never_bonds_in_the_dem():
    recs = [(600, False, 0.08, 1.2, False), (800, False, 0.05, 1.4, False), (1000, False, 0.0, 1.6, False),
            (1200, False, 0.03, 1.8, False)]
    row = pair_row("Ti", "Ti", [runs(recs)], {"exponent": 0.0, "source": "project"}, RESTITUTION)
    assert row.vcr_open_high and float(row.v_cr(10e-6)) == 1200.0
    assert "no bond at any speed up to 1200 m/s" in row.vcr_source and "ABOVE" in row.vcr_source
    assert np.all(row.bond_probability(np.linspace(100, 3000, 30), 10e-6) == 0.0)
    assert row.ver_ratio == 0.0 and row.ver_source.startswith("simulated: no erosion up to 1200 m/s")
    # every speed erodes: v_er is the slowest speed run, an upper bound, and its source says so
    shatter = [(r[0], False, r[2], r[3], True) for r in recs]
    low = pair_row("Ti", "Ti", [runs(shatter)], {"exponent": 0.0, "source": "project"}, RESTITUTION)
    assert "v_er is at most 600 m/s: the slowest speed run already erodes" in low.ver_source
    assert "at most" not in row.ver_source
    assert "left out): 1000 m/s" in row.restitution_source  # at rest with no bond: not a rebound
    assert "fitted over 3 rebounds" in row.restitution_source
    assert "no bonded case" in row.flattening_source and row.flattening == 1.8
    # the table round-trips through TOML with the flag
    from coldspray.workflow.outcome_table import OutcomeTable
    t = OutcomeTable("d", "r", (), {("Ti", "Ti"): row})
    back = parse_outcomes(render_outcomes(t)).pair("Ti", "Ti")
    assert back == row


def test_one_rebound_takes_the_spec_exponent_and_two_diameters_fit_the_size_law():
    small = [(700, False, 0.1, 1.3, False), (900, True, 0.0, 2.0, False)]
    large = [(700, False, 0.1, 1.3, False), (800, True, 0.0, 2.0, False)]
    row = pair_row("Al", "Al", [runs(large, d=40e-6), runs(small, d=10e-6)], SIZE_LAW, RESTITUTION)
    n = math.log(900.0 / 800.0) / math.log(4.0)  # v_cr 900 at 10 um, 800 at 40 um
    assert row.vcr_n == pytest.approx(n, abs=1e-4) and "fitted over 2 diameters" in row.vcr_source
    # n from the bracket ends: 700-900 m/s at 10 um, 700-800 m/s at 40 um
    low, high = math.log(700.0 / 800.0) / math.log(4.0), math.log(900.0 / 700.0) / math.log(4.0)
    assert f"the brackets allow n = {low:.3f} to {high:.3f}" in row.vcr_source
    assert float(row.v_cr(10e-6)) == pytest.approx(900.0, rel=1e-4)
    assert float(row.v_cr(40e-6)) == pytest.approx(800.0, rel=1e-4)
    assert row.restitution == 0.1 and row.restitution_velocity == 700.0 and row.restitution_exponent == 0.5
    assert "one rebound" in row.restitution_source and "assumed" in row.restitution_source


def test_a_diameter_open_high_leaves_the_size_exponent_unfitted_and_says_why():
    bonds = [(700, False, 0.1, 1.3, False), (850, True, 0.0, 1.5, False), (1000, True, 0.0, 2.0, False)]
    never = [(700, False, 0.1, 1.3, False), (1000, False, 0.05, 1.6, False)]
    law = {"exponent": 0.0, "source": "project: no size effect"}
    # bonds at 10 um, not up to 1000 m/s at 20 um: one v_cr only, n is the spec's, labelled
    row = pair_row("Al", "Al", [runs(bonds, d=10e-6), runs(never, d=20e-6)], law, RESTITUTION)
    assert not row.vcr_open_high and row.vcr_n == 0.0 and float(row.v_cr(10e-6)) == 850.0
    assert "n NOT fitted: the bracket is open high at 20 um" in row.vcr_source
    assert "taken from project: no size effect" in row.vcr_source and "fitted over" not in row.vcr_source
    assert "no bond at any speed up to 1000 m/s at 20 um" in row.vcr_source
    # the other way round: open at 10 um (the reference), so the pair never bonds in the DEM,
    # and the row names the larger diameter that did bond
    row = pair_row("Al", "Al", [runs(never, d=10e-6), runs(bonds, d=20e-6)], law, RESTITUTION)
    assert row.vcr_open_high and "n NOT fitted: the bracket is open high at 10 um" in row.vcr_source
    assert "although the runs bond at 20 um from 850 m/s" in row.vcr_source
    assert np.all(row.bond_probability(np.linspace(300.0, 3000.0, 10), 20e-6) == 0.0)


def test_old_tables_without_the_open_high_flag_still_load():
    text = published_path().read_text()
    old = "\n".join(line for line in text.splitlines() if not line.startswith("vcr_open_high"))
    t = parse_outcomes(old)
    assert not any(p.vcr_open_high for p in t.pairs.values())
    assert t.pairs == load_outcomes(published_path()).pairs


# -- the shipped table -------------------------------------------------------------------------

def test_shipped_table_comes_from_the_studies_the_shipped_spec_generates_today():
    """A changed spec or material library changes a generated study's digest: the shipped table
    is then stale and must be rebuilt (`coldspray outcomes --out lammps_inputs/outcomes.toml`)."""
    t = load_outcomes()
    spec = osp.load_spec()
    today = sorted((osp.impact_study(spec, p, d).name, osp.impact_study(spec, p, d).digest())
                   for p in spec.pairs for d in p.diameters)
    assert sorted((s["name"], s["digest"]) for s in t.studies) == today
    assert set(t.pairs) == SHIPPED_PAIRS
    assert t.resolution.startswith("3D, 8 SPH particles per diameter") and "not converged" in t.resolution
    names = {s["name"]: s["digest"] for s in t.studies}
    for (particle, target), row in t.pairs.items():
        name = f"outcomes-{particle}-on-{target}-10um"
        for src in (row.vcr_source, row.ver_source, row.restitution_source, row.flattening_source):
            assert src.startswith(f"simulated: study {name} {names[name]} at 3D, 8 SPH") or \
                re.match(rf"simulated: no erosion up to \d+ m/s \(study {name} {names[name]} at 3D", src), src
        # a pair that bonds at no studied speed never bonds in the DEM
        if row.vcr_open_high:
            assert np.all(row.bond_probability(np.linspace(300.0, 3000.0, 10), 10e-6) == 0.0)


def test_published_option_refuses_spec_and_work(capsys):
    assert main(["outcomes", "--published", "--spec", "x.toml", "--out", "t.toml"]) == 2
    assert "--published" in capsys.readouterr().err


# -- the real builder on a cheap spec ------------------------------------------------------

@pytest.mark.lammps
@pytest.mark.slow
@pytest.mark.skipif(plugin_dir() is None, reason="coldspray plugin not installed")
def test_builder_runs_the_pairs_resumes_and_records_provenance(tmp_path, capsys):
    spec = tmp_path / "cheap.toml"
    spec.write_text(CHEAP)
    out, work = tmp_path / "t.toml", tmp_path / "work"
    args = ["outcomes", "--spec", str(spec), "--out", str(out), "--work", str(work), "-j", "1", "-q"]
    assert main(args) == 0
    printed = capsys.readouterr().out
    t = load_outcomes(out)
    studies = {s["name"]: s for s in t.studies}
    assert set(studies) == {"outcomes-Al-on-Al-8um", "outcomes-Ti-on-Ti6Al4V-8um"}
    for pair in osp.load_spec(spec).pairs:
        s = osp.impact_study(osp.load_spec(spec), pair, 8e-6)
        assert studies[s.name]["digest"] == s.digest()
        assert studies[s.name]["resolution"] == "2D, 8 SPH particles per diameter, 8 um"
        # the runs are where the command says, with the digest of the generated study
        res = api.open_results(work / pair.folder)
        assert res.attrs["digest"] == s.digest()
    # Al on Al: 300 m/s does not bond, 700 m/s does (threshold 0.5), bisected once to 500 m/s
    al = t.pair("Al", "Al")
    recs = api.impact_records(work / "Al-on-Al", "Al", "Al")
    bonded = {r.velocity: r.bonded for r in recs}
    assert bonded[300.0] is False and bonded[700.0] is True and len(bonded) == 3
    lo = max(v for v, b in bonded.items() if not b)
    hi = min(v for v, b in bonded.items() if b and all(bonded[u] for u in bonded if u > v))
    assert hi - lo <= 200.0
    assert float(al.v_cr(8e-6)) == pytest.approx(hi, rel=1e-4) and not al.vcr_open_high
    assert f"bracket {lo:g}-{hi:g} m/s" in al.vcr_source
    digest = studies["outcomes-Al-on-Al-8um"]["digest"]
    assert al.vcr_source.startswith(f"simulated: study outcomes-Al-on-Al-8um {digest} at 2D, 8 SPH particles")
    assert "n = 0.19 taken from published: Dowding" in al.vcr_source
    # the rebound's restitution is the particle's own, measured in its run
    slow = next(r for r in recs if r.velocity == 300.0)
    assert al.restitution == pytest.approx(slow.restitution, abs=1e-5) and slow.restitution > 0
    assert re.search(r"Al on Al: v_cr\(10 um\) [0-9.]+ m/s", printed), printed
    # a second call runs nothing new and writes the same table
    stamps = {p: p.stat().st_mtime_ns for p in work.rglob("study.h5")}
    text = out.read_text()
    assert main(args) == 0
    assert {p: p.stat().st_mtime_ns for p in work.rglob("study.h5")} == stamps
    assert out.read_text() == text
