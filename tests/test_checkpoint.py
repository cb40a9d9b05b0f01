# SPDX-License-Identifier: GPL-2.0-or-later
"""A case killed with kill -9 resumes from its last checkpoint and ends as a run that was never
stopped (issue 15 item 6): the plugin's per-particle state and counters go into LAMMPS restart
files (workflow/checkpoint.py)."""
import json
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from coldspray.workflow.config import parse_study
from coldspray.workflow.deck import build_deck
from coldspray.workflow.errors import StudyError
from conftest import disc_study_text

# A Ti disc at 400 m/s on Ti6Al4V, 2D, 244 SPH particles, 15 ns (about 1 s of LAMMPS): plastic
# flow, JC damage, friction, an absorbing layer (ALLWK) and interface bonds that form and
# partly break again (ALLBE, ALLBD, bond slots in the per-particle state); reference updates
# happen on the way (4 by 6.8 ns). A checkpoint every 3 ns.
STUDY = disc_study_text("ti-on-ti64", "Ti", "Ti6Al4V", "[400.0]", "15e-9", depth="8e-6",
                        substrate_extra="absorbing_layer = 2e-6\n",
                        rest="[contact]\nfriction = 0.3\n[numerics]\nparticles_per_diameter = 8\nchunk_steps = 25\n"
                             "frames = 3\ncheckpoint_every = 3e-9\n[bonding]\nenabled = true\nstrain_threshold = 0.02\n"
                             "strength = 3e8\nfracture_energy = 2.0\n")


def test_checkpoint_interval_is_checked_and_leaves_the_digest_alone():
    study = parse_study(STUDY, source="c.toml")
    assert study.numerics.checkpoint_every == 3e-9
    default = parse_study(STUDY.replace("checkpoint_every = 3e-9\n", ""), source="c.toml")
    assert default.numerics.checkpoint_every == 1e-8
    off = parse_study(STUDY.replace("checkpoint_every = 3e-9", "checkpoint_every = 0"), source="c.toml")
    assert study.digest() == default.digest() == off.digest()  # a folder resumes whatever the interval
    with pytest.raises(StudyError, match=r"numerics\.checkpoint_every.*-1e-09"):
        parse_study(STUDY.replace("checkpoint_every = 3e-9", "checkpoint_every = -1e-9"), source="c.toml")
    assert build_deck(study, 400.0).run.checkpoint_every == 3e-9
    stock = parse_study(STUDY.replace('"coldspray"', '"stock"').replace("friction = 0.3", "friction = 0.0")
                        .split("[bonding]")[0].replace("absorbing_layer = 2e-6\n", ""), source="s.toml")
    assert build_deck(stock, 400.0).run.checkpoint_every == 0.0  # stock smd/tlsph keeps no restart state


