# SPDX-License-Identifier: GPL-2.0-or-later
"""Erosion (issue 13 items 4 and 5): substrate mass removed and particle fragmentation read from
hand-built dumps, the erosion velocity, the Schmidt et al. (2006) estimates, and the summary keys
of a real run. Units: m, m/s, kg/m (2D)."""
import math
import re
from types import SimpleNamespace

import numpy as np
import pytest

from coldspray import api
from coldspray.analysis import erosion as er
from coldspray.analysis.connectivity import clusters
from coldspray.analysis.schmidt import schmidt_critical_velocity, schmidt_velocity
from coldspray.analysis.windows import describe_erosion_velocity
from coldspray.cli import main
from coldspray.workflow.config import parse_study
from coldspray.workflow.materials import load_library
from conftest import disc_study_text

# one Cu disc (8 um, 8 SPH particles across: spacing 1 um) on a Cu block, 2D
CU = disc_study_text("cu-erosion-2d", "Cu-OFHC", "Cu-OFHC", "[300.0, 700.0]", "12e-9",
                     rest="[numerics]\nparticles_per_diameter = 8\n")
L0 = 1e-6  # m
M_CU = 8960.0 * L0 ** 2  # kg/m, one Cu SPH particle per metre of thickness


def write_dump(path, rows):
    """A dump in the runner's format from rows (type, x, y, vy, damage) [m, m/s, 1]."""
    lines = ["ITEM: TIMESTEP", "0", "ITEM: NUMBER OF ATOMS", str(len(rows)), "ITEM: BOX BOUNDS mm mm pp",
             "-3e-05 3e-05", "-2e-05 2e-05", "-1e-06 1e-06",
             "ITEM: ATOMS id type mol x y z vx vy vz c_epl c_dmg c_ie temperature"]
    for k, (t, x, y, vy, d) in enumerate(rows, start=1):
        lines.append(f"{k} {t} {t} {x:.15g} {y:.15g} 0 0 {vy:.15g} 0 0 {d:.15g} 0 298")
    path.write_text("\n".join(lines) + "\n")


def block():
    """Substrate lattice (type 2): 20 x 6 SPH particles, top row centres at y = -l0/2."""
    return [(2, (i - 9.5) * L0, -(j + 0.5) * L0) for j in range(6) for i in range(20)]


def disc(cx=0.0, cy=4.6e-6):
    """The powder particle (type 1): lattice points inside a circle of 4 l0 radius."""
    pts = [(cx + (i + 0.5) * L0, cy + (j + 0.5) * L0) for i in range(-4, 4) for j in range(-4, 4)]
    return [(1, x, y) for x, y in pts if (x - cx) ** 2 + (y - cy) ** 2 < (4 * L0) ** 2]


def make_case(folder, final, velocity=700.0):
    """Case with dump.0 = the initial lattice and dump.1 = `final` (rows in the same order)."""
    folder.mkdir(parents=True, exist_ok=True)
    initial = [(t, x, y, -velocity if t == 1 else 0.0, 0.0) for t, x, y in disc() + block()]
    write_dump(folder / "dump.0.lammpstrj", initial)
    write_dump(folder / "dump.1.lammpstrj", final)
    return SimpleNamespace(status="ok", velocity=velocity,
                           frames=[(0, 0, 0.0, "dump.0.lammpstrj"), (1, 10, 1e-8, "dump.1.lammpstrj")])


def eroded_final(split_particle=False):
    """End state: particle at rest on the block; a crater lip bulged above the surface but
    attached; a cluster of 3 substrate particles torn off and flying above the surface; one
    failed surface particle moving up; one failed particle deep in the block (spall)."""
    rows = []
    for t, x, y in disc():
        if split_particle:  # three pieces: left 3/8, middle 2/8, right 3/8 of the columns
            x = x + (-3 * L0 if x < -L0 else (3 * L0 if x > L0 else 0.0))
        rows.append((t, x, y, 0.0, 0.0))
    for k, (t, x, y) in enumerate(block()):
        i, j = k % 20, k // 20
        vy, d = 0.0, 0.0
        if j == 0 and i in (15, 16):  # lip: pushed 0.8 l0 up, still touching the row below
            y += 0.8 * L0
        if j == 0 and i in (2, 3, 4):  # torn-off cluster: 3 l0 above the surface, moving up
            y, vy = 3.5 * L0, 50.0
        if j == 0 and i == 10:  # failed surface particle moving up (debris)
            d, vy = 1.0, 100.0
        if j == 4 and i == 12:  # failed deep in the block: spall, stays
            d = 1.0
        rows.append((t, x, y, vy, d))
    return rows


