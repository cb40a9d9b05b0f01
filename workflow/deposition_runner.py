# SPDX-License-Identifier: GPL-2.0-or-later
"""Runs the deposition DEM in LAMMPS (GRANULAR package) through the LAMMPS Python module.

LAMMPS integrates the free particles (fix nve/sphere) at one nominal speed along their true
directions (their true speeds are kept here), and finds their contacts with the substrate wall
(fix wall/gran) and with the splats (pair granular with history): a flying particle in contact
is one its contact force acts on. Every STEPS_PER_CHECK steps the runner reads the new impacts
and lets the outcome table decide:
- bond: the particle becomes a splat (workflow/deposition_deck.splat_cap) on the contact plane,
  v = 0, moved to group `coating` (not integrated) and to its material's splat atom type
  (no splat-splat pairs);
- rebound: normal velocity reversed and scaled by the table's restitution, the particle put back
  to touching; it flies on and may land again (a new impact), and leaves when it is above
  the coating by its own diameter and moving up (or after MAX_IMPACTS impacts);
- erosion (v >= v_er): the particle and the splat it hit are removed (fate "eroded").
Serial (one MPI rank): the runner reads and writes per-atom arrays of the one process.
SI units throughout.
"""
from __future__ import annotations

import contextlib
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .deposition_deck import (MAX_IMPACTS, SLOW_REBOUND, STEPS_PER_CHECK, Feed, hertz_contact_time,
                              max_splat_radius, neighbour_skin, reduced_modulus, sample_feed,
                              setup_commands, splat_cap)
from .outcome_table import largest_flattening
from .runner import open_lammps
from .splat_grid import SplatGrid, minimum_image

# fates of a fed particle
PENDING, FLYING, COATING, REBOUNDED, ERODED = 0, 1, 2, 3, 4
FATES = {PENDING: "pending", FLYING: "flying", COATING: "coating", REBOUNDED: "rebounded",
         ERODED: "eroded"}
MAX_CHECKS = 200_000  # contact checks one particle may stay flying before the run stops as faulty
# the next batch is inserted once fewer than this fraction of a batch still flies: the last
# few (rebounds grazing across the patch) fly on among the next batches, as free particles do
# not interact; waiting for them made most of the checks of a batch
NEXT_BATCH_WHEN = 0.05
# A splat is buried, and leaves LAMMPS (it stays in the records and the dump), when the coating
# surface over a square of half-width (its largest footprint radius + BURY_REACH largest
# diameters) about its axis is everywhere above its top by BURY_DEPTH largest diameters: no
# particle, coming from above, can reach it. Without this every splat ever deposited stayed
# in the neighbour builds, and the time per contact check grew with the coating
BURY_REACH, BURY_DEPTH = 2.0, 2.0
PREALLOCATE = 40_000  # atoms LAMMPS' arrays hold before the first insertion (see _Driver.run)
# LAMMPS rebuilds its neighbour lists on a schedule, every time the flying particles (all at
# the nominal speed) have flown BUILD_TRAVEL skins, not on its displacement check: a new splat
# is moved from the particle's centre to its cap sphere's, which tripped that check at nearly
# every bonding (builds at 45 % of the checks, 38 % of the run's time at 20 000 particles).
# Splats never move once in the lists and free-free pairs are excluded, so a free particle may
# move a whole skin (not LAMMPS' half) before it can miss a contact; the rest of the skin is
# the margin for the runner's own moves of flying particles (put back to touching): a particle
# moved further since the last build forces one (_Driver._fly). A new splat enters the lists
# at the next build; overlaps with the splats made since are looked for in Python meanwhile
# (_Driver.recent_checks)
BUILD_TRAVEL = 0.5
LATE_CONTACT = 1.5  # checks' flight, see DepositionRun.late_contacts
SUBSTRATE = -1  # target index of the substrate (else the powder index of the splat hit)


@dataclass
class DepositionRun:
    """Everything the store writes: per-particle arrays (length n, feed order) and time series."""
    feed: Feed
    fate: np.ndarray  # int, FATES
    impacts: np.ndarray  # int, number of impacts
    first_speed: np.ndarray  # m/s, normal speed at the first impact (nan: none)
    first_target: np.ndarray  # int, SUBSTRATE or powder index of the splat hit first
    bond_target: np.ndarray  # int, what a splat bonded to (SUBSTRATE or powder index; -2 none)
    position: np.ndarray  # m, (n, 3): splat sphere centre of a coating particle (nan otherwise)
    base: np.ndarray  # m, height of the plane a splat bonded on
    cap_height: np.ndarray  # m, h of the splat cap
    footprint: np.ndarray  # m, a, radius of the splat footprint
    sphere_radius: np.ndarray  # m, R of the splat's sphere
    series: dict = field(default_factory=dict)  # name -> list, one entry per batch
    wall_time: float = 0.0  # s
    cpu_time: float = 0.0  # s, of this process (Python and LAMMPS): on a shared machine the steadier figure
    steps: int = 0
    sim_time: float = 0.0  # s, DEM time (compressed: batches follow one another)
    substrate_erosions: int = 0
    contacts: int = 0  # contacts decided (impacts, and touches of particles already moving away)
    # contacts found deeper than LATE_CONTACT checks' flight: a contact LAMMPS' neighbour lists
    # missed for a while shows up so; a few arise from new splats growing over a particle
    late_contacts: int = 0
    kicked: int = 0  # particles sent up by a DEM contact force before any impact (should be 0)
    retired: int = 0  # buried splats taken out of LAMMPS (kept in these records)
    decided: int = 0  # rebounds too slow to bond or erode anywhere, decided at once (not flown on)
    checks: int = 0  # contact checks (Python stops of the run)
    neighbour_builds: int = 0  # LAMMPS neighbour-list builds (scheduled, set-ups and forced)
    lammps_log: str = "log.lammps"


