"""Where seeds get knocked over: a diagnostic for the seeds left lying on their side.

Runs replications of an experiment like ``khepera run`` and notes every seed on the floor that goes from
standing (axis within 30 degrees of vertical) to lying (beyond 60 degrees), with the behaviour of the
robot nearest to it and whether the seed was held up within the last 3 s (a seed lost from the grip).
Prints each topple and a count per cause. Lying seeds cannot be picked up again: a lone one stays a
cluster of its own, and one in a cluster can no longer be taken out of it.

    python -m experiments.diagnostics.topples [EXPERIMENT.toml] [--replications N] [--duration S]
"""

from __future__ import annotations

import collections
import sys
from dataclasses import dataclass

import numpy as np

from experiments.diagnostics.common import parse_experiment
from experiments.experiment import Experiment
from experiments.runner.backends import second_thread
from experiments.runner.replication import replication_simulation
from mjsim.clusters import held_up, seed_centres, seed_tilts
from mjsim.simulation import SENSING_PERIOD

STANDING_DEG = 30.0
LYING_DEG = 60.0
LOST_WITHIN_S = 3.0


def topple_step(standing: np.ndarray, tilt: np.ndarray, held: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """From the seeds standing so far and their tilts (degrees) and held-up flags now: which toppled (stood,
    now lie, on the floor), and which count as standing from now on."""
    toppled = standing & (tilt > LYING_DEG) & ~held
    return toppled, (standing & (tilt <= LYING_DEG)) | (tilt < STANDING_DEG)


@dataclass(frozen=True)
class Topple:
    replication: int
    time_s: float
    seed: int
    robot: int  # the nearest robot
    behaviour: str  # what it was doing
    lost_from_grip: bool  # the seed was held up less than LOST_WITHIN_S before


class ToppleWatch:
    """Watches a world's seeds; ``update`` returns the topples since its last call."""

    def __init__(self, world, replication: int = 0):
        self.world = world
        self.replication = replication
        self._standing = seed_tilts(world) < STANDING_DEG
        self._last_held = np.full(len(world.seed_geom_ids), -np.inf)

    def update(self, time: float, controllers) -> list[Topple]:
        world = self.world
        centres = seed_centres(world)
        held = held_up(centres)
        self._last_held[held] = time
        tilt = seed_tilts(world)
        found = []
        toppled, self._standing = topple_step(self._standing, tilt, held)
        for seed in np.flatnonzero(toppled):
            distance = np.linalg.norm(world.robot_poses()[:, :2] - centres[seed, :2], axis=1)
            robot = int(np.argmin(distance))
            controller = controllers[robot]
            found.append(Topple(self.replication, round(time, 2), int(seed), robot,
                                controller.behaviour + (" (carrying)" if controller.carrying else ""),
                                bool(time - self._last_held[seed] < LOST_WITHIN_S)))
        return found


def topples(experiment: Experiment, index: int) -> list[Topple]:
    """Every topple in replication ``index``."""
    sim = replication_simulation(experiment, index, threaded=second_thread())
    watch = ToppleWatch(sim.world, index)
    found = []
    for _ in range(int(round(experiment.duration / SENSING_PERIOD))):
        sim.tick()
        found += watch.update(sim.time, sim.controllers)
    return found


def main(argv: list[str] | None = None) -> int:
    experiment = parse_experiment(__doc__.splitlines()[0], argv)
    if experiment is None:
        return 2
    causes = collections.Counter()
    for index in range(experiment.replications):
        for t in topples(experiment, index):
            cause = t.behaviour + (", lost from the grip" if t.lost_from_grip else "")
            causes[cause] += 1
            print(f"replication {t.replication}, {t.time_s:7.2f} s: seed {t.seed}, robot {t.robot} {cause}")
    print(f"{sum(causes.values())} topples in {experiment.replications} replication(s) "
          f"of {experiment.duration:g} s")
    for cause, count in causes.most_common():
        print(f"{count:4d}  {cause}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
