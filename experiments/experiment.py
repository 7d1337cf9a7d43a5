"""An experiment as data: what to simulate, read from a TOML file and the command line.

A file holds any of the keys below at its top level, and optionally a ``[controller]`` table whose keys
are fields of ``controllers.clustering.ClusteringParameters``::

    # experiments/paper/reference.toml
    robots = 3
    seeds = 20
    arena = 0.8          # inner side of the square arena, m
    duration = 1200      # simulated seconds
    replications = 5
    seed = 1

    [controller]
    search_speed = 10
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from controllers.clustering import ClusteringParameters
from mjsim.clusters import DEFAULT_CLUSTER_DISTANCE


class ExperimentError(ValueError):
    """A bad experiment description; the message is one sentence for the user."""


@dataclass(frozen=True)
class Experiment:
    """The paper's reference setting by default: 3 robots, 20 seeds, 80 x 80 cm, 20 minutes."""

    robots: int = 3
    seeds: int = 20
    arena: float = 0.8
    duration: float = 1200.0
    replications: int = 1
    seed: int = 0
    cluster_distance: float = DEFAULT_CLUSTER_DISTANCE
    pose_period: float = 1.0  # s between recorded robot and seed poses (for rendering later)
    timestep: float = 0.005
    controller: dict = field(default_factory=dict)

    def controller_parameters(self) -> ClusteringParameters:
        given = {k: tuple(v) if isinstance(v, list) else v for k, v in self.controller.items()}
        return dataclasses.replace(ClusteringParameters(), **given)

    def validated(self) -> "Experiment":
        _whole(self.robots, "robots", 1)
        _whole(self.seeds, "seeds", 0)
        _whole(self.replications, "replications", 1)
        _whole(self.seed, "seed", 0)
        for name in ("arena", "duration", "cluster_distance", "pose_period", "timestep"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or value <= 0:
                raise ExperimentError(f"'{name}' must be a positive number, not {value!r}.")
        if self.duration < 1:
            raise ExperimentError(f"'duration' must be at least 1 s, not {self.duration!r}.")
        known = {f.name: f for f in dataclasses.fields(ClusteringParameters)}
        for key, value in self.controller.items():
            if key not in known:
                raise ExperimentError(f"Unknown controller parameter '{key}'.")
            default = getattr(ClusteringParameters(), key)
            if not _like(value, default):
                raise ExperimentError(f"Controller parameter '{key}' must be like {default!r}, not {value!r}.")
        return self

    def with_overrides(self, **overrides) -> "Experiment":
        given = {k: v for k, v in overrides.items() if v is not None}
        return dataclasses.replace(self, **given).validated()

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_toml(cls, path: Path) -> "Experiment":
        try:
            with open(path, "rb") as f:
                table = tomllib.load(f)
        except FileNotFoundError:
            raise ExperimentError(f"There is no experiment file {path}.")
        except tomllib.TOMLDecodeError as error:
            raise ExperimentError(f"{path} is not valid TOML ({error}).")
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(table) - names)
        if unknown:
            raise ExperimentError(f"Unknown key '{unknown[0]}' in {path}; known keys: {', '.join(sorted(names))}.")
        if "controller" in table and not isinstance(table["controller"], dict):
            raise ExperimentError(f"'controller' in {path} must be a table of controller parameters.")
        return cls(**table).validated()


def _like(value, default) -> bool:
    """A TOML value that can stand for ``default``: ints for floats, lists of numbers for tuples."""
    if isinstance(value, bool) or isinstance(default, bool):
        return isinstance(value, bool) and isinstance(default, bool)
    if isinstance(default, float):
        return isinstance(value, (int, float))
    if isinstance(default, tuple):
        return (isinstance(value, (list, tuple)) and len(value) == len(default)
                and all(_like(v, d) for v, d in zip(value, default)))
    return isinstance(value, type(default))


def _whole(value, name: str, minimum: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ExperimentError(f"'{name}' must be a whole number, not {value!r}.")
    if value < minimum:
        raise ExperimentError(f"'{name}' must be at least {minimum}, not {value}.")
