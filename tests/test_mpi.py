# SPDX-License-Identifier: GPL-2.0-or-later
"""Real MPI runs: 2 ranks of the wheel's lmp through the mpich wheel's mpiexec."""
import shlex
import subprocess

import numpy as np
import pytest

from conftest import elastic_study_text
from coldspray.cli import main
from coldspray.workflow.config import parse_study
from coldspray.workflow.store import Store
from coldspray.workflow.sweep import run_study

pytestmark = [pytest.mark.lammps, pytest.mark.mpi]


def test_two_ranks_agree_with_one(tmp_path):
    study = parse_study(elastic_study_text(end_time=10e-9), source="e.toml")
    one = run_study(study, tmp_path / "np1", progress=False)[0]
    two = run_study(study, tmp_path / "np2", progress=False, np=2)[0]
    assert two.status == "ok", two.cause
    for ch in ("ALLKE", "ALLIE", "ETOTAL"):
        a, b = one.energy["total"][ch][-1], two.energy["total"][ch][-1]
        assert b == pytest.approx(a, rel=5e-3), ch
    assert len(two.frames) == 3  # dump.0 plus the deck's own frames, listed from frames.txt


def test_generated_jobscript_command_runs_with_two_ranks(tmp_path, capsys):
    study_file = tmp_path / "e.toml"
    study_file.write_text(elastic_study_text(end_time=6e-9))
    script = tmp_path / "job.sh"
    out = tmp_path / "out"
    assert main(["jobscript", str(study_file), "--scheduler", "slurm", "--np", "2",
                 "--out", str(out), "-o", str(script)]) == 0
    text = script.read_text()
    assert "#SBATCH --ntasks=2" in text and "srun -n {np}" in text
    line = [ln for ln in text.splitlines() if " run " in ln][0]
    words = shlex.split(line)
    words[words.index("--launcher") + 1] = "{mpiexec} -n {np}"  # no srun on this machine
    proc = subprocess.run(words, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    case = Store(out / "study.h5").read_case(50.0)
    assert case.status == "ok" and np.isfinite(case.energy_error)


def test_partitions_run_every_case_like_a_serial_sweep(tmp_path):
    """Three velocities on two LAMMPS partitions of one MPI job: each case's arrays equal a
    serial run's (index variables are reset between the cases a partition takes)."""
    text = elastic_study_text(end_time=6e-9).replace("velocities = [50.0]", "velocities = [30.0, 50.0, 70.0]")
    study = parse_study(text, source="e.toml")
    serial = run_study(study, tmp_path / "serial", progress=False)
    parts = run_study(study, tmp_path / "parts", progress=False, partitions=2)
    for a, b in zip(serial, parts):
        assert b.status == "ok", b.cause
        np.testing.assert_array_equal(a.energy["total"]["ETOTAL"], b.energy["total"]["ETOTAL"])
    assert not (tmp_path / "parts" / "tmp.lammps.variable").exists()


def test_nonlocal_damage_on_two_ranks_agrees_with_one(tmp_path):
    """The nonlocal damage average reads its partners' increments across rank boundaries (a
    forward communication of its own): 2 ranks fail the same SPH particles as 1 and book the
    same energies (measured: equal counts, ALLVD within 1e-12 relative)."""
    import glob

    from conftest import disc_study_text
    from coldspray.analysis.dumps import read_frame
    text = disc_study_text("ti-fast", "Ti", "Ti6Al4V", "[1000.0]", "10e-9", depth="8e-6",
                           rest="[numerics]\nparticles_per_diameter = 8\nchunk_steps = 25\nframes = 2\n"
                                "damage_width = 1.5e-6\n")
    study = parse_study(text, source="n.toml")
    runs = {}
    for n in (1, 2):
        (case,) = run_study(study, tmp_path / f"np{n}", progress=False, np=n)
        assert case.status == "ok", case.cause
        frame = read_frame(sorted(glob.glob(str(tmp_path / f"np{n}" / "v1000" / "dump.*.lammpstrj")))[-1])
        runs[n] = (int(np.count_nonzero(frame["c_dmg"] >= 1.0)), case.energy["total"])
    assert runs[1][0] == runs[2][0] > 0
    for ch in ("ALLDMD", "ALLVD", "ALLPD", "ETOTAL"):
        assert runs[2][1][ch][-1] == pytest.approx(runs[1][1][ch][-1], rel=1e-9), ch
