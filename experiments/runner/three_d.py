"""A replication in 3D: a world stepped with the clustering controller on every robot, and what it records.

Each replication draws from its own child of ``numpy.random.SeedSequence(experiment.seed)``: one stream
for the world (layout, IR gains and noise), one for each robot's controller. The same experiment gives
the same records, bit for bit, on the same machine.

Besides the time series and the poses, a replication records what the PFSM needs (``pfsm.calibration``):

- **encounters**: every discrimination that ends with a seed on the floor within ``REACH`` of the robot's
  front. The seed's cluster is the cluster found. A cluster called an obstacle is found and *left*; one called
  a seed is followed until the robot searches again or decides anew: a robot that carried a seed *built*
  if that seed now lies in the cluster found, one that carried none *took* a seed if it now holds one of
  the cluster's. Whether a robot carries a seed is the world's truth (a seed held up near it), not what its
  controller believes;
- **lone drops**: a carried seed that comes down to the floor is followed too, until the robot that held it
  searches again (``LONE_DROP_WAIT`` at most); if it still lies there with no other seed within the cluster
  distance, a new cluster of one was made: an encounter with ``cluster_size`` 0, the empty floor, *built*.
  A seed set down and taken again, as the drop does, is not one;
- **occupancy**: every second, each robot's robot-second by whether it carries a seed, the number of
  clusters and the seeds on the floor.

Measuring reads the world's ground truth; the controllers still see only their sensors. It reads the world
as it is frozen at the start of each tick (``mjsim.Simulation.watch``), on the thread that senses, so that
where there are two it costs the physics no time; the records are the same either way.
"""

from __future__ import annotations

import collections
import os
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from controllers.clustering import BEHAVIOURS, ClusteringController
from experiments.experiment import Experiment
from experiments.records import (DONE_MARKER, ENCOUNTER_COLUMNS, OCCUPANCY_COLUMNS, TIMESERIES_COLUMNS, RunFolder,
                                 last_at, write_csv, write_json)
from mjsim.clusters import held_up, measure, seed_centres
from mjsim.simulation import SENSING_PERIOD, SensedState, Simulation
from mjsim.world import WorldConfig, build_world


REACH = 0.04  # m from the robot's front to the nearest seed's centre: that seed is the one found
FRONT = 0.045  # m ahead of the robot's centre: its front (27.5 mm) and the gap a discrimination ends at
HOLD_REACH = 0.1  # m: a seed held up this close to a robot is that robot's
LONE_DROP_WAIT = 10.0  # s: a dropped seed is judged alone at the latest this long after it came down
OCCUPANCY_PERIOD = 1.0  # s


@dataclass
class Replication:
    index: int
    rows: list[list] = field(default_factory=list)
    encounters: list[list] = field(default_factory=list)
    occupancy: list[list] = field(default_factory=list)
    pose_times: list[float] = field(default_factory=list)
    poses: list[np.ndarray] = field(default_factory=list)
    pose_behaviours: list[list[int]] = field(default_factory=list)  # index in BEHAVIOURS per robot, -1 other
    pose_carrying: list[list[bool]] = field(default_factory=list)  # whether each robot holds a seed
    wall_time_s: float = 0.0
    warnings: dict = field(default_factory=dict)
    behaviours: dict = field(default_factory=dict)  # control steps spent in each behaviour
    decisions: dict = field(default_factory=dict)
    world: object = None  # kept only when asked, for tests and rendering

    def summary(self) -> dict:
        return {"replication": self.index, "wall_time_s": round(self.wall_time_s, 3),
                "mujoco_warnings": self.warnings, "discrimination_decisions": self.decisions,
                "behaviour_share": {k: round(v / max(1, sum(self.behaviours.values())), 4)
                                    for k, v in sorted(self.behaviours.items())},
                "final": dict(zip(TIMESERIES_COLUMNS[2:], self.rows[-1][2:])) if self.rows else {}}


def second_thread(jobs: int = 1) -> bool | str:
    """How a replication among ``jobs`` running at once should use threads (``mjsim.Simulation``'s
    ``threaded``): "auto" (a second thread where it is faster) when each can have a second core, else one."""
    return "auto" if two_cores_each(jobs) else False


