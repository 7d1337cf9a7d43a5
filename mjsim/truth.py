"""The world's ground truth at one moment, for measuring an experiment: never for a robot's controller.

An experiment's own measurement (``measure = "module:function"`` in its file, ARGoS's loop functions) is
called with a ``WorldTruth`` at every recorded moment; the numbers it returns become columns of the time
series. Every array is read-only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mjsim.clusters import ClusterStats, held_up, measure, seed_centres

HOLD_REACH = 0.1  # m: a seed held up this close to a robot's centre is that robot's


@dataclass(frozen=True)
class WorldTruth:
    """What is where, in SI units and the world's frame (x east, y north, z up; the arena's centre at 0).

    Attributes:
      time: simulated seconds since the start.
      arena: the inner side of the square arena, m.
      robot_poses: (robots, 3): x, y (m) and heading (rad, counter-clockwise from east) of every robot.
      robot_carrying: (robots,): whether a seed is held up within ``HOLD_REACH`` of each robot.
      seed_centres: (seeds, 3): the centre of every seed, m.
      seed_carried: (seeds,): whether each seed is held up (its centre more than 20 mm above the floor).
      cluster_labels: (seeds,): the cluster of each seed on the floor, 0 to clusters - 1; -1 for carried.
      cluster_distance: m between centres that puts two seeds in one cluster.
    """

    time: float
    arena: float
    robot_poses: np.ndarray
    robot_carrying: np.ndarray
    seed_centres: np.ndarray
    seed_carried: np.ndarray
    cluster_labels: np.ndarray
    cluster_distance: float

    def __post_init__(self):
        for name in ("robot_poses", "robot_carrying", "seed_centres", "seed_carried", "cluster_labels"):
            array = np.array(getattr(self, name))  # a copy of its own, which nobody else writes
            array.flags.writeable = False
            object.__setattr__(self, name, array)

    @property
    def cluster_sizes(self) -> np.ndarray:
        """The number of seeds in each cluster, by label."""
        labels = self.cluster_labels[self.cluster_labels >= 0]
        return np.bincount(labels) if len(labels) else np.zeros(0, dtype=int)

    @classmethod
    def of(cls, world, frame=None, time: float = 0.0, robot_carrying=None, stats: ClusterStats | None = None,
           cluster_distance: float | None = None) -> "WorldTruth":
        """The truth of ``world`` in ``frame`` (anything with ``MjData``'s ``xpos``, ``xmat`` and
        ``geom_xpos``; by default its data now). ``robot_carrying`` and ``stats`` are computed where not
        given."""
        from mjsim.clusters import DEFAULT_CLUSTER_DISTANCE

        distance = DEFAULT_CLUSTER_DISTANCE if cluster_distance is None else cluster_distance
        frame = world.data if frame is None else frame
        centres = seed_centres(world, frame)
        poses = world.robot_poses(frame)
        carried = held_up(centres)
        if stats is None:
            stats = measure(centres, distance)
        if robot_carrying is None:
            near = np.linalg.norm(poses[:, None, :2] - centres[None, carried, :2], axis=2) < HOLD_REACH
            robot_carrying = near.any(axis=1)
        return cls(time=time, arena=world.config.arena, robot_poses=poses, robot_carrying=robot_carrying,
                   seed_centres=centres, seed_carried=carried, cluster_labels=stats.labels,
                   cluster_distance=distance)
