"""A replication in 3D: a world stepped with the experiment's controller on every robot, and what it records.

Each replication draws from its own child of ``numpy.random.SeedSequence(experiment.seed)``: one stream
for the world (layout, IR gains and noise), one for each robot's controller. The same experiment gives
the same records, bit for bit, on the same machine.

Besides the time series and the poses, a replication records what the PFSM needs (``pfsm.calibration``):

- **encounters**, for a controller that reports its ``decisions`` (``controllers.api``): every
  discrimination that ends with a seed on the floor within ``REACH`` of the robot's front. The seed's
  cluster is the cluster found. A cluster called an obstacle is found and *left*; one called a seed is
  followed until the robot searches again or decides anew: a robot that carried a seed *built* if that
  seed now lies in the cluster found, one that carried none *took* a seed if it now holds one of the
  cluster's. Whether a robot carries a seed is the world's truth (a seed held up near it), not what its
  controller believes. For a controller that reports no decisions, the world alone tells only the seeds
  taken from a cluster (*took*, the cluster's size before) and set down (*built*, the size of the cluster
  it joined, ``SETTLE_TIME`` after it came down): no cluster found and left is recorded;
- **lone drops**: a carried seed that comes down to the floor is followed too, until the robot that held it
  searches again (``LONE_DROP_WAIT`` at most); if it still lies there with no other seed within the cluster
  distance, a new cluster of one was made: an encounter with ``cluster_size`` 0, the empty floor, *built*.
  A seed set down and taken again, as the drop does, is not one;
- **occupancy**: every second, each robot's robot-second by whether it carries a seed, the number of
  clusters and the seeds on the floor;
- **the experiment's own measure**, where it names one: its numbers at every recorded moment, more columns
  of the time series.

Measuring reads the world's ground truth; the controllers still see only their sensors. It reads the world
as it is frozen at the start of each tick (``mjsim.Simulation.watch``), on the thread that senses, so that
where there are two it costs the physics no time; the records are the same either way.
"""

from __future__ import annotations

import collections
import json
import os
import time
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np

from controllers.api import OBSTACLE, SEARCHING, SEED
from experiments import loading
from experiments.experiment import Experiment
from experiments.records import TIMESERIES_COLUMNS, PoseRecord
from mjsim.clusters import held_up, measure, seed_centres
from mjsim import portable
from mjsim.ir import IRModel
from mjsim.simulation import SENSING_PERIOD, SensedState, Simulation
from mjsim.truth import HOLD_REACH, WorldTruth
from mjsim.world import WorldConfig, build_world

REACH = 0.04  # m from the robot's front to the nearest seed's centre: that seed is the one found
FRONT = 0.045  # m ahead of the robot's centre: its front (27.5 mm) and the gap a discrimination ends at
LONE_DROP_WAIT = 10.0  # s: a dropped seed is judged alone at the latest this long after it came down
SETTLE_TIME = 1.0  # s: without decisions, a seed set down is judged this long after it came down
OCCUPANCY_PERIOD = 1.0  # s


class RunError(RuntimeError):
    """The user's code failed inside a replication; the message is one sentence."""


@dataclass
class Replication:
    """What one replication recorded (``rows`` as the time series' columns, ``encounters`` and ``occupancy``
    as theirs), and how it went."""

    index: int
    columns: list[str] = field(default_factory=lambda: list(TIMESERIES_COLUMNS))
    rows: list[list] = field(default_factory=list)
    encounters: list[list] = field(default_factory=list)
    occupancy: list[list] = field(default_factory=list)
    pose_times: list[float] = field(default_factory=list)
    poses: list[np.ndarray] = field(default_factory=list)
    pose_behaviours: list[list[int]] = field(default_factory=list)  # index in behaviour_names per robot, -1 none
    pose_carrying: list[list[bool]] = field(default_factory=list)  # whether each robot holds a seed
    behaviour_names: list[str] = field(default_factory=list)
    wall_time_s: float = 0.0
    warnings: dict = field(default_factory=dict)
    behaviours: dict = field(default_factory=dict)  # control steps spent in each behaviour
    decisions: dict | None = None  # the controllers' decisions by kind; None where they report none
    world: object = None  # kept only when asked, for tests and rendering

    def summary(self) -> dict:
        return {"replication": self.index, "wall_time_s": round(self.wall_time_s, 3),
                "mujoco_warnings": self.warnings, "discrimination_decisions": self.decisions,
                "encounters_from": "pick-ups and drops" if self.decisions is None else "decisions",
                "behaviour_share": {k: round(v / max(1, sum(self.behaviours.values())), 4)
                                    for k, v in sorted(self.behaviours.items())},
                "final": dict(zip(self.columns[2:], self.rows[-1][2:])) if self.rows else {}}

    def pose_record(self) -> PoseRecord:
        return PoseRecord(np.array(self.pose_times), np.array(self.poses),
                          np.array(self.pose_behaviours, dtype=np.int8).reshape(len(self.poses), -1),
                          np.array(self.pose_carrying, dtype=bool).reshape(len(self.poses), -1),
                          tuple(self.behaviour_names))


