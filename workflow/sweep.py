# SPDX-License-Identifier: GPL-2.0-or-later
"""Run every velocity of a study into one output folder and one study.h5.

Finished velocities already in study.h5 are not recomputed, so running the same command again
after an interruption resumes the sweep.
"""
from __future__ import annotations

import logging
import os
from pathlib import Path

from coldspray.version import __version__
from .config import LEGACY_NUMERICS, Study
from .deck import build_deck
from .engines import get_engine
from .errors import StudyError
from .lammps_env import lammps_version
from .results import case_from_table
from .runner import run_deck
from .store import FORMAT, CaseData, Store, case_key
from .thermo import read_log

log = logging.getLogger(__name__)

# What decides the numbers of a stored case. A folder is resumed only when all of these match;
# the package version is not among them, so a release that changes neither the store format nor
# the study's meaning nor the engine reopens earlier folders.
RESUME_KEYS = {
    "format": "the study.h5 layout",
    "digest": "the validated study (geometry, materials, numerics, end time; not the velocities)",
    "engine": "the engine",
    "lammps_version": "the LAMMPS version",
}


def check_output_folder(study: Study, out: Path) -> None:
    """Refuse an output folder that cannot be one, before anything is created."""
    out = Path(out)
    if "\0" in str(out):
        raise StudyError("a path may not hold a NUL character", source=repr(str(out)))
    if out.exists() and not out.is_dir():
        raise StudyError("exists and is not a folder", source=str(out))
    parent = out if out.exists() else _existing_parent(out)
    if not parent.is_dir():
        raise StudyError(f"cannot create the output folder: {parent} is a file, not a folder",
                         source=str(out))
    if not os.access(parent, os.W_OK):
        raise StudyError("output folder is not writable; choose another --out", source=str(parent))
    get_engine(study.engine).check_available(study)
    for name in ("study.h5",) + tuple(case_key(v) for v in study.velocities):
        if (out / name).is_symlink():
            raise StudyError(f"{name} is a symbolic link: a run writes only inside its output "
                             "folder; remove the link or give another --out", source=str(out))
        if name != "study.h5" and (out / name).exists() and not (out / name).is_dir():
            raise StudyError(f"{name} is a file where the case folder belongs; remove it or "
                             "give another --out", source=str(out))


def prepare_output(study: Study, out: Path) -> Store:
    """Create or reopen the output folder; refuse one whose cases were computed differently
    (RESUME_KEYS: store format, study digest, engine, LAMMPS version). The velocity list is not
    compared: new velocities join the folder (extending a study)."""
    out = Path(out)
    check_output_folder(study, out)
    store = Store(out / "study.h5")
    attrs = _store_attrs(study)
    if store.exists():
        if check_resume(study, store):  # a folder of an earlier release, same set-up
            store.set_attrs({"digest": attrs["digest"], "setup": attrs["setup"]})
        return store
    out.mkdir(parents=True, exist_ok=True)
    store.create(attrs=attrs, config_text=study.text)
    return store


def check_resume(study: Study, store: Store) -> bool:
    """Refuse (StudyError) a study.h5 whose cases were computed with another set-up, naming
    each differing field with both values; read-only. Returns True when the folder was written
    by an earlier release (its digest included the velocity list) and has the same set-up."""
    old = store.attrs()
    new = dict(_store_attrs(study), format=FORMAT)
    for key, what in RESUME_KEYS.items():
        if key == "digest" or old.get(key) == new[key]:
            continue
        raise StudyError(
            f"cannot resume: {what} differs ({key} = {old.get(key)!r} in the folder, "
            f"{new[key]!r} in this run); results of different set-ups are not mixed: "
            "give a new --out folder", source=str(store.path))
    if old.get("digest") == new["digest"]:
        return False
    stored = _stored_setup(store, old)
    diffs = setup_differences(stored, study.setup())
    if not diffs and "setup" in old:  # same fields, different hash: cannot be told apart
        diffs = [f"digest: {old.get('digest')!r} in the folder, {new['digest']!r} in this run"]
    if diffs:
        shown = "; ".join(diffs[:5]) + (f"; and {len(diffs) - 5} more" if len(diffs) > 5 else "")
        raise StudyError(
            f"cannot resume: the study's set-up differs ({shown}); results of different "
            "set-ups are not mixed: use the folder's settings, or give a new --out folder "
            "(new velocities alone may join a folder)", source=str(store.path))
    if "setup" in old:
        return False
    # an earlier release's folder: its digest hashed the set-up and the velocity list of its
    # first run; only a match confirms that the code's defaults and the material library
    # (which its stored text does not hold) are the same as now
    if not any(legacy_digest(study, vs) == old.get("digest") for vs in _first_lists(store)):
        raise StudyError("cannot resume: this folder was written by an earlier release and its "
                         "set-up cannot be confirmed (defaults or material values may have "
                         "changed since); give a new --out folder", source=str(store.path))
    return True