def run_deposition(study, table, folder: Path, *, progress: bool = True, n: int | None = None,
                   isolate: bool = True) -> DepositionRun:
    """Run the deposition of `study` with outcome table `table` in `folder` (LAMMPS log there).

    isolate: run in a fresh 'spawn' child process. A second GRANULAR run in one process
    (LAMMPS instances created one after the other, each closed) crashed inside create_atoms
    with the pinned wheel (segmentation fault, reproduced); a child per run avoids it."""
    if isolate:
        import multiprocessing as mp
        ctx = mp.get_context("spawn")
        receive, send = ctx.Pipe(duplex=False)
        child = ctx.Process(target=_child, args=(send, study, table, folder, progress, n))
        child.start()
        send.close()
        try:
            result = receive.recv()
        except EOFError:  # the child died without an answer (a Pool waited for ever here)
            child.join()
            raise RuntimeError(f"the deposition run's child process died (exit code {child.exitcode})") from None
        child.join()
        if isinstance(result, BaseException):
            raise result
        return result
    feed = sample_feed(study, n)
    table.check_covers(study.powder_materials,
                       list(study.powder_materials) + [study.substrate.material], source=study.source)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    with contextlib.chdir(folder):
        lmp = open_lammps("log.lammps")
        try:
            return _Driver(study, table, feed, lmp, progress).run()
        finally:
            lmp.close()


def _child(send, study, table, folder, progress, n) -> None:
    try:
        result = run_deposition(study, table, folder, progress=progress, n=n, isolate=False)
    except BaseException as exc:  # handed to the parent, which raises it
        result = exc
    send.send(result)
    send.close()