@pytest.fixture
def study():
    return parse_study(CU, source="cu.toml")


def test_detached_cluster_counts_and_an_attached_lip_does_not(tmp_path, study):
    case = make_case(tmp_path / "v0700", eroded_final())
    e = er.case_erosion(case, tmp_path / "v0700", study)
    # 3 torn-off + 1 failed and leaving; not the lip (attached) nor the spall (stays in the block)
    assert e.substrate_removed_particles == 4
    assert e.substrate_removed == pytest.approx(4 * M_CU)
    assert e.substrate_failed == pytest.approx(2 * M_CU)
    assert e.mass_unit == "kg/m"
    p = e.particles[0]
    assert (p.fragments, p.outside_fraction, p.shattered) == (1, 0.0, False)
    assert e.powder_mass == pytest.approx(len(disc()) * M_CU)
    assert e.removed_fraction == pytest.approx(4 / len(disc()))
    # bonding off: nothing deposits, so the pair erodes; all loss goes to the one particle
    assert e.removed_by_particle == {"1": pytest.approx(4 * M_CU)}
    assert e.state("1") == "eroding"
    # bonded: it deposits its whole mass, more than the block lost
    bonded = er.case_erosion(case, tmp_path / "v0700", study, [SimpleNamespace(label="1", bonded=True)])
    assert bonded.deposited == pytest.approx(e.powder_mass)
    assert bonded.state("1", "bonded") == "bonded"
    assert bonded.pair_eroding() == {("Cu-OFHC", "Cu-OFHC"): False}


def test_a_moving_lip_that_stays_attached_is_not_removed():
    """Initial and final lattice 10 x 3; one top-row particle is lifted 1.0 l0 (a lip still
    sqrt(2) l0 < 1.5 l0 from its row neighbours) and moves up fast: attached, so not removed."""
    x0 = np.array([[i * L0, -(j + 0.5) * L0] for j in range(3) for i in range(10)])
    x1 = x0.copy()
    v1 = np.zeros_like(x0)
    lip = (x0[:, 1] > -L0) & (np.abs(x0[:, 0] - 5 * L0) < 0.1 * L0)
    x1[lip, 1] += 1.0 * L0
    v1[lip, 1] = 500.0
    removed, detached = er.substrate_removed_mask(x0, x1, v1, np.zeros(len(x0), bool), L0, 700.0, 1)
    assert not removed.any() and not detached.any()
    x1[lip, 1] += 1.0 * L0  # now 2 l0 up, sqrt(5) l0 from its neighbours: torn off
    removed, detached = er.substrate_removed_mask(x0, x1, v1, np.zeros(len(x0), bool), L0, 700.0, 1)
    assert removed.sum() == 1 and detached.sum() == 1


def test_shattered_particle_and_the_erosion_velocity(tmp_path, study):
    intact = [(t, x, y, 0.0, 0.0) for t, x, y in disc()] + [(t, x, y, 0.0, 0.0) for t, x, y in block()]
    slow = make_case(tmp_path / "v0300", intact, 300.0)
    fast = make_case(tmp_path / "v0900", eroded_final(split_particle=True), 900.0)
    e_slow = er.case_erosion(slow, tmp_path / "v0300", study)
    e_fast = er.case_erosion(fast, tmp_path / "v0900", study)
    assert e_slow.substrate_removed == 0.0 and not e_slow.particles[0].shattered
    p = e_fast.particles[0]
    assert p.fragments == 3 and p.shattered  # largest piece holds 3/8 of the columns, < 1/2
    assert 0.5 < p.outside_fraction < 0.7 and p.failed_fraction == 0.0
    assert e_fast.state("1") == "shattered"
    bonded = [SimpleNamespace(label="1", bonded=True)]
    e_fast_bonded = er.case_erosion(fast, tmp_path / "v0900", study, bonded)
    assert e_fast_bonded.pair_eroding() == {("Cu-OFHC", "Cu-OFHC"): True}  # shattered: erodes even if bonded
    assert er.erosion_velocities({300.0: e_slow, 900.0: e_fast}) == {("Cu-OFHC", "Cu-OFHC"): 900.0}
    assert er.erosion_velocities({300.0: e_slow}) == {("Cu-OFHC", "Cu-OFHC"): None}  # open high
    assert describe_erosion_velocity(None, 300.0) == "above 300 m/s"