def legacy_digest(study: Study, velocities) -> str:
    """The digest of releases before the velocity list was left out of it."""
    import hashlib
    import json
    payload = dict(study.setup(), velocities=[float(v) for v in velocities])
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:16]


def _first_lists(store: Store):
    """Velocity lists an earlier release's first run may have had: the stored study file's, and
    the stored cases' (ascending)."""
    import tomllib
    try:
        listed = tomllib.loads(store.config_text()).get("study", {}).get("velocities")
    except (tomllib.TOMLDecodeError, AttributeError):
        listed = None
    if isinstance(listed, list):
        try:
            yield [round(float(v), 3) for v in listed]
        except (TypeError, ValueError):
            pass
    yield store.cases()


def _stored_setup(store: Store, attrs: dict) -> dict:
    """The set-up the folder's cases were computed with: the 'setup' attribute, or (folders
    of earlier releases) the stored study text validated again."""
    import json

    from .config import parse_study
    if "setup" in attrs:
        return json.loads(attrs["setup"])
    if attrs.get("rebuilt_from"):
        raise StudyError("cannot resume: this study.h5 was rebuilt from log.lammps files and does "
                         "not know the study it was run with; give a new --out folder",
                         source=str(store.path))
    try:
        return parse_study(store.config_text(), source=f"{store.path}:/config").setup()
    except StudyError as exc:
        raise StudyError(f"cannot resume: the study stored in the folder is not valid with this "
                         f"version ({exc}); give a new --out folder", source=str(store.path)) from None


def setup_differences(old: dict, new: dict, prefix: str = "") -> list[str]:
    """'field: A in the folder, B in this run' for every leaf of two Study.setup() dicts that
    differs (numerics.timestep_safety, particles[0].diameter, materials.Ti.density, ...)."""
    out = []
    if isinstance(old, dict) and isinstance(new, dict):
        for key in sorted(set(old) | set(new)):
            name = f"{prefix}.{key}" if prefix else str(key)
            legacy = LEGACY_NUMERICS.get(key) if prefix == "numerics" else None
            if key not in old:
                was = f"{_shown(legacy)} in the folder (no key: its value then)" if legacy else "absent in the folder"
                out.append(f"{name}: {was}, {_shown(new[key])} in this run")
            elif key not in new:
                now = f"{_shown(legacy)} in this run (no key: its value then)" if legacy else "absent in this run"
                out.append(f"{name}: {_shown(old[key])} in the folder, {now}")
            else:
                out += setup_differences(old[key], new[key], name)
    elif isinstance(old, list) and isinstance(new, list) and len(old) == len(new):
        for i, (a, b) in enumerate(zip(old, new)):
            out += setup_differences(a, b, f"{prefix}[{i}]")
    elif old != new:
        out.append(f"{prefix}: {_shown(old)} in the folder, {_shown(new)} in this run")
    return out


def _shown(value) -> str:
    from .errors import one_line
    if isinstance(value, float):
        return f"{value:.10g}"
    if isinstance(value, list):
        return "[" + ", ".join(_shown(v) for v in value) + "]"
    return one_line(repr(value) if isinstance(value, str) else str(value))


