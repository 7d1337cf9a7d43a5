"""Detection areas: where in the arena a robot, taken as a point, finds a cluster.

The paper's first random process (figure 8a) puts the robot at a random place each iteration; it has found
a cluster when that place lies in the cluster's detection area, so a cluster is found with probability
(its detection area) / (the arena's surface). Here the areas come from the set-up's geometry:

- a cluster is an array of n seeds in a row, neighbours ``seed_spacing`` apart centre to centre
  (section 2.1.2: "the typical form of a cluster will be more or less an array of objects"); by default
  the seeds touch, ``seed_spacing`` = 2 ``seed_radius``;
- a robot notices a seed when the seed's nearest surface comes within ``detection_range`` of the robot's
  body (its front sensors' range for a seed), so the robot's centre is then within
  R = ``robot_radius`` + ``detection_range`` + ``seed_radius`` of the seed's centre;
- the detection area of the array is the set of points within R of any of its seeds' centres: a stadium,
  a disc of radius R stretched along the row,

      a(n) = pi R^2 + 2 R (n - 1) seed_spacing.

The sizes come in as parameters: ``khepera pfsm`` reads the radii from the MJCF and measures the range with
the 3D model's IR sensors (``mjsim.ir_bench.seed_notice_distance``). Because a(n) is linear in n, the
total area of all clusters depends only on how many clusters there are and how many seeds lie in them.

The paper does not say which law it used. The other readings it allows:

- ``area_law="disc"``: a fixed area per cluster, a(n) = pi R^2 whatever its size (a cluster seen as a point);
- ``area_law="sweep"``: the robot does not land at a random place but drives a distance d in a random
  direction during an iteration (``sweep``), and finds the cluster if its path passes within R of a seed.
  The points it may start from make the stadium swept along the path: by Cauchy's formula for the mean
  width of a convex shape (its perimeter over pi), on average over the directions

      a(n) = pi R^2 + 2 R (n - 1) s + d (2 pi R + 2 (n - 1) s) / pi,

  with s the seed spacing: a long row is met more often side-on than a short one;
- ``robot_radius = 0``, with any law: the robot taken as a point, R = ``detection_range`` + ``seed_radius``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


AREA_LAWS = ("row", "disc", "sweep")


@dataclass(frozen=True)
class Geometry:
    """Sizes in metres."""

    seed_radius: float
    robot_radius: float
    detection_range: float
    seed_spacing: float | None = None  # centre to centre along an array; None: seeds touching
    area_law: str = "row"  # "row": a(n) grows with n; "disc": pi R^2 for every size; "sweep": met on a path
    sweep: float = 0.0  # the path an iteration stands for under "sweep", m

    def __post_init__(self):
        for name in ("seed_radius", "robot_radius", "detection_range"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be a length of 0 m or more, not {value!r}")
        if self.seed_spacing is not None and not (math.isfinite(self.seed_spacing) and self.seed_spacing > 0):
            raise ValueError(f"seed_spacing must be a positive length, not {self.seed_spacing!r}")
        if self.area_law not in AREA_LAWS:
            raise ValueError(f"area_law must be one of {', '.join(AREA_LAWS)}, not {self.area_law!r}")
        if not (math.isfinite(self.sweep) and self.sweep >= 0) or (self.sweep > 0) != (self.area_law == "sweep"):
            raise ValueError(f"sweep must be a positive length with area_law 'sweep', and 0 with any other law, "
                             f"not {self.sweep!r}")

    @property
    def spacing(self) -> float:
        return 2 * self.seed_radius if self.seed_spacing is None else self.seed_spacing

    @property
    def reach(self) -> float:
        """R: the robot's centre within this distance of a seed's centre finds the seed."""
        return self.robot_radius + self.detection_range + self.seed_radius

    def detection_area(self, n) -> np.ndarray:
        """a(n) in m^2 for clusters of n seeds (0 for n = 0)."""
        n = np.asarray(n, float)
        if self.area_law == "disc":
            return np.where(n >= 1, math.pi * self.reach ** 2, 0.0)
        area = math.pi * self.reach ** 2 + 2 * self.reach * (n - 1) * self.spacing \
            + self.sweep * (2 * math.pi * self.reach + 2 * (n - 1) * self.spacing) / math.pi
        return np.where(n >= 1, area, 0.0)

    def total_area(self, clusters, seeds_in_clusters) -> np.ndarray:
        """The summed detection area of ``clusters`` clusters holding ``seeds_in_clusters`` seeds, m^2."""
        clusters = np.asarray(clusters, float)
        seeds = np.asarray(seeds_in_clusters, float)
        if self.area_law == "disc":
            return clusters * math.pi * self.reach ** 2 + 0.0 * seeds
        per_seed = 2 * self.spacing * (self.reach + self.sweep / math.pi)
        return clusters * (math.pi * self.reach ** 2 + 2 * self.sweep * self.reach - per_seed) + seeds * per_seed

    def to_dict(self) -> dict:
        return {"seed_radius": self.seed_radius, "robot_radius": self.robot_radius,
                "detection_range": self.detection_range, "seed_spacing": self.spacing, "reach": self.reach,
                "area_law": self.area_law, **({"sweep": self.sweep} if self.area_law == "sweep" else {})}
