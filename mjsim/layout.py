"""Where a world's robots and seeds start, and whether they fit: plain geometry, without MuJoCo.

``mjsim.world.build_world`` lays its world out with ``layout``; ``check_layout`` tells, from the seed's radius
alone, whether a configuration can be laid out (the PFSM's runs, which need no world, check the same).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

ROBOT_CLEARANCE = 0.06  # m, centre of a robot to anything: its body plus the open fingers and a margin
SEED_CLEARANCE = 0.012  # m, gap kept between a new seed and anything else when placing
PLACEMENT_TRIES = 2000


class WorldError(ValueError):
    """A world that cannot be built as asked; the message is one sentence for the user."""


@dataclass(frozen=True)
class WorldConfig:
    """What a world holds. ``arena`` is the inner side of the square arena in metres."""

    arena: float = 0.8
    robots: int = 3
    seeds: int = 20
    seed: int = 0
    timestep: float = 0.005

    def check(self) -> None:
        for name in ("robots", "seeds", "seed"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise WorldError(f"{name} must be a whole number, not {value!r}.")
        if self.robots < 1:
            raise WorldError(f"A world needs at least one robot, not {self.robots}.")
        if self.seeds < 0:
            raise WorldError(f"The number of seeds cannot be negative ({self.seeds}).")
        if not (isinstance(self.arena, (int, float)) and math.isfinite(self.arena)):
            raise WorldError(f"The arena side must be a number of metres, not {self.arena!r}.")
        if self.arena < 2 * ROBOT_CLEARANCE:
            raise WorldError(
                f"An arena of {self.arena:g} m is smaller than a robot needs ({2 * ROBOT_CLEARANCE:g} m).")
        if not (0 < self.timestep <= 0.01):
            raise WorldError(f"The timestep must be in (0, 0.01] s, not {self.timestep!r}.")


class _Placer:
    """Rejection sampling of discs that overlap nothing already placed and keep clear of the walls."""

    def __init__(self, half_side: float, rng: np.random.Generator):
        self.half_side = half_side
        self.rng = rng
        self.centres: list[tuple[float, float, float]] = []  # x, y, keep-out radius

    def place(self, radius: float, what: str) -> tuple[float, float]:
        limit = self.half_side - radius
        if limit > 0:
            for _ in range(PLACEMENT_TRIES):
                x, y = self.rng.uniform(-limit, limit, size=2)
                if all(math.hypot(x - cx, y - cy) >= radius + cr for cx, cy, cr in self.centres):
                    self.centres.append((x, y, radius))
                    return float(x), float(y)
        raise WorldError(f"There is no room left in the arena for {what}; ask for fewer objects or a larger arena.")


@dataclass(frozen=True)
class Layout:
    """Where a world's robots and seeds start: (x, y, heading) each, m and rad."""

    robots: list[tuple[float, float, float]]
    seeds: list[tuple[float, float, float]]


def layout(config: WorldConfig, rng: np.random.Generator, seed_radius: float) -> Layout:
    """Draw the start of a world: robots, then seeds, each at a random place clear of the others and of the
    walls, with a random heading.

    Raises:
      WorldError: when there is no room left for one.
    """
    placer = _Placer(config.arena / 2, rng)
    robots, seeds = [], []
    for i in range(config.robots):
        x, y = placer.place(ROBOT_CLEARANCE, f"robot {i + 1} of {config.robots}")
        robots.append((x, y, rng.uniform(-math.pi, math.pi)))
    for i in range(config.seeds):
        x, y = placer.place(seed_radius + SEED_CLEARANCE, f"seed {i + 1} of {config.seeds}")
        seeds.append((x, y, rng.uniform(-math.pi, math.pi)))
    return Layout(robots, seeds)


def check_layout(config: WorldConfig, seed_radius: float) -> None:
    """Whether a world of ``config`` with seeds of ``seed_radius`` (m) can lay its robots and seeds out, as
    ``mjsim.world.build_world`` would, without building it.

    Raises:
      WorldError: as ``build_world`` would, in the same sentence.
    """
    config.check()
    layout(config, np.random.default_rng(config.seed), seed_radius)