def two_cores_each(tasks: int) -> bool:
    """Whether ``tasks`` running at once on this machine could each have two cores."""
    return 2 * tasks <= (os.cpu_count() or 1)


def replication_seeds(experiment: Experiment) -> list[np.random.SeedSequence]:
    """Replication i's seed sequence is child i of the experiment's: it does not depend on how many there are."""
    return np.random.SeedSequence(experiment.seed).spawn(experiment.replications)


def replication_world(experiment: Experiment, index: int):
    """The world of replication ``index``, its generator, and one seed sequence per robot's controller."""
    world_seq, *robot_seqs = np.random.SeedSequence(experiment.seed).spawn(index + 1)[index].spawn(
        1 + experiment.robots)
    rng = np.random.default_rng(world_seq)
    config = WorldConfig(arena=experiment.arena, robots=experiment.robots, seeds=experiment.seeds,
                         seed=int(world_seq.generate_state(1)[0]), timestep=experiment.timestep)
    return build_world(config, rng), rng, robot_seqs


def replication_simulation(experiment: Experiment, index: int, threaded: bool | str = False) -> Simulation:
    """Replication ``index`` ready to run: its world, with the clustering controller on every robot.

    ``threaded``: its robots sense and decide on a second thread while the physics steps (True), or where
    that is faster ("auto"; ``mjsim.Simulation``): the same result either way.
    """
    world, rng, robot_seqs = replication_world(experiment, index)
    params = experiment.controller_parameters()
    controllers = [ClusteringController(np.random.default_rng(s), params) for s in robot_seqs]
    return Simulation(world, rng, controllers, control_period=params.control_period, threaded=threaded)


@dataclass
class _Found:
    time: float
    carrying: bool
    size: int
    members: set[int]  # the seeds of the cluster found
    held: int | None  # the seed the robot carried, if it did
    clusters: int  # clusters present


class EncounterLog:
    """Encounters and lone drops of one replication (see the module's docstring); ``rows`` as
    ``ENCOUNTER_COLUMNS``."""

    def __init__(self, sim: Simulation, replication: int, distance: float):
        self.sim, self.world, self.controllers = sim, sim.world, sim.controllers
        self.replication = replication
        self.distance = distance
        self.rows: list[list] = []
        n = len(self.controllers)
        self.holder = [-1] * len(self.world.seed_geom_ids)  # the robot holding each seed up
        self._decided = [0] * n
        self._following: list[_Found | None] = [None] * n
        self._drops: list[tuple[int, int, float]] = []  # (seed, robot, time it came down)

    def holds(self, robot: int) -> int | None:
        return self.holder.index(robot) if robot in self.holder else None  # a list: asked several times a tick

    def update(self, now: float, held: np.ndarray, was_held: np.ndarray, centres: np.ndarray, frame,
               changed: bool = True) -> None:
        """Called every tick with the seeds held up now and at the tick before (``changed``: whether they
        differ), their centres, and the world they were measured in (``mjsim.SensedState``)."""
        if changed:
            robots = self.world.robot_poses(frame)[:, :2]
            for seed in np.flatnonzero(held & ~was_held):
                distance = np.linalg.norm(robots - centres[seed, :2], axis=1)
                self.holder[seed] = int(np.argmin(distance)) if distance.min() < HOLD_REACH else -1
            for seed in np.flatnonzero(~held & was_held):
                if self.holder[seed] >= 0:
                    self._drops.append((int(seed), int(self.holder[seed]), now))
                self.holder[seed] = -1
        controllers = self.controllers
        new = [len(c.decisions) > d for c, d in zip(controllers, self._decided)]
        if not (self._drops or any(new) or any(self._following)):
            return  # the common tick: nothing decided, nothing followed
        searching = [c.behaviour_name == "searching" for c in controllers]
        ending = [f is not None and (s or n) for f, s, n in zip(self._following, searching, new)]
        judged = [d for d in self._drops if searching[d[1]] or now - d[2] >= LONE_DROP_WAIT]
        if not (any(new) or any(ending) or judged):
            return
        stats = measure(centres, self.distance)
        for seed, robot, dropped in judged:
            self._drops.remove((seed, robot, dropped))
            if held[seed]:
                continue  # taken again
            floor = np.flatnonzero(stats.labels >= 0)
            others = floor[floor != seed]
            if not len(others) or np.min(np.linalg.norm(centres[others, :2] - centres[seed, :2], axis=1)) \
                    > self.distance:
                self.rows.append([self.replication, dropped, robot, True, 0, "built", stats.n_clusters])
        poses = self.world.robot_poses(frame)
        for r, controller in enumerate(controllers):
            if ending[r]:
                self._end(r, stats)
            if not new[r]:
                continue
            self._decided[r] = len(controller.decisions)
            decision = controller.decisions[-1]
            if decision not in ("seed", "obstacle"):
                continue
            x, y, heading = poses[r]
            front = np.array([x + FRONT * np.cos(heading), y + FRONT * np.sin(heading)])
            distance = np.linalg.norm(centres[:, :2] - front, axis=1)
            distance[stats.labels < 0] = np.inf
            nearest = int(np.argmin(distance)) if len(distance) else -1
            if nearest < 0 or distance[nearest] > REACH:
                continue  # a wall or a robot
            members = set(np.flatnonzero(stats.labels == stats.labels[nearest]).tolist())
            held_seed = self.holds(r)
            found = _Found(now, held_seed is not None, len(members), members, held_seed, stats.n_clusters)
            if decision == "seed":
                self._following[r] = found
            else:
                self._record(r, found, "left")

    def _end(self, robot: int, stats) -> None:
        found = self._following[robot]
        self._following[robot] = None
        if found.carrying:
            held = found.held
            built = (stats.labels[held] >= 0 and
                     any(stats.labels[held] == stats.labels[m] for m in found.members if stats.labels[m] >= 0))
            self._record(robot, found, "built" if built else "left")
        else:
            self._record(robot, found, "took" if self.holds(robot) in found.members else "left")

    def _record(self, robot: int, found: _Found, outcome: str) -> None:
        self.rows.append([self.replication, found.time, robot, found.carrying, found.size, outcome, found.clusters])