@pytest.mark.lammps
@pytest.mark.plugin
def test_a_case_killed_mid_run_resumes_from_its_checkpoint_and_ends_as_an_uninterrupted_run(tmp_path):
    from coldspray.workflow.lammps_env import plugin_dir
    from coldspray.workflow.store import Store
    from coldspray.workflow.sweep import run_study
    if plugin_dir() is None:
        pytest.skip("coldspray plugin not installed")
    study_file = tmp_path / "study.toml"
    study_file.write_text(STUDY)
    (reference,) = run_study(parse_study(STUDY, source=str(study_file)), tmp_path / "clean", progress=False)
    assert reference.status == "ok", reference.cause
    assert reference.energy["total"]["ALLBD"][-1] > 0.0 and reference.energy["total"]["ALLWK"][-1] < 0.0
    assert not list((tmp_path / "clean" / "v0400").glob("checkpoint*"))  # a finished case keeps none

    out = tmp_path / "killed"
    case = out / "v0400"
    cmd = [sys.executable, "-m", "coldspray", "run", str(study_file), "--out", str(out), "-j", "1"]
    proc = subprocess.Popen(cmd + ["--quiet"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None and not (case / "checkpoint.json").exists():
        time.sleep(0.005)
    os.killpg(proc.pid, signal.SIGKILL)  # the whole process group, LAMMPS inside it
    proc.wait()
    assert (case / "checkpoint.json").exists(), "the run ended before its first checkpoint"
    saved = json.loads((case / "checkpoint.json").read_text())
    assert (case / saved["restart"]).is_file()
    assert not Store(out / "study.h5").exists() or Store(out / "study.h5").cases() == [], \
        "the kill came after the case had finished: nothing was resumed"
    assert 0.0 < saved["time"] < 15e-9

    again = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    assert f"400 m/s: resuming from its checkpoint at t = {saved['time'] * 1e9:.4g} ns" in again.stderr
    got = Store(out / "study.h5").read_case(400.0)
    assert got.status == "ok", got.cause
    assert got.wall_time > saved["wall_time"] > 0.0  # the time before the kill is counted too
    # the thermo table has every row once: the rows before the checkpoint were kept, the rest
    # computed again, none twice
    np.testing.assert_array_equal(got.step, reference.step)
    assert np.all(np.diff(got.step) > 0)
    for group, channels in reference.energy.items():
        for ch, ref in channels.items():
            np.testing.assert_allclose(got.energy[group][ch], ref, rtol=1e-6, atol=1e-6 * np.max(np.abs(ref)),
                                       err_msg=f"{ch}_{group}")
    assert [f[:3] for f in got.frames] == [f[:3] for f in reference.frames]
    assert sorted(p.name for p in case.glob("dump.*.lammpstrj")) == [f"dump.{k}.lammpstrj" for k in range(4)]
    assert not list(case.glob("checkpoint*"))  # resumed and finished: the checkpoint is gone


def _complete_slots(case) -> list[str]:
    return [s for s in "ab" if f"ckstep_{s}" in _text(case / f"checkpoint.{s}.lammps")]


def _text(path) -> str:
    try:
        return path.read_text()
    except OSError:
        return ""


def test_the_deck_file_checkpoints_on_the_runners_schedule_with_lammps_commands_only():
    """What a user running in.lammps with lmp alone gets: restart files in two slots, a
    marker written after each, a full set-up after each, and resume.lammps; no shell commands."""
    deck = build_deck(parse_study(STUDY, source="c.toml"), 400.0)
    text, resume = deck.render(), deck.render_resume()
    loop = text.split("label           chunk")[1]
    for cmd in ("write_restart   checkpoint.${ck}.restart", "variable        ckevery  equal 3e-09",
                "run             ${nrun} pre ${pre} post no", "variable        pre      string yes"):
        assert cmd in text
    assert loop.index('print           "" file checkpoint.${ck}.lammps') < loop.index("write_restart") \
        < loop.index('""" file checkpoint.${ckdone}.lammps')  # emptied before, filled after
    assert "shell" not in text and "shell" not in resume
    assert resume.index("read_restart    checkpoint.${ckuse}.restart") < resume.index("pair_style")
    for gone in ("create_atoms", "create_box", "velocity", "group", "region", "set"):
        assert f"\n{gone} " not in resume, gone  # held by the restart file
    assert resume.split("label           chunk")[1] == loop  # the same loop, to the end
    stock = parse_study(STUDY.replace('"coldspray"', '"stock"').replace("friction = 0.3", "friction = 0.0")
                        .split("[bonding]")[0].replace("absorbing_layer = 2e-6\n", ""), source="s.toml")
    assert "checkpoint" not in build_deck(stock, 400.0).render().split("# ---- run")[1]
    assert build_deck(stock, 400.0).render_resume() == ""


def test_a_log_resumed_by_hand_keeps_the_rows_of_the_resumed_run(tmp_path):
    """resume.lammps appended after a kill: the killed run's rows after the checkpoint step
    give way to the resumed run's (which may take other steps), each step once."""
    from coldspray.workflow.thermo import read_log
    head = "Step TIME ETOTAL_total\n"
    log = tmp_path / "log.lammps"
    log.write_text(head + "0 0 1\n25 1e-10 1\n" + head + "25 1e-10 1\n50 2e-10 9\n75 3e-10 9\n"
                   + head + "25 1e-10 1\n60 2.1e-10 2\n" + head + "60 2.1e-10 2\n85 3.1e-10 3\n")
    table = read_log(log)
    assert table["Step"].tolist() == [0, 25, 60, 85]
    assert table["ETOTAL_total"].tolist() == [1, 1, 2, 3]


@pytest.mark.lammps
@pytest.mark.plugin
@pytest.mark.mpi
def test_an_mpi_case_killed_mid_run_resumes_from_the_decks_checkpoint(tmp_path):
    """coldspray run --np 2, kill -9 after the deck's run loop wrote a checkpoint, run again:
    every channel of every group as in an uninterrupted --np 2 run."""
    from coldspray.workflow.checkpoint import find_deck
    from coldspray.workflow.lammps_env import plugin_dir
    from coldspray.workflow.store import Store
    from coldspray.workflow.sweep import run_study
    if plugin_dir() is None:
        pytest.skip("coldspray plugin not installed")
    study_file = tmp_path / "study.toml"
    study_file.write_text(STUDY)
    study = parse_study(STUDY, source=str(study_file))
    (reference,) = run_study(study, tmp_path / "clean", progress=False, np=2)
    assert reference.status == "ok", reference.cause
    clean = tmp_path / "clean" / "v0400"
    assert not list(clean.glob("checkpoint*")) and (clean / "resume.lammps").is_file()
    written = re.findall(r"^coldspray: checkpoint ([ab]) at step", (clean / "log.lammps").read_text(), re.M)
    assert written == ["a", "b", "a", "b"]  # at 3, 6, 9 and 12 ns

    out = tmp_path / "killed"
    case = out / "v0400"
    cmd = [sys.executable, "-m", "coldspray", "run", str(study_file), "--out", str(out), "--np", "2"]
    proc = subprocess.Popen(cmd + ["--quiet"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None and not _complete_slots(case):
        time.sleep(0.005)
    os.killpg(proc.pid, signal.SIGKILL)  # the whole process group: mpiexec and the ranks too
    proc.wait()
    time.sleep(0.5)
    saved = find_deck(case, build_deck(study, 400.0))
    assert saved is not None, "the run ended before its first checkpoint"
    assert 0.0 < saved.time < 15e-9 and "reached end time" not in (case / "log.lammps").read_text()

    again = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    assert f"400 m/s: resuming from its checkpoint at t = {saved.time * 1e9:.4g} ns" in again.stderr
    got = Store(out / "study.h5").read_case(400.0)
    assert got.status == "ok", got.cause
    np.testing.assert_array_equal(got.step, reference.step)  # each step once, none missing
    worst = 0.0
    for group, channels in reference.energy.items():
        for ch, ref in channels.items():
            scale = np.max(np.abs(ref)) or 1.0
            worst = max(worst, float(np.max(np.abs(got.energy[group][ch] - ref)) / scale))
    print(f"\nresumed at {saved.time:.4g} s (slot {saved.slot}, step {saved.step}); largest difference, resumed"
          f" vs uninterrupted --np 2, relative to the channel's peak: {worst:.3g}")
    assert worst <= 1e-6
    assert [f[:3] for f in got.frames] == [f[:3] for f in reference.frames]
    assert sorted(p.name for p in case.glob("dump.*.lammpstrj")) == [f"dump.{k}.lammpstrj" for k in range(4)]
    assert not list(case.glob("checkpoint*"))  # resumed and finished: the checkpoints are gone


@pytest.mark.lammps
@pytest.mark.plugin
@pytest.mark.mpi
def test_cases_on_partitions_killed_mid_run_resume_from_their_checkpoints(tmp_path):
    """coldspray run --partitions 2 (two cases at once, one rank each), kill -9, run again:
    the cases with a checkpoint resume (resume.lammps through the partition driver) and end as
    in an uninterrupted partition run."""
    from coldspray.workflow.checkpoint import find_deck
    from coldspray.workflow.lammps_env import plugin_dir
    from coldspray.workflow.store import Store
    from coldspray.workflow.sweep import run_study
    if plugin_dir() is None:
        pytest.skip("coldspray plugin not installed")
    text = STUDY.replace("velocities = [400.0]", "velocities = [380.0, 420.0]")
    study_file = tmp_path / "study.toml"
    study_file.write_text(text)
    study = parse_study(text, source=str(study_file))
    reference = run_study(study, tmp_path / "clean", progress=False, partitions=2)
    assert [r.status for r in reference] == ["ok", "ok"], [r.cause for r in reference]

    out = tmp_path / "killed"
    cases = [out / "v0380", out / "v0420"]
    cmd = [sys.executable, "-m", "coldspray", "run", str(study_file), "--out", str(out), "--partitions", "2"]
    proc = subprocess.Popen(cmd + ["--quiet"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None and not all(_complete_slots(c) for c in cases):
        time.sleep(0.005)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    time.sleep(0.5)
    saved = [find_deck(c, build_deck(study, v)) for c, v in zip(cases, (380.0, 420.0))]
    assert all(s is not None for s in saved), "the run ended before the checkpoints"

    again = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    for v, s in zip((380, 420), saved):
        assert f"{v} m/s: resuming from its checkpoint at t = {s.time * 1e9:.4g} ns" in again.stderr
    store = Store(out / "study.h5")
    worst = 0.0
    for ref in reference:
        got = store.read_case(ref.velocity)
        assert got.status == "ok", got.cause
        np.testing.assert_array_equal(got.step, ref.step)
        for group, channels in ref.energy.items():
            for ch, r in channels.items():
                worst = max(worst, float(np.max(np.abs(got.energy[group][ch] - r)) / (np.max(np.abs(r)) or 1.0)))
    print(f"\nresumed at {[s.time for s in saved]} s; largest difference vs uninterrupted partitions: {worst:.3g}")
    assert worst <= 1e-6


@pytest.mark.lammps
@pytest.mark.plugin
@pytest.mark.mpi
def test_a_deck_run_with_lmp_alone_resumes_by_hand_with_resume_lammps(tmp_path):
    """docs/cluster.md by hand: `mpiexec -n 2 lmp -in in.lammps`, then `lmp -log none -in
    resume.lammps` continues from the newer checkpoint (12 ns of 15; the folder as a kill after
    it leaves it), appending to the uncut log; read_log then gives the uninterrupted table."""
    from coldspray.workflow.lammps_env import plugin_dir
    from coldspray.workflow.runner import lmp_command, lmp_environment
    from coldspray.workflow.thermo import read_log
    if plugin_dir() is None:
        pytest.skip("coldspray plugin not installed")
    deck = build_deck(parse_study(STUDY, source="c.toml"), 400.0)
    (tmp_path / "in.lammps").write_text(deck.render())
    (tmp_path / "resume.lammps").write_text(deck.render_resume())
    for resume in (False, True):
        proc = subprocess.run(lmp_command(2, resume=resume), cwd=tmp_path, env=lmp_environment(),
                              capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stdout[-2000:]
        if not resume:
            whole = read_log(tmp_path / "log.lammps")
    text = (tmp_path / "log.lammps").read_text()
    assert re.search(r"^coldspray: resumed from checkpoint b at step \d+, time 1\.20\d+e-08 s$", text, re.M)
    assert text.count("\ncoldspray: reached end time") == 2  # one log, both runs
    again = read_log(tmp_path / "log.lammps")
    for col, values in whole.items():
        np.testing.assert_array_equal(again[col], values, err_msg=col)


def test_partner_tags_go_into_the_restart_file_so_a_stretched_body_resumes_bit_identically(tmp_path):
    """The partners of pair coldspray/tlsph are kept by atom tag (plugin/README.md, "Partners by
    atom tag"): a block stretched 1.3x along x has partners (two sites apart along x, 2.6
    spacings) beyond its neighbour cutoff (2.06 spacings). A run resumed from a restart file takes
    them from the file: its positions and velocities are those of the run that went on, bit for
    bit (partners taken again from the neighbour list would have lost them)."""
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), os.pardir, "plugin"))
    import testing_support as ts
    from test_plugin_partners import E, NU, RHO, SKIN, bar, stretch

    def state(lmp):
        n = lmp.extract_global("nlocal")
        order = np.argsort(np.array(lmp.numpy.extract_atom("id")[:n]))
        return (np.array(lmp.numpy.extract_atom("x")[:n])[order], np.array(lmp.numpy.extract_atom("v")[:n])[order])

    first = ts.new_lammps()
    bar(first)
    stretch(first, 1.3)
    first.command("run 20 post no")
    restart = tmp_path / "stretched.restart"
    first.command(f"write_restart {restart}")
    first.command("run 30 pre yes post no")
    whole = state(first)
    resumed = ts.new_lammps()
    resumed.commands_string("\n".join([
        f"read_restart {restart}", "newton off", "comm_modify vel yes", f"neighbor {SKIN} bin",
        "neigh_modify every 1 delay 0 check yes", "pair_style coldspray/tlsph",
        f"pair_coeff 1 1 rho0 {RHO} E {E} nu {NU} hg 10", "fix integ all coldspray/integrate safety 0.1",
        "variable losttotal equal f_integ[5]", "run 30 pre yes post no"]))
    again = state(resumed)
    assert ts.var(resumed, "losttotal") == 0
    assert abs(whole[1]).max() > 1.0    # the block is recoiling [m/s]
    for a, b in zip(whole, again):
        np.testing.assert_array_equal(a, b)


BOND_KEYWORDS = "bond_strain ${eb} bond_strength ${sc} bond_energy ${Gc}"  # of bond-pull-2d.lammps


def _bond_pull_from(restart, bonding=True):
    """LAMMPS with the blocks of plugin/examples/bond-pull-2d.lammps read from a restart file: its
    styles again (bonding or not) and fix coldspray/integrate, not run yet."""
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), os.pardir, "plugin"))
    import testing_support as ts
    bonds = " bond_strain 0.0 bond_strength 100e6 bond_energy 5.0" if bonding else ""
    lmp = ts.new_lammps()
    lmp.commands_string("\n".join([
        f"read_restart {restart}", "newton off", "comm_modify vel yes", "neighbor 2.01e-6 bin",
        "neigh_modify every 5 delay 0 check yes",
        "pair_style hybrid/overlay coldspray/tlsph coldspray/contact mu 0.0",
        "pair_coeff 1 1 coldspray/tlsph rho0 4500 E 100e9 nu 0.3 cp 612",
        "pair_coeff 2 2 coldspray/tlsph rho0 4500 E 100e9 nu 0.3 cp 612",
        f"pair_coeff * * coldspray/contact E 100e9{bonds}", "fix integ all coldspray/integrate safety 0.1"]))
    return lmp


def test_bond_slots_go_into_the_restart_file_so_a_bonded_interface_resumes_bit_identically(tmp_path):
    """The bond slots are state columns of fix coldspray/integrate only in a run that bonds
    (plugin/README.md, "State layout"); the restart file says how many columns it holds, so the
    fix has the slots as soon as it is defined again, before any init. Two blocks bonded along
    their interface (plugin/examples/bond-pull-2d.lammps), pulled apart into the softening branch
    (bonds damaged, not broken): the run resumed from the file matches the run that went on, bit
    for bit, in positions, velocities and every state column (bond partner, r_b, largest opening)."""
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), os.pardir, "plugin"))
    import testing_support as ts
    from lammps import LMP_SIZE_COLS, LMP_STYLE_ATOM, LMP_TYPE_ARRAY

    def state(lmp):
        n = lmp.extract_global("nlocal")
        order = np.argsort(np.array(lmp.numpy.extract_atom("id")[:n]))
        return (np.array(lmp.numpy.extract_atom("x")[:n])[order], np.array(lmp.numpy.extract_atom("v")[:n])[order],
                np.array(lmp.numpy.extract_fix("integ", LMP_STYLE_ATOM, LMP_TYPE_ARRAY))[order])

    first = ts.load_deck("bond-pull-2d.lammps")
    first.commands_string("unfix pull\nfix pull pull coldspray/setvel 0 0.25 0\nrun 12000 post no")
    restart = tmp_path / "bonded.restart"
    first.command(f"write_restart {restart}")
    first.command("run 300 pre yes post no")
    whole = state(first)
    assert ts.var(first, "bonds") == 10.0 and ts.var(first, "bd") > 0.0  # damaged, all still held
    resumed = _bond_pull_from(restart)
    assert resumed.extract_fix("integ", LMP_STYLE_ATOM, LMP_SIZE_COLS) == 74  # from the file, before init
    resumed.commands_string("fix hold held coldspray/setvel 0 0 0\nfix pull pull coldspray/setvel 0 0.25 0\n"
                            "run 300 pre yes post no")
    again = state(resumed)
    assert np.count_nonzero(whole[2][:, 38::3]) == 20    # 10 bonds, each in both particles' slots
    for a, b in zip(whole, again):
        np.testing.assert_array_equal(a, b)