def replication_world(experiment: Experiment, index: int):
    """The world of replication ``index``, its generator, and one seed sequence per robot's controller."""
    world_seq, *robot_seqs = experiment.replication_seeds(index + 1)[index].spawn(1 + experiment.robots)
    rng = np.random.default_rng(world_seq)
    config = WorldConfig(arena=experiment.arena, robots=experiment.robots, seeds=experiment.seeds,
                         seed=int(world_seq.generate_state(1)[0]), timestep=experiment.timestep)
    return build_world(config, rng), rng, robot_seqs


def ir_model(experiment: Experiment, texts: Mapping[str, str]) -> IRModel:
    """The IR model the experiment names, or the real Khepera's fit."""
    if experiment.ir is None:
        return IRModel()
    return IRModel.from_dict(json.loads(texts[experiment.ir]))


def controllers_for(experiment: Experiment, robot_seqs, texts: Mapping[str, str]) -> list:
    """One controller per robot, of the experiment's class with its arguments, each with its own generator."""
    cls = loading.controller_class(experiment.controller_class, texts)
    return [loading.build_controller(cls, experiment.controller_arguments, np.random.default_rng(s),
                                     experiment.controller_class) for s in robot_seqs]


def replication_simulation(experiment: Experiment, index: int, threaded: bool | str = False,
                           texts: Mapping[str, str] | None = None) -> Simulation:
    """Replication ``index`` ready to run: its world, with the experiment's controller on every robot.

    ``threaded``: its robots sense and decide on a second thread while the physics steps (True), or where
    that is faster ("auto"; ``mjsim.Simulation``): the same result either way. ``texts``: the files the
    experiment names, read now where not given (``Experiment.texts``).
    """
    texts = experiment.texts() if texts is None else texts
    world, rng, robot_seqs = replication_world(experiment, index)
    controllers = controllers_for(experiment, robot_seqs, texts)
    return Simulation(world, rng, controllers, ir=ir_model(experiment, texts), threaded=threaded)


@dataclass
class _Found:
    time: float
    carrying: bool
    size: int
    members: set[int]  # the seeds of the cluster found
    held: int | None  # the seed the robot carried, if it did
    clusters: int  # clusters present


class _Holders:
    """Who holds each seed up: the nearest robot within ``HOLD_REACH`` when it was lifted."""

    def __init__(self, world):
        self.world = world
        self.holder = [-1] * len(world.seed_geom_ids)

    def holds(self, robot: int) -> int | None:
        return self.holder.index(robot) if robot in self.holder else None  # a list: asked several times a tick

    def lifted(self, seed: int, robots_xy: np.ndarray, centre: np.ndarray) -> None:
        distance = np.linalg.norm(robots_xy - centre[:2], axis=1)
        self.holder[seed] = int(np.argmin(distance)) if distance.min() < HOLD_REACH else -1


class EncounterLog:
    """Encounters and lone drops of one replication whose controllers report their decisions (see the
    module's docstring); ``rows`` as ``ENCOUNTER_COLUMNS``."""

    def __init__(self, sim: Simulation, replication: int, distance: float):
        self.sim, self.world, self.controllers = sim, sim.world, sim.controllers
        self.replication = replication
        self.distance = distance
        self.rows: list[list] = []
        n = len(self.controllers)
        self.holders = _Holders(self.world)
        self.holds = self.holders.holds
        self._decided = [0] * n
        self._following: list[_Found | None] = [None] * n
        self._drops: list[tuple[int, int, float]] = []  # (seed, robot, time it came down)

    def update(self, now: float, held: np.ndarray, was_held: np.ndarray, centres: np.ndarray, frame,
               changed: bool = True, previous: np.ndarray | None = None) -> None:
        """Called every tick with the seeds held up now and at the tick before (``changed``: whether they
        differ), their centres, and the world they were measured in (``mjsim.SensedState``)."""
        holder = self.holders.holder
        if changed:
            robots = self.world.robot_poses(frame)[:, :2]
            for seed in np.flatnonzero(held & ~was_held):
                self.holders.lifted(seed, robots, centres[seed])
            for seed in np.flatnonzero(~held & was_held):
                if holder[seed] >= 0:
                    self._drops.append((int(seed), int(holder[seed]), now))
                holder[seed] = -1
        controllers = self.controllers
        new = [len(c.decisions) > d for c, d in zip(controllers, self._decided)]
        if not (self._drops or any(new) or any(self._following)):
            return  # the common tick: nothing decided, nothing followed
        searching = [getattr(c, "behaviour", None) == SEARCHING for c in controllers]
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
            if decision not in (SEED, OBSTACLE):
                continue
            x, y, heading = poses[r]
            front = np.array([x + FRONT * float(portable.cos(heading)), y + FRONT * float(portable.sin(heading))])
            distance = np.linalg.norm(centres[:, :2] - front, axis=1)
            distance[stats.labels < 0] = np.inf
            nearest = int(np.argmin(distance)) if len(distance) else -1
            if nearest < 0 or distance[nearest] > REACH:
                continue  # a wall or a robot
            members = set(np.flatnonzero(stats.labels == stats.labels[nearest]).tolist())
            held_seed = self.holds(r)
            found = _Found(now, held_seed is not None, len(members), members, held_seed, stats.n_clusters)
            if decision == SEED:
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