def run_replication(experiment: Experiment, index: int, progress: Callable[[float], None] | None = None,
                    keep_world: bool = False, threaded: bool | str = False) -> Replication:
    """Simulate one replication; ``progress(seconds)`` is called every simulated second.

    ``threaded``: see ``replication_simulation``.
    """
    started = time.perf_counter()
    sim = replication_simulation(experiment, index, threaded)
    world, controllers = sim.world, sim.controllers
    result = Replication(index=index)
    log = EncounterLog(sim, index, experiment.cluster_distance)
    occupancy: collections.Counter = collections.Counter()
    carried = None
    counts = {"pickups": 0, "drops": 0}
    behaviours: collections.Counter = collections.Counter()
    ticks = int(round(experiment.duration / SENSING_PERIOD))
    per_row = int(round(experiment.record_every / SENSING_PERIOD))
    per_occupancy = int(round(OCCUPANCY_PERIOD / SENSING_PERIOD))
    per_pose = max(1, int(round(experiment.pose_period / SENSING_PERIOD)))

    def record(now, stats):
        result.rows.append([index, round(now, 6), stats.mean_cluster_size, stats.n_clusters,
                            stats.largest_cluster, stats.carried, counts["pickups"], counts["drops"]])

    def record_pose(now, frame):
        result.pose_times.append(round(now, 6))
        result.poses.append(frame.qpos.copy())
        result.pose_behaviours.append([BEHAVIOURS.index(c.behaviour_name) if c.behaviour_name in BEHAVIOURS else -1
                                       for c in controllers])
        result.pose_carrying.append([log.holds(r) is not None for r in range(len(controllers))])

    def observe(frame, tick):
        """The world (``frame``) and the controllers at the end of tick ``tick``, the start for tick 0."""
        nonlocal carried
        now = tick * SENSING_PERIOD
        centres = seed_centres(world, frame)
        held = held_up(centres)
        if tick == 0:
            carried = held
            record(now, measure(centres, experiment.cluster_distance))
            record_pose(now, frame)
            return
        changed = bool((held != carried).any())
        if changed:
            counts["pickups"] += int(np.count_nonzero(held & ~carried))
            counts["drops"] += int(np.count_nonzero(~held & carried))
        log.update(now, held, carried, centres, frame, changed)
        carried = held
        for c in controllers:
            behaviours[c.behaviour_name] += 1
        last = tick == ticks
        if tick % per_row == 0 or tick % per_occupancy == 0 or last:
            stats = measure(centres, experiment.cluster_distance)
            if tick % per_row == 0 or last:
                record(now, stats)
            if tick % per_occupancy == 0:
                floor = len(centres) - stats.carried
                for r in range(len(controllers)):
                    occupancy[(log.holds(r) is not None, stats.n_clusters, floor)] += OCCUPANCY_PERIOD
        if tick % per_pose == 0:
            record_pose(now, frame)

    sim.watch(observe)  # each tick's end is seen at the next tick's start, beside its physics
    for tick in range(1, ticks + 1):
        sim.tick()
        if progress is not None and tick % per_occupancy == 0:
            progress(OCCUPANCY_PERIOD)
    sim.watch(None)
    observe(SensedState(world.data), ticks)
    result.encounters = log.rows
    result.occupancy = [[index, carrying, k, floor, seconds]
                        for (carrying, k, floor), seconds in sorted(occupancy.items())]
    result.wall_time_s = time.perf_counter() - started
    result.warnings = sim.warnings()
    result.behaviours = dict(behaviours)
    result.decisions = {d: sum(c.decisions.count(d) for c in controllers)
                        for d in ("seed", "obstacle", "nothing", "timeout")}
    if keep_world:
        result.world = world
    return result