class _Driver:
    def __init__(self, study, table, feed: Feed, lmp, progress: bool):
        self.s, self.t, self.f, self.lmp = study, table, feed, lmp
        n = len(feed)
        self.run_ = DepositionRun(
            feed=feed, fate=np.zeros(n, int), impacts=np.zeros(n, int),
            first_speed=np.full(n, np.nan), first_target=np.full(n, -2), bond_target=np.full(n, -2),
            position=np.full((n, 3), np.nan), base=np.full(n, np.nan), cap_height=np.full(n, np.nan),
            footprint=np.full(n, np.nan), sphere_radius=np.full(n, np.nan))
        self.rng = np.random.default_rng(study.numerics.seed + 7919)
        names = study.powder_materials
        self.target_names = list(names)
        self.sub_name = study.substrate.material
        # outcome of each (powder, target) pair; target index -1 = substrate
        self.pairs = {(i, j): table.pair(names[i], self.sub_name if j == SUBSTRATE else names[j])
                      for i in range(len(names)) for j in [SUBSTRATE, *range(len(names))]}
        mats = [study.materials[m] for m in names] + [study.materials[self.sub_name]]
        self.e_star = max(reduced_modulus(a, b) for a in mats for b in mats)
        self.top = 0.0  # m, highest splat top
        self.v_prev = np.zeros((n, 3))  # m/s, velocity of each flying particle at the last check
        self.last_hit = np.zeros((n, 3))  # m, where each particle last rebounded
        self.hmap = HeightMap(study.substrate.length, study.substrate.width,
                              0.5 * float(feed.diameter.min()))  # m, height of each particle's last rebound
        self.bar = _bar(n) if progress else None
        # every flying particle moves at one nominal speed in LAMMPS (the study's mean) along its
        # true direction; its true speed is kept here. Free particles do not interact and fly
        # straight, so paths and contact points are those of the true speeds, the table decides
        # from the true velocity, and arrivals follow the insertion stagger (which orders them
        # anyway). One time step then serves the whole run: no slow rebound holds the fast
        # particles of its batch to small steps, nor the other way round
        self.v_nominal = float(study.velocity.mean)  # m/s
        self.speed = np.zeros(n)  # m/s, true speed of each flying particle
        self.checks = np.zeros(n, dtype=np.int64)  # contact checks each particle has flown
        self.dt = None
        self._xi_max = largest_flattening(self.pairs)  # of the pairs that can bond: only they make splats
        # erosion removes surface splats but the height map keeps them: a buried splat could
        # come to light again, so nothing is retired when the table erodes
        self._may_retire = not any(p.ver_ratio > 0.0 for p in self.pairs.values())
        # below this speed [m/s] a particle can bond or erode on no target of the run: once a
        # rebound is slower, its later landings change nothing (speeds only fall: no gravity,
        # restitution <= 1), so it is decided at once (rebounded) instead of flown on
        self.v_decided = np.array([min(float(self.pairs[(int(k), j)].lowest_consequential_speed(dk))
                                       for j in [SUBSTRATE, *range(len(names))])
                                   for k, dk in zip(feed.material, feed.diameter)])
        self.decided = 0  # rebounds decided at once, see v_decided
        # the coating splats still in LAMMPS, in cells, for the partner of a contact (reach: a free particle of the
        # largest diameter touching the largest splat sphere)
        self.grid = SplatGrid(study.substrate.length, study.substrate.width,
                              0.5 * float(feed.diameter.max()) + max_splat_radius(study, table))
        self.retired = 0
        self.n_checks = 0
        self.n_gone = 0  # atoms in group gone, not yet deleted
        self.recent_new, self._recent_log, self.recent = [], [], []  # splats of the last checks
        self.recent_checks = 1
        self.move_margin = math.inf  # m, see _fly (set with the time step)
        self.build_every = 1  # steps between scheduled neighbour builds (set with the time step)
        self.since_build = 0  # steps since LAMMPS' last neighbour build
        self.moved = np.zeros(n)  # m, how far the runner moved each particle since the last build
        self.builds = 0  # neighbour builds: scheduled, set-ups and forced
        self.hit_check = np.zeros(n, dtype=np.int64)  # check count at each particle's last rebound
        self.travel = 0.0  # m, flown per check (set with the time step)
        self.reach = max(study.substrate.length, study.substrate.width)  # m, see _leave
        self._loc = np.full(n + 2, -1, dtype=np.int64)

    def run(self) -> DepositionRun:
        lmp, r = self.lmp, self.run_
        start, cpu0 = time.perf_counter(), time.process_time()
        for c in setup_commands(self.s, self.t):
            lmp.command(c)
        # grow LAMMPS' per-atom arrays (and the history fixes') once, through the create_atoms
        # command: growing them inside the library's create_atoms crashed (segmentation fault
        # at a batch insertion, at random: the heap layout decides)
        room = min(len(self.f), PREALLOCATE)
        lmp.command(f"create_atoms 1 random {room} {self.s.numerics.seed + 1} NULL")
        lmp.command("delete_atoms group all compress yes")
        lmp.command("reset_timestep 0")
        n, batch = len(self.f), self.s.numerics.batch
        nxt = 0
        series = {k: [] for k in ("fed", "resolved", "coating_mass", "rebounded_mass", "eroded_mass",
                                  "top", "sim_time", "wall_time", "cpu_time", "checks",
                                  "in_lammps")}
        while nxt < n:
            k = min(batch, n - nxt)
            self._retire_buried()
            self._purge()
            self._insert(np.arange(nxt, nxt + k))
            nxt += k
            self._fly(np.arange(nxt - k, nxt), 0 if nxt >= n else int(NEXT_BATCH_WHEN * k))
            series["fed"].append(nxt)
            series["resolved"].append(int(np.sum(r.fate[:nxt] >= COATING)))
            for name, fate in (("coating_mass", COATING), ("rebounded_mass", REBOUNDED),
                               ("eroded_mass", ERODED)):
                series[name].append(float(self.f.mass[r.fate == fate].sum()))
            series["top"].append(self.top)
            series["sim_time"].append(float(lmp.get_thermo("time")))
            series["wall_time"].append(time.perf_counter() - start)
            series["cpu_time"].append(time.process_time() - cpu0)
            series["checks"].append(self.n_checks)
            series["in_lammps"].append(int(lmp.get_natoms()))
            if self.bar is not None:
                self.bar.update(k)
        if self.bar is not None:
            self.bar.close()
        write_coating_dump(Path("coating.lammpstrj"), r, self.s, int(lmp.get_thermo("step")))
        r.series = {k: np.asarray(v) for k, v in series.items()}
        r.wall_time = time.perf_counter() - start
        r.cpu_time = time.process_time() - cpu0
        r.steps = int(lmp.get_thermo("step"))
        r.sim_time = float(lmp.get_thermo("time"))
        r.retired = self.retired
        r.decided = self.decided
        r.checks = self.n_checks
        r.neighbour_builds = self.builds
        return r

    # -- insertion -----------------------------------------------------------------------
    def _insert(self, idx: np.ndarray) -> None:
        """Insert feed particles idx at staggered heights above the coating (the stagger orders
        their arrival); no two overlap."""
        f, rad = self.f, 0.5 * self.f.diameter[idx]
        d_max = float(self.f.diameter.max())
        area = self.s.substrate.length * self.s.substrate.width
        spot = min(area, math.pi / 4.0 * self.s.spray.diameter ** 2)
        # stagger height: the batch at half a dense packing over the spot; free particles do not
        # interact (dilute jet), so the stagger only orders arrivals at one place
        vol = float(np.sum(math.pi / 6.0 * f.diameter[idx] ** 3))
        height = max(vol / (0.3 * spot), d_max)
        x, y = f.x[idx], f.y[idx]
        # each starts above the highest splat it could meet on its way down (it flies along -z):
        # the coating's top within r + the largest footprint radius of its axis
        reach = rad + 0.5 * d_max * self._xi_max
        local = np.array([self.hmap.highest_near(xi, yi, ri) for xi, yi, ri in zip(x, y, reach)])
        z = local + d_max + rad + height * np.sort(self.rng.random(len(idx)))
        pos = np.column_stack([x, y, z]).ravel()
        vel = np.column_stack([np.zeros(len(idx)), np.zeros(len(idx)),
                               np.full(len(idx), -self.v_nominal)]).ravel()
        ids = (idx + 1).tolist()
        self.lmp.create_atoms(len(idx), ids, (f.material[idx] + 1).tolist(), pos.tolist(),
                              v=vel.tolist(), shrinkexceed=True)
        m = self._arrays()
        loc = m["loc"][idx + 1]
        m["radius"][loc] = rad
        m["rmass"][loc] = f.mass[idx]
        self.speed[idx] = f.speed[idx]
        self.v_prev[idx] = np.column_stack([np.zeros(len(idx)), np.zeros(len(idx)), -f.speed[idx]])
        self.lmp.command("group free id " + " ".join(map(str, ids)))
        self.run_.fate[idx] = FLYING

    def _arrays(self) -> dict:
        ex = self.lmp.numpy.extract_atom
        nlocal = self.lmp.extract_global("nlocal")
        ids = ex("id")[:nlocal]
        loc = self._loc  # id -> local index; entries of deleted ids are stale and never read
        loc[ids] = np.arange(nlocal)
        return {"id": ids, "loc": loc, "x": ex("x")[:nlocal], "v": ex("v")[:nlocal],
                "omega": ex("omega")[:nlocal], "radius": ex("radius")[:nlocal],
                "rmass": ex("rmass")[:nlocal], "f": ex("f")[:nlocal], "type": ex("type")[:nlocal]}

    # -- flight and impacts --------------------------------------------------------------------
    def _fly(self, batch: np.ndarray, until: int) -> None:
        """Run until at most `until` particles of `batch` still fly (and none at all when
        until = 0); the particles of earlier batches still flying fly on too."""
        r = self.run_
        pre = True
        flying = np.flatnonzero(r.fate == FLYING)
        while len(flying) and (np.count_nonzero(r.fate[batch] == FLYING) > until or until == 0):
            self.n_checks += 1
            self.checks[flying] += 1
            if self.checks[flying].max() > MAX_CHECKS:  # neither hits nor leaves: a fault, not a result
                stuck = flying[self.checks[flying] > MAX_CHECKS]
                raise RuntimeError(f"{len(stuck)} particles still flying after {MAX_CHECKS} contact "
                                   f"checks (ids {(stuck[:5] + 1).tolist()}...)")
            pre |= self._set_timestep(flying)
            # a particle the runner moved further than the margin since the last build could
            # meet a splat not in its neighbour list: build at once (a set-up)
            pre |= bool(np.any(self.moved[flying] > self.move_margin))
            self.lmp.command(f"run {STEPS_PER_CHECK} pre {'yes' if pre else 'no'} post no")
            self._count_builds(pre, flying)
            pre = self._decide(flying)
            flying = flying[r.fate[flying] == FLYING]

    def _set_timestep(self, flying) -> bool:
        """Time step of the run (set once): at the nominal speed a particle moves at most
        travel_per_check smallest radii per check, and a Hertz contact lasts 20 steps at
        least. True if it changed."""
        if self.dt is not None:
            return False
        r_min = 0.5 * float(self.f.diameter.min())
        m_min = float(self.f.mass.min())
        v = self.v_nominal
        dt = min(self.s.numerics.travel_per_check * r_min / (v * STEPS_PER_CHECK),
                 hertz_contact_time(m_min, r_min, self.e_star, 2.0 * v) / 20.0)
        self.dt = dt
        self.travel = v * dt * STEPS_PER_CHECK  # m, flown in LAMMPS per check
        skin = neighbour_skin(self.s)
        self.build_every = max(1, int(BUILD_TRAVEL * skin / (v * dt)))
        self.move_margin = skin - self.build_every * v * dt  # m
        self.recent_checks = int(math.ceil(self.build_every / STEPS_PER_CHECK)) + 2
        self.lmp.command(f"timestep {dt:.6g}")
        self.lmp.command(f"neigh_modify delay 0 every {self.build_every} check no")
        return True

    def _count_builds(self, setup: bool, flying) -> None:
        """Follow LAMMPS' neighbour builds of the last run (a set-up builds; then every
        build_every steps): the runner's moves before a build are in that build. Only the
        flying particles' moves are booked and read (_push, _fly)."""
        if setup:
            self.since_build = 0
            self.builds += 1
            self.moved[flying] = 0.0
        self.since_build += STEPS_PER_CHECK
        if self.since_build >= self.build_every:
            self.builds += self.since_build // self.build_every
            self.since_build %= self.build_every
            self.moved[flying] = 0.0

    def _wrap(self, d):
        """m, separations d reduced to their nearest periodic image (in place)."""
        return minimum_image(d, self.s.substrate.length, self.s.substrate.width)

    def _push(self, loc, ids_of, dx) -> None:
        """Book the runner's move dx [m] (rows) of local atoms loc towards the next build."""
        if len(loc):
            self.moved[ids_of[loc] - 1] += np.linalg.norm(dx, axis=1)

    def _decide(self, flying) -> bool:
        """Impacts since the last check, decided by the outcome table. True if LAMMPS' set-up
        must be redone (particles changed)."""
        r = self.run_
        m = self._arrays()
        x, rad = m["x"], m["radius"]
        fl = m["loc"][flying + 1]  # local indices of the flying particles
        # a contact force can leave a particle faster than the nominal speed the build schedule
        # assumes (a splat entering the lists over it): the extra flight counts as a move
        fast = np.linalg.norm(m["v"][fl], axis=1) - self.v_nominal
        if np.any(fast > 0.0):
            self.moved[flying] += np.maximum(fast, 0.0) * STEPS_PER_CHECK * self.dt
        # splats made in the last RECENT_CHECKS checks (see below)
        self._recent_log.append(self.recent_new)
        self.recent_new = []
        self._recent_log = self._recent_log[-self.recent_checks:]
        self.recent = [j for checks in self._recent_log for j in checks if r.fate[j] == COATING]
        # contact with the substrate wall
        hit_loc, tgt, normal, overlap, base = [], [], [], [], []
        wall = fl[x[fl, 2] - rad[fl] <= 0.0]
        for i in wall:
            hit_loc.append(i)
            tgt.append(SUBSTRATE)
            normal.append((0.0, 0.0, 1.0))
            overlap.append(rad[i] - x[i, 2])
            base.append(0.0)
        # contact with a splat: LAMMPS' granular pair force is the contact signal (a free
        # particle feels a force only from a splat it overlaps or from the wall: free-free
        # pairs are excluded and there is no gravity); a splat made in the last checks may not
        # be in the neighbour list yet, so overlaps with those are looked for too. The partner
        # is the splat overlapped deepest. (A LAMMPS contact list, compute property/local,
        # cost a neighbour build over every splat at each check.)
        touched = fl[np.any(m["f"][fl] != 0.0, axis=1)]
        recent = [j for j in (m["loc"][np.asarray(self.recent, dtype=np.int64) + 1] if self.recent else [])
                  if j >= 0]
        if recent and len(fl):
            # only the flying particles low enough to reach one of them (most fly far above)
            low = fl[x[fl, 2] - rad[fl] < float(np.max(x[recent, 2] + rad[recent]))]
            dr = self._wrap(x[low][:, None, :] - x[recent][None, :, :])
            near = np.any(np.einsum("ijk,ijk->ij", dr, dr) < (rad[low][:, None] + rad[recent][None, :]) ** 2, axis=1)
            touched = np.union1d(touched, low[near])
        seen = set(wall.tolist())
        touched = [i for i in touched if i not in seen]
        if touched:
            # the splats in the cells about each touched particle, all pairs at once; per
            # particle the partner is the splat overlapped deepest (the first of equals)
            near = [self.grid.near(x[i]) for i in touched]
            counts = np.array([len(c) for c in near])
            if counts.sum():
                rows = np.repeat(np.arange(len(touched)), counts)
                ti = np.asarray(touched)[rows]
                splats = m["loc"][np.concatenate(near) + 1]  # local indices
                dvec = self._wrap(x[ti] - x[splats])
                dist = np.sqrt(np.einsum("ij,ij->i", dvec, dvec))
                over = rad[ti] + rad[splats] - dist
                order = np.lexsort((-over, rows))  # by particle, deepest first (stable)
                first = order[np.r_[True, rows[order][1:] != rows[order][:-1]]]
                # a force without an overlap is from a contact resolved in the last steps
                first = first[over[first] > 0.0]
                nrm = dvec[first] / dist[first][:, None]
                j = splats[first]
                hit_loc += ti[first].tolist()
                tgt += (m["id"][j] - 1).tolist()
                normal += [tuple(v) for v in nrm]
                overlap += over[first].tolist()
                base += (x[j, 2] + rad[j] * nrm[:, 2]).tolist()
        if hit_loc:
            self._impacts(m, np.array(hit_loc), np.array(tgt), np.array(normal),
                          np.array(overlap), np.array(base))
        still = flying[r.fate[flying] == FLYING]
        self._leave(m, still)
        still = still[r.fate[still] == FLYING]
        v = m["v"][m["loc"][still + 1]]  # nominal speed along the true direction
        self.v_prev[still] = v * (self.speed[still] / np.maximum(np.linalg.norm(v, axis=1), 1e-30))[:, None]
        # no atom was added or deleted (those that leave wait in group gone): the next run
        # needs no set-up. A new splat's contacts enter the neighbour lists at the next
        # rebuild, which the particles' flight (half the skin) brings within recent_checks
        # checks; until then _decide looks for overlaps with those splats itself
        return False

    def _impacts(self, m, loc, tgt, normal, overlap, base) -> bool:
        r, f = self.run_, self.f
        x, v = m["x"], m["v"]
        pid = m["id"][loc] - 1
        r.contacts += len(loc)
        r.late_contacts += int(np.sum(overlap > LATE_CONTACT * self.travel))
        # the velocity at the last check, before the contact force of these few steps acted
        v_in = self.v_prev[pid]
        v_n = -np.einsum("ij,ij->i", v_in, normal)  # approach speed along the normal
        keep = v_n > 0.0  # a particle already moving away is not a new impact
        # ... but it is put back to touching, so no contact force builds up
        away = loc[~keep]
        dx = (np.maximum(overlap[~keep], 0.0) * 1.0001)[:, None] * normal[~keep]
        x[away] += dx
        self._push(away, m["id"], dx)
        loc, tgt, normal, overlap, base, pid, v_n, v_in = (
            a[keep] for a in (loc, tgt, normal, overlap, base, pid, v_n, v_in))
        if not len(loc):
            return False
        tmat = np.where(tgt == SUBSTRATE, SUBSTRATE, f.material[np.maximum(tgt, 0)])
        first = r.impacts[pid] == 0
        r.first_speed[pid[first]] = v_n[first]
        r.first_target[pid[first]] = tmat[first]
        r.impacts[pid] += 1
        d = f.diameter[pid]
        p_bond, e, xi = (np.empty(len(pid)) for _ in range(3))
        erode = np.zeros(len(pid), dtype=bool)
        mat = f.material[pid]
        for key in set(zip(mat.tolist(), tmat.tolist())):  # the table per (powder, target) pair
            sel = (mat == key[0]) & (tmat == key[1])
            pr = self.pairs[key]
            p_bond[sel] = pr.bond_probability(v_n[sel], d[sel])
            erode[sel] = pr.erodes(v_n[sel], d[sel])
            e[sel] = pr.restitution_at(v_n[sel])
            xi[sel] = pr.flattening
        bond = (self.rng.random(len(pid)) < p_bond) & ~erode
        delete = []
        # bonded: a splat on the contact plane, fixed
        if np.any(bond):
            a, h, R = splat_cap(d[bond], xi[bond])
            lb = loc[bond]
            # the splat spreads down onto the surface under the particle's axis (a particle
            # touching a splat's rim flattens beside it), but stays attached to what it bonded
            # to: the touching point is within its thickness
            base = base.copy()
            for k, i in zip(np.flatnonzero(bond), lb):
                hk = h[np.searchsorted(np.flatnonzero(bond), k)]
                under = self.hmap.height(x[i, 0], x[i, 1])
                base[k] = max(0.0, min(max(under, base[k] - hk), base[k]))
            x[lb, 2] = base[bond] + h - R
            v[lb] = 0.0
            m["omega"][lb] = 0.0
            m["radius"][lb] = R
            m["type"][lb] += len(self.s.powders)  # its splat type (deposition_deck.setup_commands)
            pb = pid[bond]
            r.fate[pb] = COATING
            r.bond_target[pb] = tmat[bond]
            r.position[pb] = x[lb]
            self.grid.add(pb, x[lb])
            r.base[pb], r.cap_height[pb], r.footprint[pb], r.sphere_radius[pb] = base[bond], h, a, R
            for i, Ri, ai in zip(lb, R, a):
                self.hmap.add_cap(x[i], Ri, ai)
            self.top = max(self.top, float(np.max(base[bond] + h)))
            self._clear_new_splats(m, lb, R)
            self.recent_new += pb.tolist()
            self.lmp.command("group coating id " + " ".join(map(str, (pb + 1).tolist())))
        # eroded: the particle and the splat it hit leave
        if np.any(erode):
            pe = pid[erode]
            r.fate[pe] = ERODED
            delete += (pe + 1).tolist()
            hit = tgt[erode]
            splats = hit[(hit >= 0)]
            splats = splats[r.fate[splats] == COATING]
            r.fate[splats] = ERODED
            self.grid.remove(splats)
            delete += (splats + 1).tolist()
            self.run_.substrate_erosions += int(np.sum(hit == SUBSTRATE))
        # rebound: restitution of the normal velocity, put back to touching
        reb = ~bond & ~erode
        if np.any(reb):
            lr = loc[reb]
            nr = normal[reb]
            # the normal velocity reversed, and the whole velocity scaled by the restitution:
            # plastic work and friction take the tangential motion too
            v_out = e[reb][:, None] * (v_in[reb] + (2.0 * v_n[reb])[:, None] * nr)
            speed = np.linalg.norm(v_out, axis=1)
            self.speed[pid[reb]] = speed
            v[lr] = v_out * (self.v_nominal / np.maximum(speed, 1e-30))[:, None]
            self.last_hit[pid[reb]] = x[lr]
            self.hit_check[pid[reb]] = self.n_checks
            dx = (np.maximum(overlap[reb], 0.0) * 1.0001)[:, None] * nr
            x[lr] += dx
            self._push(lr, m["id"], dx)
            # carried off by the gas: after MAX_IMPACTS impacts, or slower than SLOW_REBOUND of
            # the mean speed (the jet's stagnation flow turns such particles away)
            slow = speed < SLOW_REBOUND * self.s.velocity.mean
            decided = speed < self.v_decided[pid[reb]]
            self.decided += int(np.sum(decided & ~slow & (r.impacts[pid[reb]] < MAX_IMPACTS)))
            worn = pid[reb][(r.impacts[pid[reb]] >= MAX_IMPACTS) | slow | decided]
            r.fate[worn] = REBOUNDED
            delete += (worn + 1).tolist()
        if np.any(bond) or delete:
            self._discard(delete)
            return True
        return False

    def _clear_new_splats(self, m, splat_loc, R) -> None:
        """Flying particles a new splat's sphere has grown over are put back to touching it
        (along the line of centres): they meet it as an impact at a later check."""
        x, rad = m["x"], m["radius"]
        flying = np.flatnonzero(self.run_.fate[m["id"] - 1] == FLYING)
        if not len(flying):
            return
        for j, Rj in zip(splat_loc, R):
            d = self._wrap(x[flying] - x[j])
            dist = np.linalg.norm(d, axis=1)
            inside = dist < Rj + rad[flying]
            if np.any(inside):
                k = flying[inside]
                nrm = d[inside] / np.maximum(dist[inside], 1e-30)[:, None]
                new = x[j] + nrm * ((Rj + rad[k]) * 1.0001)[:, None]
                self._push(k, m["id"], new - x[k])
                x[k] = new
                # reduce to the box again happens at LAMMPS' next neighbour build

    def _leave(self, m, flying) -> bool:
        """Rebounded particles clear of the coating, moving up, leave."""
        r = self.run_
        fl = m["loc"][flying + 1]
        x, v, rad = m["x"][fl], m["v"][fl], m["radius"][fl]
        pid = flying
        # moving up with no gravity it can only meet what rises above it: it leaves when clear of
        # the coating's top, or two diameters from its last impact (it may land again on the way;
        # a particle glancing along the surface would otherwise take long to climb)
        hit = r.impacts[pid] > 0
        d = self._wrap(x - np.where(hit[:, None], self.last_hit[pid], x))
        away = hit & (np.einsum("ij,ij->i", d, d) > (4.0 * rad) ** 2)
        above = (x[:, 2] - rad > self.top + 2.0 * rad) | away
        # a rebound that has flown the patch's length without landing again grazes along the
        # surface: the gas's wall jet carries it off (without this such particles could cross
        # the periodic patch many times)
        grazing = hit & ((self.n_checks - self.hit_check[pid]) * self.travel > self.reach)
        out = (r.fate[pid] == FLYING) & (((v[:, 2] > 0.0) & above) | grazing)
        # one that never hit anything yet flies up was kicked by a contact force: counted
        self.run_.kicked += int(np.sum(out & (r.impacts[pid] == 0)))
        if not np.any(out):
            return False
        gone = pid[out]
        r.fate[gone] = REBOUNDED
        self._discard((gone + 1).tolist())
        return True

    def _retire_buried(self) -> None:
        """Buried splats (see BURY_DEPTH) leave LAMMPS; the run's records keep them."""
        r, f = self.run_, self.f
        if not self._may_retire or not len(self.grid):
            return
        d_max = float(f.diameter.max())
        reach = 0.5 * d_max * self._xi_max + BURY_REACH * d_max
        live = self.grid.ids()
        cover = self.hmap.lowest_near(r.position[live, 0], r.position[live, 1], reach)
        top = r.base[live] + r.cap_height[live]
        gone = live[cover >= top + BURY_DEPTH * d_max]
        if not len(gone):
            return
        self.grid.remove(gone)
        self.retired += len(gone)
        self._discard((gone + 1).tolist())

    def _discard(self, ids) -> None:
        """Atoms ids leave the run: into group `gone` (not integrated, no pairs: see
        setup_commands), deleted at the next insertion (_purge). Deleting at once cost a full
        LAMMPS set-up (neighbour build) at nearly every check."""
        if ids:
            self.lmp.command("group gone id " + " ".join(map(str, ids)))
            self.n_gone += len(ids)
        self.lmp.command("group free clear")
        self.lmp.command("group free subtract all coating gone")

    def _purge(self) -> None:
        """Delete the atoms of group `gone` (the next run sets LAMMPS up again anyway)."""
        if self.n_gone:
            self.lmp.command("delete_atoms group gone compress no")
            # set LAMMPS up before atoms are created: create_atoms right after delete_atoms
            # crashed (segmentation fault in the pinned wheel, reproduced in a spawned child)
            self.lmp.command("run 0 pre yes post no")
            self.builds += 1
            self.n_gone = 0