class PickupLog:
    """What the world alone tells of the encounters of controllers that report no decisions: seeds taken
    from a cluster and set down (see the module's docstring); ``rows`` as ``ENCOUNTER_COLUMNS``."""

    def __init__(self, sim: Simulation, replication: int, distance: float):
        self.world = sim.world
        self.replication = replication
        self.distance = distance
        self.rows: list[list] = []
        self.holders = _Holders(self.world)
        self.holds = self.holders.holds
        self._drops: list[tuple[int, int, float]] = []  # (seed, robot, time it came down)

    def update(self, now: float, held: np.ndarray, was_held: np.ndarray, centres: np.ndarray, frame,
               changed: bool = True, previous: np.ndarray | None = None) -> None:
        """As ``EncounterLog.update``; ``previous`` holds the seeds' centres at the tick before."""
        holder = self.holders.holder
        if changed:
            robots = self.world.robot_poses(frame)[:, :2]
            lifted = np.flatnonzero(held & ~was_held)
            if len(lifted):
                before = measure(previous, self.distance)  # the clusters the seeds were taken from
                sizes = np.bincount(before.labels[before.labels >= 0])
                for seed in lifted:
                    self.holders.lifted(seed, robots, centres[seed])
                    if holder[seed] >= 0 and before.labels[seed] >= 0:
                        self.rows.append([self.replication, now, holder[seed], False,
                                          int(sizes[before.labels[seed]]), "took", before.n_clusters])
            for seed in np.flatnonzero(~held & was_held):
                if holder[seed] >= 0:
                    self._drops.append((int(seed), int(holder[seed]), now))
                holder[seed] = -1
        judged = [d for d in self._drops if now - d[2] >= SETTLE_TIME]
        if not judged:
            return
        stats = measure(centres, self.distance)
        sizes = np.bincount(stats.labels[stats.labels >= 0]) if stats.n_clusters else np.zeros(0, int)
        for seed, robot, dropped in judged:
            self._drops.remove((seed, robot, dropped))
            if held[seed] or stats.labels[seed] < 0:
                continue  # taken again
            joined = int(sizes[stats.labels[seed]]) - 1
            self.rows.append([self.replication, dropped, robot, True, joined, "built", stats.n_clusters])


class _Behaviours:
    """The behaviours a replication's controllers report, by name, for its poses and its summary: the
    names the controller class lists (``behaviours``) first, then any other as it first shows."""

    def __init__(self, controllers):
        self.controllers = controllers
        self.reported = all(hasattr(c, "behaviour") for c in controllers)
        self.names = list(getattr(controllers[0], "behaviours", ())) if self.reported else []
        self.ticks: collections.Counter = collections.Counter()

    def count(self) -> None:
        if self.reported:
            for c in self.controllers:
                self.ticks[c.behaviour] += 1

    def indices(self) -> list[int]:
        if not self.reported:
            return [-1] * len(self.controllers)
        out = []
        for c in self.controllers:
            name = c.behaviour
            if name not in self.names:
                self.names.append(str(name))
            out.append(self.names.index(name))
        return out


class _Measure:
    """The experiment's own measurement: its numbers at every recorded moment, checked."""

    def __init__(self, experiment: Experiment, texts: Mapping[str, str]):
        self.spec = experiment.measure
        self.function = loading.measure_function(self.spec, texts) if self.spec else None
        self.distance = experiment.cluster_distance
        self.columns: list[str] | None = None

    def __call__(self, world, frame, now: float, stats, carrying: Callable[[], list[bool]]) -> list[float]:
        if self.function is None:
            return []
        truth = WorldTruth.of(world, frame, now, np.array(carrying(), dtype=bool), stats, self.distance)
        try:
            values = self.function(truth)
        except Exception as error:
            raise RunError(f"the measure '{self.spec}' failed at {now:g} s ({type(error).__name__}: {error})")
        if not isinstance(values, Mapping):
            raise RunError(f"the measure '{self.spec}' returned a {type(values).__name__}, not a mapping of "
                           f"names to numbers")
        if self.columns is None:
            self.columns = _measure_columns(self.spec, list(values))
        if list(values) != self.columns:
            raise RunError(f"the measure '{self.spec}' returned {sorted(values)} at {now:g} s, not the "
                           f"names it returned first ({', '.join(self.columns)})")
        out = []
        for name in self.columns:
            value = values[name]
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
                raise RunError(f"the measure '{self.spec}' gave {name} = {value!r} at {now:g} s, not a number")
            out.append(float(value))
        return out