def save_replication(folder: RunFolder, experiment: Experiment, rep: Replication) -> None:
    """Store a finished replication in its own folder, ``replication.json`` last (the mark that it is done)."""
    path = folder.replication_dir(rep.index)
    path.mkdir(parents=True, exist_ok=True)
    write_csv(path / "timeseries.csv", TIMESERIES_COLUMNS, rep.rows)
    write_csv(path / "encounters.csv", ENCOUNTER_COLUMNS, rep.encounters)
    write_csv(path / "occupancy.csv", OCCUPANCY_COLUMNS, rep.occupancy)
    tmp = path / "poses.tmp.npz"
    np.savez_compressed(tmp, time_s=np.array(rep.pose_times), qpos=np.array(rep.poses),
                        behaviour=np.array(rep.pose_behaviours, dtype=np.int8),
                        carrying=np.array(rep.pose_carrying, dtype=bool), behaviour_names=np.array(BEHAVIOURS))
    tmp.replace(path / "poses.npz")
    write_json(path / DONE_MARKER, {"experiment": experiment.to_dict(), **rep.summary()})


def load_poses(folder: RunFolder, index: int) -> tuple[np.ndarray, np.ndarray]:
    """(times, qpos) recorded for replication ``index``."""
    record = load_pose_record(folder, index)
    return record.times, record.qpos


@dataclass(frozen=True)
class PoseRecord:
    """A replication's recorded poses: ``times`` (n,), ``qpos`` (n, nq), and per robot ``behaviour``
    (n, robots: index in ``names``, -1 for another) and ``carrying`` (n, robots)."""

    times: np.ndarray
    qpos: np.ndarray
    behaviour: np.ndarray
    carrying: np.ndarray
    names: tuple[str, ...]

    def at(self, t: float) -> int:
        """The index of the last record at or before ``t``."""
        return last_at(self.times, t)


def load_pose_record(folder: RunFolder, index: int) -> PoseRecord:
    """Everything ``poses.npz`` holds for replication ``index`` (a record without behaviours, written
    before they were recorded, reads as robots doing nothing known)."""
    with np.load(folder.replication_dir(index) / "poses.npz") as poses:
        times, qpos = poses["time_s"], poses["qpos"]
        if "behaviour" in poses:
            return PoseRecord(times, qpos, poses["behaviour"], poses["carrying"],
                              tuple(str(n) for n in poses["behaviour_names"]))
    return PoseRecord(times, qpos, np.full((len(times), 0), -1), np.zeros((len(times), 0), bool), BEHAVIOURS)