def _store_attrs(study: Study) -> dict:
    engine_version = get_engine(study.engine).version_text()
    import json
    return {"study": study.name, "digest": study.digest(),
            "setup": json.dumps(study.setup(), sort_keys=True), "engine": study.engine,
            "engine_version": engine_version,
            "dimension": study.dimension, "energy_unit": study.energy_unit,
            "coldspray_version": __version__, "lammps_version": lammps_version()}


def _existing_parent(p: Path) -> Path:
    p = p.absolute()
    while not p.exists():
        p = p.parent
    return p


def run_study(study: Study, out: Path, *, progress: bool = True, jobs: int = 1, np: int = 1,
              launcher: str | None = None, partitions: int = 0, threads: int = 1) -> list[CaseData]:
    """Run the velocities not yet finished in `out`; `jobs` > 1 runs that many cases at once,
    each in its own single-rank process; `np` > 1 runs each case on that many MPI ranks (the
    deck file through the wheel's lmp and `launcher`); `partitions` > 0 runs the cases as that
    many LAMMPS partitions of `np` ranks each in one MPI job; every case (every rank with `np` > 1)
    runs the plugin's loops on `threads` OpenMP threads. Only this process writes study.h5, and
    only one run at a time writes into `out` (workflow.lock)."""
    from .lock import output_lock
    from .runner import check_threads
    check_threads(threads)
    out = Path(out)
    check_output_folder(study, out)
    out.mkdir(parents=True, exist_ok=True)
    with output_lock(out):
        Store(out / "study.h5").remove_stale_temporaries()
        return _run_locked(study, out, progress=progress, jobs=jobs, np=np, launcher=launcher,
                           partitions=partitions, threads=threads)


def _run_locked(study: Study, out: Path, *, progress: bool, jobs: int, np: int,
                launcher: str | None, partitions: int, threads: int = 1) -> list[CaseData]:
    store = prepare_output(study, out)
    done = {v: store.read_case(v) for v in study.velocities if store.status(v) == "ok"}
    build = check_builds(study, store, done)
    for v in done:
        log.info("%g m/s already in %s: not recomputed", v, store.path)
    todo = [v for v in study.velocities if v not in done]
    if progress:
        _say_resumed(study, out, todo, single_rank=np == 1 and partitions == 0)
    jobs = max(1, min(jobs, len(todo)))
    if partitions > 0 and todo:
        from .runner import run_partitions
        runs = run_partitions({v: build_deck(study, v) for v in todo}, Path(out),
                              partitions=min(partitions, len(todo)), ranks=np, launcher=launcher,
                              progress=progress, threads=threads)
        for v in todo:
            done[v] = _finish(study, store, v, runs[v])
    elif np > 1:
        from .runner import run_deck_mpi
        for v in todo:
            run = run_deck_mpi(build_deck(study, v), Path(out) / case_key(v), np=np, launcher=launcher,
                               progress=progress, label=f"{v:6g} m/s, {np} ranks", threads=threads,
                               expect_build=build)
            done[v] = _finish(study, store, v, run)
    elif jobs == 1:
        for v in todo:
            done[v] = _finish(study, store, v, _run_one(study, v, Path(out), progress, threads, build))
    else:
        done.update(_run_parallel(study, store, todo, Path(out), jobs, progress, threads, build))
    return [done[v] for v in study.velocities]


def _say_resumed(study: Study, out: Path, todo, single_rank: bool) -> None:
    """Name the cases that continue from a checkpoint (workflow/checkpoint.py): the runner's
    own for single-rank runs, the deck file's run loop's for MPI and partition runs."""
    import sys

    from .checkpoint import find, find_deck
    for v in todo:
        folder, deck = Path(out) / case_key(v), build_deck(study, v)
        saved = find(folder, deck) if single_rank else find_deck(folder, deck)
        if saved is not None:
            print(f"{v:g} m/s: resuming from its checkpoint at t = {saved.time * 1e9:.4g} ns "
                  f"(step {saved.step})", file=sys.stderr)
        elif (find_deck(folder, deck) if single_rank else find(folder, deck)) is not None:
            kind, other = ("an MPI run", "--np > 1 or --partitions") if single_rank else \
                ("a single-rank run", "--np 1, no --partitions")
            print(f"{v:g} m/s: has a checkpoint of {kind}, which only such runs ({other}) "
                  "resume from: starting again", file=sys.stderr)


