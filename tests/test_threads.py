# SPDX-License-Identifier: GPL-2.0-or-later
"""OpenMP threads of the plugin (`coldspray run --threads N`): the thread count is refused when it
is not an integer >= 1, reaches LAMMPS (the plugin logs it), and does not change the results: the
threaded passes gather every sum in the order the one-thread scatter adds it (plugin/README.md,
"Threads"), so the end state is bit-identical. Energies in J/m (2D, per metre of thickness)."""
from __future__ import annotations

import os
import subprocess
import sys

import pytest
from conftest import disc_study_text

from coldspray import api
from coldspray.cli import main
from coldspray.workflow.errors import StudyError


@pytest.mark.parametrize("bad", [0, -2, 1.5, True, "2"])
def test_threads_out_of_range_is_refused_naming_the_option(bad):
    with pytest.raises(StudyError) as err:
        api.check_options(threads=bad)
    assert "--threads" in str(err.value) and repr(bad) in str(err.value)
    assert "integer >= 1" in str(err.value)


def test_cli_refuses_threads_zero_before_running(tmp_path, capsys):
    assert main(["run", "seed-2d", "--threads", "0", "--out", str(tmp_path / "out")]) != 0
    err = capsys.readouterr().err
    assert "--threads" in err and "value 0 is out of range" in err
    assert not (tmp_path / "out").exists()  # refused before anything was written


def test_jobscript_asks_for_the_threads(tmp_path):
    text = api.jobscript("seed-3d", tmp_path / "out", np=4, threads=3)
    assert "#SBATCH --cpus-per-task=3" in text
    assert "export OMP_NUM_THREADS=3" in text
    assert "--np 4" in text and "--threads 3" in text
    one = api.jobscript("seed-3d", tmp_path / "out", np=4)
    assert "#SBATCH --cpus-per-task=1" in one and "export OMP_NUM_THREADS=1" in one


# Ti disc at 700 m/s on a Ti6Al4V block with friction and an absorbing layer: plastic pairs
# (dissipative hourglass control), contact with friction heating and the absorbing fix all run on
# the threads; 14 ns reaches the rebound.
STUDY = disc_study_text("threads-2d", "Ti", "Ti6Al4V", "[700.0]", "14e-9", depth="8e-6",
                        substrate_extra="absorbing_layer = 2e-6\n",
                        rest="[contact]\nfriction = 0.3\n[numerics]\nparticles_per_diameter = 8\n"
                             "chunk_steps = 50\nframes = 1\n")
CHANNELS = ("ALLKE", "ALLSE", "ALLPD", "ALLVD", "ALLAE", "ALLFD", "ALLCE", "ALLWK", "ETOTAL")


@pytest.mark.lammps
@pytest.mark.plugin
def test_two_threads_give_the_end_state_of_one(tmp_path):
    """The workflow's own run (in this process, as `coldspray run --threads N` does): equal end-state
    energy channels; the log shows the threads were used."""
    path = tmp_path / "study.toml"
    path.write_text(STUDY)
    study = api.load_study(path)
    ends = {}
    for n in (1, 2):
        (case,) = api.run_study(study, tmp_path / f"t{n}", progress=False, threads=n)
        assert case.status == "ok", case.cause
        log = (tmp_path / f"t{n}" / "v0700" / "log.lammps").read_text()
        assert f"coldspray: {n} OpenMP thread(s) per MPI rank" in log
        ends[n] = case
    one, two = ends[1].energy["total"], ends[2].energy["total"]
    assert list(ends[1].step) == list(ends[2].step) and ends[1].time[-1] == ends[2].time[-1]  # the same steps
    assert one["ALLPD"][-1] > 0.05 * one["ALLKE"][0]  # a plastic impact
    assert one["ALLFD"][-1] > 0.0 and one["ALLWK"][-1] != 0.0  # friction and the absorbing layer
    for ch in CHANNELS:
        a, b = one[ch][-1], two[ch][-1]
        assert a == b, f"{ch}: {a!r} on 1 thread, {b!r} on 2"