def _measure_columns(spec: str, names: list) -> list[str]:
    for name in names:
        if not isinstance(name, str) or not name or any(c in name for c in ',"\n\r') or name != name.strip():
            raise RunError(f"the measure '{spec}' named a column {name!r}: names must be text without "
                           f"commas, quotes or line breaks")
        if name in TIMESERIES_COLUMNS:
            raise RunError(f"the measure '{spec}' named a column '{name}', which the time series has already")
    return names


def run_replication(experiment: Experiment, index: int, progress: Callable[[float], None] | None = None,
                    keep_world: bool = False, threaded: bool | str = False,
                    texts: Mapping[str, str] | None = None) -> Replication:
    """Simulate one replication; ``progress(seconds)`` is called every simulated second.

    ``threaded`` and ``texts``: see ``replication_simulation``.

    Raises:
      RunError: when the experiment's measure fails.
      loading.LoadError: when its code cannot be loaded.
    """
    started = time.perf_counter()
    texts = experiment.texts() if texts is None else texts
    sim = replication_simulation(experiment, index, threaded, texts)
    world, controllers = sim.world, sim.controllers
    result = Replication(index=index)
    reports_decisions = all(isinstance(getattr(c, "decisions", None), list) for c in controllers)
    log = (EncounterLog if reports_decisions else PickupLog)(sim, index, experiment.cluster_distance)
    behaviours = _Behaviours(controllers)
    own_measure = _Measure(experiment, texts)
    occupancy: collections.Counter = collections.Counter()
    carried = None
    previous = None
    counts = {"pickups": 0, "drops": 0}
    ticks = int(round(experiment.duration / SENSING_PERIOD))
    per_row = int(round(experiment.record_every / SENSING_PERIOD))
    per_occupancy = int(round(OCCUPANCY_PERIOD / SENSING_PERIOD))
    per_pose = max(1, int(round(experiment.pose_period / SENSING_PERIOD)))

    def carrying():
        return [log.holds(r) is not None for r in range(len(controllers))]

    def record(now, stats, frame):
        result.rows.append([index, round(now, 6), stats.mean_cluster_size, stats.n_clusters,
                            stats.largest_cluster, stats.carried, counts["pickups"], counts["drops"],
                            *own_measure(world, frame, now, stats, carrying)])

    def record_pose(now, frame):
        result.pose_times.append(round(now, 6))
        result.poses.append(frame.qpos.copy())
        result.pose_behaviours.append(behaviours.indices())
        result.pose_carrying.append(carrying())

    def observe(frame, tick):
        """The world (``frame``) and the controllers at the end of tick ``tick``, the start for tick 0."""
        nonlocal carried, previous
        now = tick * SENSING_PERIOD
        centres = seed_centres(world, frame)
        held = held_up(centres)
        if tick == 0:
            carried, previous = held, centres
            record(now, measure(centres, experiment.cluster_distance), frame)
            record_pose(now, frame)
            return
        changed = bool((held != carried).any())
        if changed:
            counts["pickups"] += int(np.count_nonzero(held & ~carried))
            counts["drops"] += int(np.count_nonzero(~held & carried))
        log.update(now, held, carried, centres, frame, changed, previous)
        carried, previous = held, centres
        behaviours.count()
        last = tick == ticks
        if tick % per_row == 0 or tick % per_occupancy == 0 or last:
            stats = measure(centres, experiment.cluster_distance)
            if tick % per_row == 0 or last:
                record(now, stats, frame)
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
    result.columns += own_measure.columns or []
    result.encounters = log.rows
    result.occupancy = [[index, carrying, k, floor, seconds]
                        for (carrying, k, floor), seconds in sorted(occupancy.items())]
    result.wall_time_s = time.perf_counter() - started
    result.warnings = sim.warnings()
    result.behaviours = dict(behaviours.ticks)
    result.behaviour_names = behaviours.names
    if reports_decisions:
        kinds = collections.Counter(d for c in controllers for d in c.decisions)
        result.decisions = {d: kinds.get(d, 0) for d in ("seed", "obstacle", "nothing", "timeout")}
        result.decisions.update({d: n for d, n in sorted(kinds.items()) if d not in result.decisions})
    if keep_world:
        result.world = world
    return result
