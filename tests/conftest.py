# SPDX-License-Identifier: GPL-2.0-or-later
"""Shared fixtures: small studies written as TOML text, and one real LAMMPS run per session."""
from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def load_bench(name: str):
    """The module of bench/<name>.py (bench scripts are not a package): its functions under test."""
    import importlib.util
    spec = importlib.util.spec_from_file_location(f"bench_{name}", ROOT / "bench" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod

# An elastic copy of Ti (yield stress 20 GPa, never reached at 50 m/s) as a study-local
# material, so a low-velocity impact is purely elastic and must conserve ETOTAL.
ELASTIC_MATERIAL = """
[materials.Ti-elastic]
description = "Ti (seed Table 1) with a 20 GPa yield stress: stays elastic"
density              = { value = 4.54,    unit = "g/cm^3",   source = "seed Table 1" }
poisson_ratio        = { value = 0.3,     unit = "1",        source = "seed Table 1" }
shear_modulus        = { value = 44.0,    unit = "GPa",      source = "seed Table 1" }
specific_heat        = { value = 452.0,   unit = "J/(kg*K)", source = "seed Table 1" }
thermal_conductivity = { value = 16.3,    unit = "W/(m*K)",  source = "seed Table 1" }
jc_A                 = { value = 20000.0, unit = "MPa",      source = "test: elastic" }
jc_B                 = { value = 0.0,     unit = "MPa",      source = "test: elastic" }
jc_n                 = { value = 0.32,    unit = "1",        source = "seed Table 1" }
jc_m                 = { value = 0.55,    unit = "1",        source = "seed Table 1" }
jc_C                 = { value = 0.0,     unit = "1",        source = "test: elastic" }
jc_epdot0            = { value = 1.0,     unit = "1/s",      source = "JC83" }
T_melt               = { value = 1811.0,  unit = "K",        source = "seed Table 1" }
T_trans              = { value = 298.0,   unit = "K",        source = "seed Table 1" }
jc_d1                = { value = -0.09,   unit = "1",        source = "seed Table 1" }
jc_d2                = { value = 0.27,    unit = "1",        source = "seed Table 1" }
jc_d3                = { value = 0.48,    unit = "1",        source = "seed Table 1" }
jc_d4                = { value = 0.014,   unit = "1",        source = "seed Table 1" }
jc_d5                = { value = 3.87,    unit = "1",        source = "seed Table 1" }
eos_c0               = { value = 4700.0,  unit = "m/s",      source = "seed Table 1" }
eos_s                = { value = 1.489,   unit = "1",        source = "seed Table 1" }
eos_gamma0           = { value = 1.97,    unit = "1",        source = "seed Table 1" }
"""


def lock_holder(folder: Path) -> subprocess.Popen:
    """Another process holding coldspray's output lock on `folder` (until killed); returns once
    it holds it. Kill and wait for it in the test's `finally`."""
    holder = subprocess.Popen([sys.executable, "-c", (
        "import sys, time; from pathlib import Path\n"
        "from coldspray.workflow.lock import output_lock\n"
        f"with output_lock(Path({str(folder)!r})):\n"
        "    print('locked', flush=True); time.sleep(60)\n")], stdout=subprocess.PIPE, text=True)
    if holder.stdout.readline().strip() != "locked":
        holder.kill()
        holder.wait()
        raise RuntimeError(f"the lock holder for {folder} did not take the lock")
    return holder


def disc_study_text(name: str, particle: str, substrate: str, velocities: str, end_time: str, *,
                    depth: str = "10e-6", substrate_extra: str = "", rest: str = "") -> str:
    """A 2D study of one 8 um disc on a 24 um wide block of the coldspray engine, the small case
    the LAMMPS tests run. Values are TOML text as written (velocities "[300.0, 700.0]"); `rest`
    follows the [substrate] table ([contact], [numerics], ...), `substrate_extra` goes inside it."""
    return (f'\n[study]\nname = "{name}"\nengine = "coldspray"\ndimension = 2\nvelocities = {velocities}\n'
            f'end_time = {end_time}\n[geometry]\nlayout = "single"\n[geometry.single]\nmaterial = "{particle}"\n'
            f'diameter = 8e-6\nstandoff = 0.1e-6\n[substrate]\nmaterial = "{substrate}"\nwidth = 24e-6\n'
            f'depth = {depth}\n{substrate_extra}{rest}')


def elastic_study_text(velocity: float = 50.0, end_time: float = 40e-9) -> str:
    """A single elastic Ti disc (8 SPH particles across) on an elastic Ti block: ~300 particles."""
    return textwrap.dedent(f"""
        [study]
        name = "elastic-2d"
        engine = "stock"
        dimension = 2
        velocities = [{velocity}]
        end_time = {end_time}

        [geometry]
        layout = "single"
        [geometry.single]
        material = "Ti-elastic"
        diameter = 8e-6
        standoff = 0.1e-6

        [substrate]
        material = "Ti-elastic"
        width = 24e-6
        depth = 8e-6

        [numerics]
        particles_per_diameter = 8
        chunk_steps = 25
        frames = 2
        """) + ELASTIC_MATERIAL


@pytest.fixture
def write_study(tmp_path):
    def _write(text: str, name: str = "study.toml") -> Path:
        p = tmp_path / name
        p.write_text(text)
        return p
    return _write


@pytest.fixture(scope="session")
def elastic_run(tmp_path_factory):
    """Run the elastic study once through the workflow (real LAMMPS); share the folder."""
    pytest.importorskip("lammps")
    from coldspray.workflow.config import parse_study
    from coldspray.workflow.sweep import run_study

    out = tmp_path_factory.mktemp("elastic") / "out"
    study = parse_study(elastic_study_text(), source="elastic-2d.toml")
    cases = run_study(study, out, progress=False)
    return study, out, cases


@pytest.fixture(scope="session")
def sweep_run(tmp_path_factory):
    """Three velocities of the elastic study (enough for a window), run once per session."""
    pytest.importorskip("lammps")
    from coldspray.workflow.config import parse_study
    from coldspray.workflow.sweep import run_study

    out = tmp_path_factory.mktemp("sweep") / "out"
    text = elastic_study_text(end_time=20e-9).replace("velocities = [50.0]", "velocities = [20.0, 50.0, 80.0]")
    study = parse_study(text, source="sweep.toml")
    return study, out, run_study(study, out, progress=False, jobs=2)


@pytest.fixture(scope="session")
def plugin_built():
    """The coldspray plugin built once per session, for the tests that run its example decks
    (through plugin/testing_support.py); skipped with the reason if it cannot be built."""
    sys.path.insert(0, str(ROOT / "plugin"))
    import testing_support as ts

    try:
        ts.build_plugin()
    except Exception as exc:  # pragma: no cover
        pytest.skip(f"plugin could not be built: {exc}")


# Fixtures that run the real LAMMPS: a test using one must carry the `lammps` marker, so that
# `make test-fast` (-m "not lammps ...") never starts LAMMPS.
LAMMPS_FIXTURES = {"elastic_run", "sweep_run", "short_sweep"}


def pytest_collection_modifyitems(config, items):
    unmarked = [item.nodeid for item in items
                if LAMMPS_FIXTURES & set(getattr(item, "fixturenames", ()))
                and item.get_closest_marker("lammps") is None]
    if unmarked:
        raise pytest.UsageError("tests that run LAMMPS through a fixture need @pytest.mark.lammps: "
                                + ", ".join(unmarked))
    # The `slow` tests first (stable sort: otherwise in file order). Under pytest-xdist's worksteal
    # schedule (`make test`) a worker starts on them at once while the other takes the short
    # tests, instead of the last minutes waiting on a long test that started last.
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)
