# SPDX-License-Identifier: GPL-2.0-or-later
"""docs/tutorial.md runs as written: its TOML block saved as tiny.toml, its Python blocks run in
order as one plain script (no __main__ guard) in an empty folder; then the Python blocks of
docs/results-format.md run on the folder the tutorial wrote."""
import re
import resource
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

pytestmark = pytest.mark.lammps


def blocks(doc: str, lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", (ROOT / "docs" / doc).read_text(), re.S)


def run_script(folder: Path, name: str, code: str) -> str:
    (folder / name).write_text(code)
    proc = subprocess.run([sys.executable, name], cwd=folder, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc.stdout


def child_cpu_seconds() -> float:
    """User + system CPU time [s] of the finished child processes (the script and its sweep
    workers). CPU, not wall time: the cost stays the same when other tests share the cores."""
    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


def test_tutorial_and_post_processing_examples_run(tmp_path):
    (toml,) = blocks("tutorial.md", "toml")
    (tmp_path / "tiny.toml").write_text(toml)
    start = child_cpu_seconds()
    out = run_script(tmp_path, "tutorial.py", "\n".join(blocks("tutorial.md", "python")))
    cpu = child_cpu_seconds() - start
    assert "refused:" in out and "numerics.particles_per_diameter" in out
    assert out.count(" m/s  ok  energy balance") == 3, out
    for made in ("in.lammps", "energies_900.png", "results/tiny/study.h5", "results/tiny/report.html"):
        assert (tmp_path / made).exists(), made
    assert cpu < 60, f"the tutorial should stay cheap; took {cpu:.0f} s of CPU"
    post = blocks("results-format.md", "python")
    assert post, "results-format.md has no Python example"
    out = run_script(tmp_path, "post.py", "\n".join(post))
    assert (tmp_path / "results/tiny/v0900/paraview/frames.pvd").exists()