class HeightMap:
    """m, the highest splat surface over a grid of cells (periodic), updated as splats form."""

    def __init__(self, L: float, W: float, cell: float, most: int = 1000):
        self.L, self.W = L, W
        self.nx = min(most, max(4, int(math.ceil(L / cell))))
        self.ny = min(most, max(4, int(math.ceil(W / cell))))
        self.z = np.zeros((self.ny, self.nx))

    def height(self, x: float, y: float) -> float:
        i = int(math.floor(x / self.L * self.nx)) % self.nx
        j = int(math.floor(y / self.W * self.ny)) % self.ny
        return float(self.z[j, i])

    def highest_near(self, x: float, y: float, radius: float) -> float:
        """m, the highest cell within `radius` of (x, y) (a square window, periodic)."""
        i0, i1 = int(math.floor((x - radius) / self.L * self.nx)), int(math.ceil((x + radius) / self.L * self.nx))
        j0, j1 = int(math.floor((y - radius) / self.W * self.ny)), int(math.ceil((y + radius) / self.W * self.ny))
        ii, jj = np.mod(np.arange(i0, i1 + 1), self.nx), np.mod(np.arange(j0, j1 + 1), self.ny)
        return float(self.z[np.ix_(jj, ii)].max())

    def lowest_near(self, x, y, half_width: float) -> np.ndarray:
        """m, the lowest cell within a square of half-width `half_width` about each (x, y)
        (arrays; periodic): a sliding minimum over the whole map, then a look-up."""
        wx = int(math.ceil(half_width / self.L * self.nx))
        wy = int(math.ceil(half_width / self.W * self.ny))
        low = self.z
        if 2 * wx + 1 < self.nx:
            pad = np.concatenate([low[:, -wx:], low, low[:, :wx]], axis=1) if wx else low
            low = np.lib.stride_tricks.sliding_window_view(pad, 2 * wx + 1, axis=1).min(axis=2)
        else:
            low = np.broadcast_to(low.min(axis=1, keepdims=True), low.shape)
        if 2 * wy + 1 < self.ny:
            pad = np.concatenate([low[-wy:], low, low[:wy]], axis=0) if wy else low
            low = np.lib.stride_tricks.sliding_window_view(pad, 2 * wy + 1, axis=0).min(axis=2)
        else:
            low = np.broadcast_to(low.min(axis=0, keepdims=True), low.shape)
        i = np.floor(np.asarray(x) / self.L * self.nx).astype(int) % self.nx
        j = np.floor(np.asarray(y) / self.W * self.ny).astype(int) % self.ny
        return low[j, i]

    def add_cap(self, centre, R: float, a: float) -> None:
        xc, yc, zc = centre
        ix = np.arange(int(math.floor((xc - a) / self.L * self.nx)), int(math.ceil((xc + a) / self.L * self.nx)) + 1)
        iy = np.arange(int(math.floor((yc - a) / self.W * self.ny)), int(math.ceil((yc + a) / self.W * self.ny)) + 1)
        gx, gy = (ix + 0.5) * self.L / self.nx, (iy + 0.5) * self.W / self.ny
        rho2 = (gx[None, :] - xc) ** 2 + (gy[:, None] - yc) ** 2
        z = np.where(rho2 <= a * a, zc + np.sqrt(np.maximum(R * R - rho2, 0.0)), 0.0)
        jj, ii = np.mod(iy, self.ny)[:, None], np.mod(ix, self.nx)[None, :]
        self.z[jj, ii] = np.maximum(self.z[jj, ii], z)


def write_coating_dump(path: Path, run: DepositionRun, study, step: int) -> Path:
    """The coating as a LAMMPS dump (id type radius mass x y z; SI units), which OVITO reads:
    every splat's sphere, also those retired from LAMMPS when buried."""
    c = np.flatnonzero(run.fate == COATING)
    pos, R = run.position[c], run.sphere_radius[c]
    lo = float(np.min(pos[:, 2] - R)) if len(c) else 0.0
    hi = float(np.max(pos[:, 2] + R)) if len(c) else 0.0
    L, W = study.substrate.length, study.substrate.width
    head = (f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(c)}\nITEM: BOX BOUNDS pp pp mm\n"
            f"0 {L:.16e}\n0 {W:.16e}\n{lo:.16e} {hi:.16e}\nITEM: ATOMS id type radius mass x y z\n")
    rows = np.column_stack([c + 1, run.feed.material[c] + 1, R, run.feed.mass[c], pos])
    with open(path, "w") as fh:
        fh.write(head)
        np.savetxt(fh, rows, fmt=["%d", "%d", "%.9g", "%.9g", "%.9g", "%.9g", "%.9g"])
    return Path(path)


def _bar(n: int):
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=n, unit="particle", desc="deposit", leave=True)