def test_a_restart_file_without_bond_slots_resumes_into_a_bonding_run(tmp_path):
    """A run without bonding writes 38 state columns a particle; resumed with bond keywords, the
    fix reads the 38 and its init adds the 12 slots, and the touching interface pairs bond at the
    first force call, as in a bonding run started afresh (10 bonds, plugin/examples/bond-pull-2d)."""
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), os.pardir, "plugin"))
    import testing_support as ts
    from lammps import LMP_SIZE_COLS, LMP_STYLE_ATOM
    plain = tmp_path / "no-bond-2d.lammps"
    text = open(os.path.join(ts.EXAMPLES, "bond-pull-2d.lammps")).read()
    assert BOND_KEYWORDS in text
    plain.write_text(text.replace(BOND_KEYWORDS, ""))
    first = ts.load_deck(str(plain))
    first.command("run 10 post no")
    assert first.extract_fix("integ", LMP_STYLE_ATOM, LMP_SIZE_COLS) == 38
    restart = tmp_path / "plain.restart"
    first.command(f"write_restart {restart}")
    resumed = _bond_pull_from(restart)
    assert resumed.extract_fix("integ", LMP_STYLE_ATOM, LMP_SIZE_COLS) == 38  # as the file holds
    resumed.commands_string("compute en all coldspray/energy\ncompute nb all reduce sum c_en[18]\n"
                            "variable bonds equal c_nb\nrun 0 post no")
    assert resumed.extract_fix("integ", LMP_STYLE_ATOM, LMP_SIZE_COLS) == 74
    assert ts.var(resumed, "bonds") == 20.0  # 10 bonds, each counted by both of its particles
    unbonded = _bond_pull_from(restart, bonding=False)
    unbonded.command("run 0 post no")
    assert unbonded.extract_fix("integ", LMP_STYLE_ATOM, LMP_SIZE_COLS) == 38