@pytest.mark.lammps
@pytest.mark.plugin
@pytest.mark.parametrize("shear", ["none", "flow"])
def test_threads_are_bit_identical_in_every_particle(tmp_path, shear):
    """The plugin's disc deck on the bare lmp binary: positions, velocities, forces and the energy
    channels of every particle written with 17 digits are the same bytes on 1 and 3 threads, with
    Coulomb friction and with its shear limit (`shearlimit flow`, the ghosts' flow stress by
    forward communication)."""
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "plugin"))
    import testing_support as ts
    so, _ = ts.build_plugin()
    deck = os.path.join(ts.EXAMPLES, "disc-impact-2d.lammps")
    dumps = {}
    for n in (1, 3):
        drv = tmp_path / f"drv{n}.lammps"
        drv.write_text(f"include {deck}\nwrite_dump all custom end{n}.dump id x y vx vy fx fy c_en[1] c_en[2] "
                       "c_en[3] c_en[4] c_en[7] c_en[9] modify sort id format float %.17g\n")
        env = dict(os.environ, OMP_NUM_THREADS=str(n),
                   LD_LIBRARY_PATH=os.path.join(sys.prefix, "lib") + ":" + os.environ.get("LD_LIBRARY_PATH", ""))
        env.pop("LAMMPS_PLUGIN_PATH", None)
        res = subprocess.run([ts.lmp_binary(), "-in", drv.name, "-log", f"log{n}", "-nocite", "-screen", "none",
                              "-var", "plugin", so, "-var", "v0", "700", "-var", "nsteps", "1500",
                              "-var", "shear", shear],
                             cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
        assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
        assert f"coldspray: {n} OpenMP thread(s) per MPI rank" in (tmp_path / f"log{n}").read_text()
        dumps[n] = (tmp_path / f"end{n}.dump").read_text()
    rows = dumps[1].splitlines()[9:]
    assert len(rows) > 100 and any(float(r.split()[8]) > 0.0 for r in rows)  # plastic work booked
    assert dumps[1] == dumps[3]


def test_oversubscribed_threads_wait_passively(monkeypatch):
    """More threads x ranks than cores: the OpenMP threads sleep instead of spinning while they
    wait (spinning took the cores from the threads they waited for: 510 s against 22 s, 2D case
    on 2 ranks x 2 threads on 2 loaded cores); a caller's own OMP_WAIT_POLICY is kept."""
    from coldspray.workflow.runner import lmp_environment
    monkeypatch.delenv("OMP_WAIT_POLICY", raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: 4)
    assert lmp_environment(2, ranks=4)["OMP_WAIT_POLICY"] == "passive"
    assert lmp_environment(2, ranks=4)["OMP_NUM_THREADS"] == "2"
    assert "OMP_WAIT_POLICY" not in lmp_environment(2, ranks=2)  # 4 threads on 4 cores: spin
    assert "OMP_WAIT_POLICY" not in lmp_environment(1, ranks=8)  # no threads to wait
    monkeypatch.setenv("OMP_WAIT_POLICY", "active")
    assert lmp_environment(2, ranks=4)["OMP_WAIT_POLICY"] == "active"


@pytest.mark.lammps
@pytest.mark.plugin
@pytest.mark.mpi
def test_hybrid_ranks_and_threads_give_the_end_state_of_ranks_alone(tmp_path):
    """`--np 2 --threads 2` (the deck file on 2 MPI ranks of 2 threads each) ends as `--np 2`."""
    path = tmp_path / "study.toml"
    path.write_text(STUDY)
    study = api.load_study(path)
    ends = {}
    for n in (1, 2):
        (case,) = api.run_study(study, tmp_path / f"t{n}", progress=False, np=2, threads=n)
        assert case.status == "ok", case.cause
        log = (tmp_path / f"t{n}" / "v0700" / "log.lammps").read_text()
        assert f"coldspray: {n} OpenMP thread(s) per MPI rank" in log
        ends[n] = case.energy["total"]
    for ch in CHANNELS:
        assert ends[1][ch][-1] == ends[2][ch][-1], ch