def test_clusters_link_within_one_and_a_half_spacings():
    x = np.array([[0, 0], [1, 0], [2, 1], [4, 1], [5.4, 1], [9, 9]], dtype=float)
    lab = clusters(x, 1.5)
    assert lab[0] == lab[1] == lab[2] and lab[3] == lab[4]
    assert len(set(lab.tolist())) == 3
    big = np.array([[i, j] for i in range(60) for j in range(40)], dtype=float)
    assert len(set(clusters(big, 1.5).tolist())) == 1


def test_schmidt_copper_by_hand():
    """OFHC Cu at 293 K: 1.2 * 4 * 220e6 / 8960 = 117857 m^2/s^2 (mechanical term) and
    0.3 * 383 * (1356 - 293) = 122139 m^2/s^2 (thermal term): v_cr = sqrt(239996) = 489.9 m/s,
    a little below the 500-600 m/s issue 13 quotes from Schmidt et al. for ~25 um Cu; v_er = 2 v_cr = 979.8 m/s."""
    est = schmidt_critical_velocity(load_library()["Cu-OFHC"])
    assert est.v_crit == pytest.approx(489.9, abs=0.05)
    assert est.v_erosion == pytest.approx(979.8, abs=0.1)
    assert est.v_erosion == pytest.approx(2.0 * est.v_crit, rel=1e-12)
    # a hotter particle needs less; at the melting point both terms vanish
    assert schmidt_velocity(1.2, 0.3, 220e6, 8960.0, 383.0, 1356.0, t_impact=1356.0) == 0.0
    assert schmidt_velocity(1.2, 0.3, 220e6, 8960.0, 383.0, 1356.0, t_impact=600.0) < est.v_crit


@pytest.mark.lammps
def test_a_real_run_writes_the_erosion_keys(elastic_run, capsys):
    """Elastic Ti at 50 m/s: nothing fails, nothing is removed, no erosion in the range."""
    _study, out, _cases = elastic_run
    res = api.open_results(out)
    e = res.erosion(50.0)
    assert e.substrate_removed == 0.0 and e.substrate_failed == 0.0
    assert e.particles[0].fragments == 1 and not e.particles[0].shattered
    assert res.erosion_velocity() == {("Ti-elastic", "Ti-elastic"): None}
    s = res.summary()
    assert s["erosion_velocity"] == {"Ti-elastic": {"Ti-elastic": None}}
    assert s["windows"]["simulation"]["Ti-elastic"]["Ti-elastic"]["v_er_open_high"] is True
    assert s["windows"]["schmidt"] == {"Ti-elastic": None}  # no tensile strength known for it
    case = s["cases"][0]["erosion"]
    assert case["substrate_removed"] == 0.0 and case["mass_unit"] == "kg/m"
    assert case["particles"]["1"]["fragments"] == 1
    assert s["units"]["substrate_removed"] == "kg/m"
    assert not math.isnan(case["powder_mass"]) and case["powder_mass"] > 0
    assert main(["analyse", str(out)]) == 0
    printed = capsys.readouterr().out
    assert re.search(r"erosion velocity: Ti-elastic on Ti-elastic: above 50 m/s", printed), printed


def test_attached_body_restitution_leaves_the_debris_out(tmp_path):
    """A particle at rest on the block with a piece of 4 of its SPH particles flying up at 300 m/s
    far above it: the centre of mass moves up, so its restitution is positive and the rule calls it
    rebounded; the attached body (the largest cluster) is at rest, its restitution 0, its share
    of the particle's SPH particles (n - 4) / n."""
    from coldspray.analysis.particles import case_outcome
    n = len(disc())
    rows = [(t, x, y + 30 * L0, 300.0, 0.0) if k < 4 else (t, x, y, 0.0, 0.0) for k, (t, x, y) in enumerate(disc())]
    rows += [(t, x, y, 0.0, 0.0) for t, x, y in block()]
    case = make_case(tmp_path / "v0700", rows)
    v_com = 300.0 * 4 / n
    case.velocity_of = {"1": np.array([[0.0, -700.0], [0.0, v_com]])}
    (p,) = case_outcome(case, tmp_path / "v0700", 2).particles
    assert p.restitution == pytest.approx(v_com / 700.0) and p.outcome == "rebounded"
    assert p.attached_restitution == pytest.approx(0.0, abs=1e-12)
    assert p.attached_fraction == pytest.approx((n - 4) / n)
