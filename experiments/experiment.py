"""An experiment as data: what to simulate, read from a TOML file and the command line.

One file serves both simulators: ``khepera run`` (3D) and ``khepera pfsm`` (the macroscopic model) read
the same keys. A file holds any of the keys below at its top level, optionally a ``[controller]`` table
whose keys are fields of ``controllers.clustering.ClusteringParameters`` (3D only), and optionally a
``[pfsm]`` table whose keys are fields of ``PFSMOptions`` (the PFSM only)::

    # experiments/paper/reference.toml
    robots = 3
    seeds = 20
    arena = 0.8          # inner side of the square arena, m
    duration = 1200      # simulated seconds
    replications = 5
    seed = 1
    record_every = 1     # simulated seconds between rows of the time series

    [controller]
    search_speed = 10

    [pfsm]
    duration = 604800    # the PFSM's own duration and replications, where they differ
    single_seed = 0.05
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from controllers.clustering import ClusteringParameters
from mjsim.clusters import DEFAULT_CLUSTER_DISTANCE
from mjsim.simulation import SENSING_PERIOD  # records fall on whole sensing ticks



class ExperimentError(ValueError):
    """A bad experiment description; the message is one sentence for the user."""


@dataclass(frozen=True)
class PFSMOptions:
    """The PFSM's own settings (``pfsm.PFSM``); ``None`` takes the experiment's value or the measured one."""

    duration: float | None = None  # simulated seconds, when the PFSM runs longer than the 3D runs
    replications: int | None = None
    record_every: float | None = None  # s between recorded states
    single_seed: float = 0.0  # probability that a carrying robot finding no cluster drops its seed alone
    time_step: str = "initial"  # the iteration's duration from the clusters at the start, or "following"
    speed: float = 0.08  # m/s, the robots' mean speed (the paper)
    detection_range: float | None = None  # m from the body; None: measured with the 3D model's IR sensors
    seed_spacing: float | None = None  # m between the centres of neighbours in a cluster; None: touching
    calibration: str | None = None  # a calibration.json (relative to the experiment file); None: the paper's

    def check(self) -> None:
        if self.duration is not None:
            _positive(self.duration, "pfsm.duration")
        if self.replications is not None:
            _whole(self.replications, "pfsm.replications", 1)
        if self.record_every is not None:
            _positive(self.record_every, "pfsm.record_every")
        if isinstance(self.single_seed, bool) or not isinstance(self.single_seed, (int, float)) \
                or not 0 <= self.single_seed <= 1:
            raise ExperimentError(f"'pfsm.single_seed' must be a probability from 0 to 1, not {self.single_seed!r}.")
        if self.time_step not in ("initial", "following"):
            raise ExperimentError(f"'pfsm.time_step' must be 'initial' or 'following', not {self.time_step!r}.")
        _positive(self.speed, "pfsm.speed")
        for name in ("detection_range", "seed_spacing"):
            value = getattr(self, name)
            if value is not None:
                _positive(value, f"pfsm.{name}")
        if self.calibration is not None and not isinstance(self.calibration, str):
            raise ExperimentError(f"'pfsm.calibration' must be a file name, not {self.calibration!r}.")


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
    record_every: float = 1.0  # s between rows of the time series, a whole number of 20 ms ticks
    pose_period: float = 1.0  # s between recorded robot and seed poses (for rendering later)
    timestep: float = 0.005
    controller: dict = field(default_factory=dict)
    pfsm: dict = field(default_factory=dict)

    def controller_parameters(self) -> ClusteringParameters:
        given = {k: tuple(v) if isinstance(v, list) else v for k, v in self.controller.items()}
        return dataclasses.replace(ClusteringParameters(), **given)

    def pfsm_options(self) -> PFSMOptions:
        return PFSMOptions(**self.pfsm)

    def validated(self) -> "Experiment":
        _whole(self.robots, "robots", 1)
        _whole(self.seeds, "seeds", 0)
        _whole(self.replications, "replications", 1)
        _whole(self.seed, "seed", 0)
        for name in ("arena", "duration", "cluster_distance", "record_every", "pose_period", "timestep"):
            _positive(getattr(self, name), name)
        if self.duration < 1:
            raise ExperimentError(f"'duration' must be at least 1 s, not {self.duration!r}.")
        ticks = self.record_every / SENSING_PERIOD
        if abs(ticks - round(ticks)) > 1e-6 or round(ticks) < 1:
            raise ExperimentError(f"'record_every' must be a whole number of {SENSING_PERIOD * 1000:g} ms ticks, "
                                  f"not {self.record_every!r} s.")
        if not isinstance(self.pfsm, dict):
            raise ExperimentError("'pfsm' must be a table of PFSM options.")
        known_pfsm = {f.name for f in dataclasses.fields(PFSMOptions)}
        for key in self.pfsm:
            if key not in known_pfsm:
                raise ExperimentError(f"Unknown PFSM option '{key}'; known: {', '.join(sorted(known_pfsm))}.")
        self.pfsm_options().check()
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
        for section in ("controller", "pfsm"):
            if section in table and not isinstance(table[section], dict):
                raise ExperimentError(f"'{section}' in {path} must be a table.")
        calibration = table.get("pfsm", {}).get("calibration")
        if isinstance(calibration, str):  # a file named in the experiment file is relative to it
            table["pfsm"]["calibration"] = str(Path(path).parent / calibration)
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


def _positive(value, name: str) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise ExperimentError(f"'{name}' must be a positive number, not {value!r}.")


def _whole(value, name: str, minimum: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ExperimentError(f"'{name}' must be a whole number, not {value!r}.")
    if value < minimum:
        raise ExperimentError(f"'{name}' must be at least {minimum}, not {value}.")
