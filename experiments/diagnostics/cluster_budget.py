"""Which behaviours build clusters and which break them: a diagnostic for tuning the controller.

Runs replications of an experiment like ``khepera run`` and, every sensing tick, notes each change in
the number of clusters with the behaviour of the robot nearest to the seeds that moved. A pick-up of a
lone seed and a drop that joins a seed to a cluster lower the count; a drop that lands alone, a seed
knocked out of a cluster, or a pick-up from the middle of a cluster raise it. Prints, per behaviour,
how many changes went each way and their net sum (negative: the behaviour gathers seeds).

    python -m experiments.diagnostics.cluster_budget [EXPERIMENT.toml] [--replications N] [--duration S]
"""

from __future__ import annotations

import collections
import sys

import numpy as np

from experiments.diagnostics.common import parse_experiment, total_over_replications
from experiments.experiment import Experiment
from experiments.runner.backends import second_thread
from experiments.runner.replication import replication_simulation
from mjsim.clusters import measure, seed_centres
from mjsim.simulation import SENSING_PERIOD


def cluster_budget(experiment: Experiment, index: int) -> collections.Counter:
    """Counts of (behaviour, change in the number of clusters) over one replication."""
    sim = replication_simulation(experiment, index, threaded=second_thread())
    world, controllers = sim.world, sim.controllers
    centres = seed_centres(world)
    clusters = measure(centres, experiment.cluster_distance).n_clusters
    changes = collections.Counter()
    for _ in range(int(round(experiment.duration / SENSING_PERIOD))):
        sim.tick()
        now = seed_centres(world)
        n = measure(now, experiment.cluster_distance).n_clusters
        if n != clusters:
            moved = np.flatnonzero(np.linalg.norm(now - centres, axis=1) > 1e-4)
            moved = moved if len(moved) else np.arange(len(now))
            robots = world.robot_poses()[:, :2]
            distance = np.linalg.norm(now[moved, None, :2] - robots[None, :, :], axis=2)
            controller = controllers[int(np.unravel_index(np.argmin(distance), distance.shape)[1])]
            name = controller.behaviour + (" (carrying)" if controller.carrying else "")
            changes[(name, n - clusters)] += 1
        centres, clusters = now, n
    return changes


def main(argv: list[str] | None = None) -> int:
    experiment = parse_experiment(__doc__.splitlines()[0], argv, 600.0)
    if experiment is None:
        return 2
    total = total_over_replications(experiment, cluster_budget)
    print(f"{'behaviour':36s} {'merged (-1)':>11s} {'split (+1)':>10s} {'net':>5s}")
    for name in sorted({name for name, _ in total}):
        down = sum(v * -d for (b, d), v in total.items() if b == name and d < 0)
        up = sum(v * d for (b, d), v in total.items() if b == name and d > 0)
        print(f"{name:36s} {down:11d} {up:10d} {up - down:+5d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
