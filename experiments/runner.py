"""Running an experiment: its replications, each a world stepped with a controller on every robot.

Each replication draws from its own child of ``numpy.random.SeedSequence(experiment.seed)``: one stream
for the world (layout, IR gains and noise), one for each robot's controller. The same experiment gives
the same records, bit for bit, on the same machine.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from controllers.clustering import ClusteringController
from experiments.experiment import Experiment
from mjsim.clusters import held_up, measure, seed_centres
from mjsim.simulation import SENSING_PERIOD, Simulation
from mjsim.world import WorldConfig, build_world

COLUMNS = ["replication", "time_s", "mean_cluster_size", "n_clusters", "largest_cluster", "carried",
           "pickups", "drops"]
RECORD_PERIOD = 1.0  # s of simulated time between rows of the time series


@dataclass
class Replication:
    index: int
    rows: list[list] = field(default_factory=list)
    pose_times: list[float] = field(default_factory=list)
    poses: list[np.ndarray] = field(default_factory=list)
    wall_time_s: float = 0.0
    warnings: dict = field(default_factory=dict)
    behaviours: dict = field(default_factory=dict)  # control steps spent in each behaviour
    decisions: dict = field(default_factory=dict)
    world: object = None  # kept only when asked, for tests and rendering


def cores_to_spare(jobs: int = 1) -> bool:
    """Whether ``jobs`` replications running at once can each have a second core (see ``threaded``)."""
    return 2 * jobs <= (os.cpu_count() or 1)


def replication_seeds(experiment: Experiment) -> list[np.random.SeedSequence]:
    return np.random.SeedSequence(experiment.seed).spawn(experiment.replications)


def replication_world(experiment: Experiment, index: int):
    """The world of replication ``index``, its generator, and one seed sequence per robot's controller."""
    world_seq, *robot_seqs = replication_seeds(experiment)[index].spawn(1 + experiment.robots)
    rng = np.random.default_rng(world_seq)
    config = WorldConfig(arena=experiment.arena, robots=experiment.robots, seeds=experiment.seeds,
                         seed=int(world_seq.generate_state(1)[0]), timestep=experiment.timestep)
    return build_world(config, rng), rng, robot_seqs


def replication_simulation(experiment: Experiment, index: int, threaded: bool = False) -> Simulation:
    """Replication ``index`` ready to run: its world, with the clustering controller on every robot.

    ``threaded``: its robots sense and decide on a second thread while the physics steps
    (``mjsim.Simulation``): faster, with the same result.
    """
    world, rng, robot_seqs = replication_world(experiment, index)
    params = experiment.controller_parameters()
    controllers = [ClusteringController(np.random.default_rng(s), params) for s in robot_seqs]
    return Simulation(world, rng, controllers, control_period=params.control_period, threaded=threaded)


def run_replication(experiment: Experiment, index: int, progress: Callable[[float], None] | None = None,
                    keep_world: bool = False, threaded: bool = False) -> Replication:
    """Simulate one replication; ``progress(seconds)`` is called every simulated second.

    ``threaded``: see ``replication_simulation``.
    """
    started = time.perf_counter()
    sim = replication_simulation(experiment, index, threaded)
    world, controllers = sim.world, sim.controllers
    result = Replication(index=index)

    def seeds_carried():
        return held_up(seed_centres(world))

    carried = seeds_carried()
    counts = {"pickups": 0, "drops": 0}
    behaviours: dict[str, int] = {}

    def record():
        stats = measure(seed_centres(world), experiment.cluster_distance)
        result.rows.append([index, round(sim.time, 6), stats.mean_cluster_size, stats.n_clusters,
                            stats.largest_cluster, stats.carried, counts["pickups"], counts["drops"]])

    def record_pose():
        result.pose_times.append(round(sim.time, 6))
        result.poses.append(world.data.qpos.copy())

    record()
    record_pose()
    ticks = int(round(experiment.duration / SENSING_PERIOD))
    per_record = int(round(RECORD_PERIOD / SENSING_PERIOD))
    per_pose = max(1, int(round(experiment.pose_period / SENSING_PERIOD)))
    for tick in range(1, ticks + 1):
        sim.tick()
        now = seeds_carried()
        if not np.array_equal(now, carried):
            counts["pickups"] += int(np.count_nonzero(now & ~carried))
            counts["drops"] += int(np.count_nonzero(~now & carried))
        carried = now
        for c in controllers:
            behaviours[c.behaviour_name] = behaviours.get(c.behaviour_name, 0) + 1
        if tick % per_record == 0:
            record()
            if progress is not None:
                progress(RECORD_PERIOD)
        if tick % per_pose == 0:
            record_pose()
    result.wall_time_s = time.perf_counter() - started
    result.warnings = sim.warnings()
    result.behaviours = behaviours
    result.decisions = {d: sum(c.decisions.count(d) for c in controllers)
                        for d in ("seed", "obstacle", "nothing", "timeout")}
    if keep_world:
        result.world = world
    return result
