"""The paper's Tables 1 and 2 measured in the 3D simulation: how often a cluster that a robot finds grows or shrinks.

The paper's probabilistic model rests on two tables: the probability that a robot carrying a seed adds it
to a cluster of n seeds once it has found the cluster (construction, Table 1), and that a robot without one
takes a seed from it (destruction, Table 2). This runs replications like ``khepera run`` and, each time a
robot's discrimination ends with a seed on the floor within ``REACH`` of its front, notes the size of that
seed's cluster. A cluster called an obstacle is found and left as it was, as in the paper. One called a
seed is followed until the robot searches again: a carrying robot *built* if the seed it carried now lies
in that cluster, an empty one *destroyed* if it now holds a seed that was in it. Prints both tables beside
the paper's.

    python -m experiments.cluster_tables [EXPERIMENT.toml] [--replications N] [--duration S]
"""

from __future__ import annotations

import collections
import sys
from dataclasses import dataclass

import numpy as np

from experiments.diagnostic_cli import parse_experiment, total_over_replications
from experiments.experiment import Experiment
from experiments.runner import cores_to_spare, replication_simulation
from mjsim.clusters import held_up, measure, seed_centres
from mjsim.simulation import SENSING_PERIOD

REACH = 0.04  # m from the robot's front to the nearest seed's centre: that seed is the one found
FRONT = 0.045  # m ahead of the robot's centre: its front (27.5 mm) and the gap a discrimination ends at
# The paper's tables, by cluster size 0, 1, 2, ... (Table 1 is legible up to 9 seeds).
PAPER_CONSTRUCTION = (0.0, 0.51, 0.44, 0.38, 0.34, 0.30, 0.27, 0.25, 0.23, 0.21)
PAPER_DESTRUCTION = (0.0, 1.0, 0.37, 0.31, 0.27, 0.24, 0.22, 0.20, 0.18, 0.17, 0.15)


@dataclass
class _Encounter:
    carrying: bool
    size: int
    members: set[int]  # the seeds of the cluster found
    held: int | None  # the seed the robot carried, if it did


def _held_by(robot_xy: np.ndarray, centres: np.ndarray) -> int | None:
    """The carried seed nearest the robot, within 10 cm."""
    carried = np.flatnonzero(held_up(centres))
    if not len(carried):
        return None
    distance = np.linalg.norm(centres[carried, :2] - robot_xy, axis=1)
    return int(carried[np.argmin(distance)]) if distance.min() < 0.1 else None


def cluster_tables(experiment: Experiment, index: int) -> collections.Counter:
    """Counts of (carrying, cluster size, "found" | "changed") over one replication."""
    sim = replication_simulation(experiment, index, threaded=cores_to_spare())
    world, controllers = sim.world, sim.controllers
    counts = collections.Counter()
    decided = [0] * len(controllers)
    following: list[_Encounter | None] = [None] * len(controllers)
    for _ in range(int(round(experiment.duration / SENSING_PERIOD))):
        sim.tick()
        new = [len(c.decisions) > d for c, d in zip(controllers, decided)]
        ending = [f is not None and (c.behaviour_name == "searching" or n)
                  for c, f, n in zip(controllers, following, new)]
        if not any(new) and not any(ending):
            continue
        centres = seed_centres(world)
        stats = measure(centres, experiment.cluster_distance)
        poses = world.robot_poses()
        for r, controller in enumerate(controllers):
            if ending[r]:
                found = following[r]
                if found.carrying:
                    changed = (found.held is not None and stats.labels[found.held] >= 0
                               and any(stats.labels[found.held] == stats.labels[m] for m in found.members
                                       if stats.labels[m] >= 0))
                else:
                    changed = _held_by(poses[r, :2], centres) in found.members
                counts[(found.carrying, found.size, "changed")] += changed
                following[r] = None
            if not new[r]:
                continue
            decided[r] = len(controller.decisions)
            decision = controller.decisions[-1]
            if decision not in ("seed", "obstacle"):
                continue
            x, y, heading = poses[r]
            front = np.array([x + FRONT * np.cos(heading), y + FRONT * np.sin(heading)])
            distance = np.linalg.norm(centres[:, :2] - front, axis=1)
            distance[stats.labels < 0] = np.inf
            nearest = int(np.argmin(distance))
            if distance[nearest] > REACH:
                continue  # a wall or a robot
            members = set(np.flatnonzero(stats.labels == stats.labels[nearest]).tolist())
            encounter = _Encounter(controller.carrying, len(members), members,
                                   _held_by(poses[r, :2], centres) if controller.carrying else None)
            counts[(encounter.carrying, encounter.size, "found")] += 1
            if decision == "seed":
                following[r] = encounter
    return counts


def _paper(table: tuple[float, ...], size: int) -> str:
    return f"{table[size]:.2f}" if size < len(table) else "-"


def main(argv: list[str] | None = None) -> int:
    experiment = parse_experiment(__doc__.splitlines()[0], argv, 1200.0)
    if experiment is None:
        return 2
    total = total_over_replications(experiment, cluster_tables)
    sizes = sorted({size for _, size, _ in total})
    print(f"{'cluster':>7s} | {'construction (carrying)':^34s} | {'destruction (not carrying)':^34s}")
    print(f"{'size':>7s} | {'found':>6s} {'built':>6s} {'share':>6s} {'paper':>6s} {'':6s} | "
          f"{'found':>6s} {'took':>6s} {'share':>6s} {'paper':>6s}")
    for size in sizes:
        row = [f"{size:7d} |"]
        for carrying, table in ((True, PAPER_CONSTRUCTION), (False, PAPER_DESTRUCTION)):
            found, changed = total[(carrying, size, "found")], total[(carrying, size, "changed")]
            share = f"{changed / found:6.2f}" if found else f"{'-':>6s}"
            row.append(f"{found:6d} {changed:6d} {share} {_paper(table, size):>6s}")
        print(" ".join(row[:2]) + f" {'':6s} | " + row[2])
    return 0


if __name__ == "__main__":
    sys.exit(main())