def _run_one(study: Study, v: float, out: Path, progress: bool, threads: int = 1,
             build: str | None = None):
    deck = build_deck(study, v)
    return run_deck(deck, out / case_key(v), progress=progress, label=f"{v:6g} m/s", threads=threads,
                    expect_build=build)


def check_builds(study: Study, store: Store, done: dict) -> str:
    """The build the study runs on now; refuses (StudyError) a folder whose finished cases ran
    on another plugin build: a rebuilt plugin (`pip install` after a change of its C++) must not
    join its results to the old ones. Cases of folders written before builds were recorded
    carry none and are not refused."""
    build = get_engine(study.engine).build()
    other = {v: c.engine_build for v, c in done.items() if c.engine_build and c.engine_build != build}
    if other:
        shown = ", ".join(f"{v:g} m/s ({b})" for v, b in sorted(other.items())[:5])
        more = f" and {len(other) - 5} more" if len(other) > 5 else ""
        raise StudyError(
            f"cannot resume: finished cases in this folder ran on another build of the coldspray "
            f"plugin ({shown}{more}) than the one installed now ({build or 'none'}); results of "
            "different builds are not mixed: give a new --out folder (or reinstall the build "
            "the folder was run with)", source=str(store.path))
    return build


def _finish(study: Study, store: Store, v: float, run) -> CaseData:
    case = _collect(study, v, run)
    store.write_case(case, study.energy_unit)
    return case


def _run_parallel(study, store, todo, out, jobs, progress, threads: int = 1, build: str | None = None) -> dict:
    """Cases in `jobs` worker processes (processes.run_in_workers: a stop or an error ends them
    all; finished cases are already in study.h5); the bar shows simulated time summed over the
    cases, read from each case's growing log.lammps."""
    from .processes import run_in_workers
    from .runner import last_time, omp_threads

    results = {}
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(todo) * study.end_time * 1e9, unit="ns",
                   desc=f"{len(todo)} cases on {jobs} processes",
                   bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} ns [{elapsed}<{remaining}]")

    def show():
        done_ns = 0.0
        for v in todo:
            t = study.end_time if v in results else (last_time(out / case_key(v) / "log.lammps") or 0.0)
            done_ns += min(t, study.end_time) * 1e9
        bar.update(done_ns - bar.n)

    # fastest impacts take the most steps: start them first so the pool ends together
    calls = {v: (_run_one, (study, v, out, False, threads, build), {}) for v in sorted(todo, reverse=True)}
    try:
        # each worker's LAMMPS gets OMP_NUM_THREADS = threads (run_deck); the workers start with
        # it too, so an OpenMP runtime loaded at import time does not start one thread per core
        with omp_threads(threads):
            for v, run in run_in_workers(calls, jobs, tick=show if bar is not None else None):
                results[v] = _finish(study, store, v, run)
    finally:
        if bar is not None:
            bar.close()
    return results


def _collect(study: Study, v: float, run) -> CaseData:
    import numpy as np
    try:
        table = read_log(run.folder / "log.lammps")
    except StudyError:
        table = None
    if table is None:
        empty = np.zeros(0)
        return CaseData(velocity=v, status="failed", cause=run.cause or "no thermo output",
                        wall_time=run.wall_time, steps=run.steps, end_time=run.end_time,
                        time=empty, step=empty, dt=empty, energy={}, energy_notes={},
                        velocity_of={}, centre_of={}, frames=run.frames,
                        engine_build=run.engine_build)
    case = case_from_table(table, velocity=v, dimension=study.dimension, status=run.status,
                           cause=run.cause, wall_time=run.wall_time, frames=run.frames)
    case.engine_build = run.engine_build
    if case.status == "ok" and case.energy_error > study.numerics.energy_tolerance:
        case.status = "failed"
        case.cause = (f"energy balance error {case.energy_error:.2%} exceeds "
                      f"numerics.energy_tolerance = {study.numerics.energy_tolerance:.2%}")
    return case
