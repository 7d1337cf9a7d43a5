"""An experiment as data: what to simulate, read from a TOML file and the command line.

One file serves both simulators: ``khepera run`` (3D) and ``khepera pfsm`` (the macroscopic model) read
the same keys. A file holds any of the keys below at its top level, optionally a ``[controller]`` table
(3D only) and optionally a ``[pfsm]`` table whose keys are fields of ``PFSMOptions`` (the PFSM only)::

    # experiments/paper/reference.toml
    robots = 3
    seeds = 20
    arena = 0.8          # inner side of the square arena, m
    duration = 1200      # simulated seconds
    replications = 5
    seed = 1
    record_every = 1     # simulated seconds between rows of the time series
    measure = "my_measures.py:spread"   # 3D: a function of the world's truth, more columns (optional)
    ir = "my_khepera_ir.json"           # 3D: an IR model fitted by `khepera calibrate ir --fit` (optional)

    [controller]
    class = "my_controller.py:Avoider"  # optional: the paper's clustering controller by default
    speed = 6            # the class's keyword arguments

    [pfsm]
    duration = 604800    # the PFSM's own duration and replications, where they differ
    single_seed = 0.05

Files an experiment file names (the controller's, the measure's, the IR model, the PFSM's calibration) are
relative to it; the experiment keeps their absolute paths and, in ``sources``, their SHA-256, so that runs
made with another version of a file are told apart (``experiments.loading``).
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from experiments import loading
from experiments.errors import UserError
from mjsim.clusters import DEFAULT_CLUSTER_DISTANCE
from mjsim.units import SENSING_PERIOD  # records fall on whole sensing ticks

SMALLEST_TIMESTEP = 1e-4  # s: 200 physics steps a sensing tick, a run that still ends


class ExperimentError(UserError, ValueError):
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
    area_law: str = "row"  # a cluster's detection area: "row" grows with its seeds, "disc" one per cluster,
    #                        "sweep" met on the path an iteration stands for (pfsm.geometry)
    robot_radius: float | None = None  # m; None: the 3D model's; 0: the robot taken as a point
    calibration: str | None = None  # a calibration.json (relative to the experiment file); None: the paper's
    interference: bool = False  # a calibrated PFSM's constants taken at this setting's interference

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
        if self.area_law not in ("row", "disc", "sweep"):
            raise ExperimentError(f"'pfsm.area_law' must be 'row', 'disc' or 'sweep', not {self.area_law!r}.")
        if self.time_step not in ("initial", "following"):
            raise ExperimentError(f"'pfsm.time_step' must be 'initial' or 'following', not {self.time_step!r}.")
        if self.area_law == "sweep" and self.time_step != "initial":
            raise ExperimentError("'pfsm.area_law' 'sweep' takes the path of the iteration at the start; "
                                  "leave 'pfsm.time_step' at 'initial'.")
        if self.robot_radius is not None and not (_number(self.robot_radius) and math.isfinite(self.robot_radius)
                                                  and self.robot_radius >= 0):
            raise ExperimentError(f"'pfsm.robot_radius' must be a length of 0 m or more, not {self.robot_radius!r}.")
        _positive(self.speed, "pfsm.speed")
        for name in ("detection_range", "seed_spacing"):
            value = getattr(self, name)
            if value is not None:
                _positive(value, f"pfsm.{name}")
        if self.calibration is not None and not isinstance(self.calibration, str):
            raise ExperimentError(f"'pfsm.calibration' must be a file name, not {self.calibration!r}.")
        if not isinstance(self.interference, bool):
            raise ExperimentError(f"'pfsm.interference' must be true or false, not {self.interference!r}.")


@dataclass(frozen=True)
class Experiment:
    """The paper's reference setting by default: 3 robots, 20 seeds, 80 x 80 cm, 20 minutes.

    ``controller`` is the ``[controller]`` table: ``class`` names the robots' controller (the paper's
    clustering controller when left out), the other keys are its keyword arguments. ``measure`` names a
    function called at every recorded moment with the world's truth (``mjsim.WorldTruth``), whose numbers
    become more columns of the time series. ``ir`` is an IR model file (``mjsim.ir.IRModel``), the paper's
    robot's fit by default. ``sources`` is filled in by ``validated``.
    """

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
    measure: str | None = None
    ir: str | None = None
    pfsm: dict = field(default_factory=dict)
    sources: dict = field(default_factory=dict)  # absolute path -> SHA-256 of every file named above

    @property
    def controller_class(self) -> str:
        """The controller's class, as ``experiments.loading`` names it."""
        return self.controller.get("class", loading.DEFAULT_CONTROLLER)

    @property
    def controller_arguments(self) -> dict:
        """The controller's keyword arguments: the ``[controller]`` table without ``class``."""
        return {k: v for k, v in self.controller.items() if k != "class"}

    def named_files(self) -> dict[str, str]:
        """What each file the experiment names is, by absolute path: "controller", "measure" or "IR model"."""
        files = {}
        for spec, what in ((self.controller_class, "controller"), (self.measure, "measure")):
            path = loading.source_file(spec) if spec else None
            if path is not None:
                files[str(path)] = what
        if self.ir is not None:
            files[self.ir] = "IR model"
        return files

    def texts(self) -> dict[str, str]:
        """The text of every file the experiment names, as its ``sources`` know it.

        Raises:
          ExperimentError: for a file that is gone or changed since the experiment was read.
        """
        texts = {}
        for path, what in self.named_files().items():
            text = _read(Path(path), what)
            if self.sources.get(path) not in (None, loading.digest(text)):
                raise ExperimentError(f"The {what} file {path} changed since the experiment was read; run again.")
            texts[path] = text
        return texts

    def pfsm_options(self) -> PFSMOptions:
        return PFSMOptions(**self.pfsm)

    def replication_seeds(self, count: int | None = None) -> list:
        """One ``numpy.random.SeedSequence`` a replication, for the first ``count`` (default: all): replication i
        draws from child i of the experiment seed's, whatever the number of replications."""
        import numpy as np

        return np.random.SeedSequence(self.seed).spawn(self.replications if count is None else count)

    def validated(self, base: Path | None = None) -> "Experiment":
        """This experiment checked, with the files it names resolved (relative to ``base``, default the
        current folder) and their digests in ``sources``.

        Raises:
          ExperimentError: for anything wrong, in one sentence.
        """
        _whole(self.robots, "robots", 1)
        _whole(self.seeds, "seeds", 0)
        _whole(self.replications, "replications", 1)
        _whole(self.seed, "seed", 0)
        for name in ("arena", "duration", "cluster_distance", "record_every", "pose_period", "timestep"):
            _positive(getattr(self, name), name)
        if self.duration < 1:
            raise ExperimentError(f"'duration' must be at least 1 s, not {self.duration!r}.")
        if not _whole_ticks(self.record_every):
            raise ExperimentError(f"'record_every' must be a whole number of {SENSING_PERIOD * 1000:g} ms ticks, "
                                  f"not {self.record_every!r} s.")
        if self.timestep < SMALLEST_TIMESTEP:
            raise ExperimentError(f"'timestep' must be at least {SMALLEST_TIMESTEP:g} s "
                                  f"({round(SENSING_PERIOD / SMALLEST_TIMESTEP)} physics steps a "
                                  f"{SENSING_PERIOD * 1000:g} ms tick), not {self.timestep!r}.")
        steps = SENSING_PERIOD / self.timestep
        if self.timestep > 0.01 or abs(steps - round(steps)) > 1e-6 * steps:
            raise ExperimentError(f"'timestep' must divide the {SENSING_PERIOD * 1000:g} ms tick into whole steps "
                                  f"of at most 10 ms, not {self.timestep!r} s.")
        if not isinstance(self.pfsm, dict):
            raise ExperimentError("'pfsm' must be a table of PFSM options.")
        known_pfsm = {f.name for f in dataclasses.fields(PFSMOptions)}
        for key in self.pfsm:
            if key not in known_pfsm:
                raise ExperimentError(f"Unknown PFSM option '{key}'; known: {', '.join(sorted(known_pfsm))}.")
        self.pfsm_options().check()
        if not isinstance(self.controller, dict):
            raise ExperimentError("'controller' must be a table: its class and keyword arguments.")
        try:
            controller = dict(self.controller)
            spec = loading.canonical(controller.pop("class", loading.DEFAULT_CONTROLLER), base)
            if spec != loading.DEFAULT_CONTROLLER:
                controller = {"class": spec, **controller}
            measure = None if self.measure is None else loading.canonical(self.measure, base)
            checked = dataclasses.replace(self, controller=controller, measure=measure,
                                          ir=None if self.ir is None else _absolute(self.ir, "ir", base))
            texts = {path: _read(Path(path), what) for path, what in checked.named_files().items()}
            checked = dataclasses.replace(checked, sources={p: loading.digest(t) for p, t in sorted(texts.items())})
            checked.check_code(texts)
        except loading.LoadError as error:
            raise ExperimentError(f"{str(error).rstrip('.')}.")
        return checked

    def check_code(self, texts: dict[str, str]) -> None:
        """Load the code and the IR model the experiment names and build one controller, so that a mistake
        shows before any run.

        Raises:
          loading.LoadError: in one sentence.
        """
        import numpy as np

        cls = loading.controller_class(self.controller_class, texts)
        controller = loading.build_controller(cls, self.controller_arguments, np.random.default_rng(0),
                                              self.controller_class)
        period = getattr(controller, "control_period", SENSING_PERIOD)
        if not _whole_ticks(period):
            raise loading.LoadError(f"The controller '{self.controller_class}' has a control_period of {period!r} s, "
                                    f"not a whole number of {SENSING_PERIOD * 1000:g} ms ticks")
        if self.measure is not None:
            loading.measure_function(self.measure, texts)
        if self.ir is not None:
            from mjsim.ir import IRModel

            try:
                IRModel.from_dict(json.loads(texts[self.ir]))
            except (json.JSONDecodeError, ValueError) as error:
                raise loading.LoadError(f"The IR model {self.ir} is not one ({error})")

    def with_overrides(self, base: Path | None = None, **overrides) -> "Experiment":
        given = {k: v for k, v in overrides.items() if v is not None}
        return dataclasses.replace(self, **given).validated(base)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def identity(self) -> dict:
        """What a run folder's records must share with this experiment to be its own: everything but the
        number of replications. Replication i draws from the i-th child of the experiment's seed, whatever
        their number, so a folder can be given more of them and keeps the ones it has."""
        return {k: v for k, v in self.to_dict().items() if k != "replications"}

    @classmethod
    def from_dict(cls, content, where: str = "the experiment") -> "Experiment":
        """An experiment as ``to_dict`` gave it (a run folder's ``run.json``), without reading its files.

        Raises:
          ExperimentError: for content that is not an experiment.
        """
        if not isinstance(content, dict):
            raise ExperimentError(f"{where} is not a table of experiment keys.")
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(content) - names)
        if unknown:
            raise ExperimentError(f"{where} has an unknown key '{unknown[0]}'.")
        experiment = cls(**content)
        for f in dataclasses.fields(cls):
            value, default = getattr(experiment, f.name), getattr(cls(), f.name)
            kinds = (int, float) if isinstance(default, float) else (str,) if f.name in ("measure", "ir") \
                else type(default)
            if value is None and f.name in ("measure", "ir"):
                continue
            if isinstance(value, bool) or not isinstance(value, kinds):
                raise ExperimentError(f"{where} has a '{f.name}' of the wrong kind ({value!r}).")
        return experiment

    @classmethod
    def from_toml(cls, path: Path) -> "Experiment":
        try:
            with open(path, "rb") as f:
                table = tomllib.load(f)
        except FileNotFoundError:
            raise ExperimentError(f"There is no experiment file {path}.")
        except IsADirectoryError:
            raise ExperimentError(f"The experiment file {path} is a folder.")
        except UnicodeDecodeError:
            raise ExperimentError(f"{path} is not UTF-8 text.")
        except tomllib.TOMLDecodeError as error:
            raise ExperimentError(f"{path} is not valid TOML ({error}).")
        names = {f.name for f in dataclasses.fields(cls)} - {"sources"}
        unknown = sorted(set(table) - names)
        if unknown:
            raise ExperimentError(f"Unknown key '{unknown[0]}' in {path}; known keys: {', '.join(sorted(names))}.")
        for section in ("controller", "pfsm"):
            if section in table and not isinstance(table[section], dict):
                raise ExperimentError(f"'{section}' in {path} must be a table.")
        for key in ("measure", "ir"):
            if key in table and not isinstance(table[key], str):
                raise ExperimentError(f"'{key}' in {path} must be a file or code name, not {table[key]!r}.")
        base = Path(path).resolve().parent  # a file named in the experiment file is relative to it
        calibration = table.get("pfsm", {}).get("calibration")
        if isinstance(calibration, str):
            table["pfsm"]["calibration"] = str(base / calibration)
        try:
            return cls(**table).validated(base)
        except TypeError as error:
            raise ExperimentError(f"{path} is malformed ({error}).")


def _read(path: Path, what: str) -> str:
    try:
        return loading.read_text(path, what)
    except loading.LoadError as error:
        raise ExperimentError(f"{str(error).rstrip('.')}.")


def _absolute(path, name: str, base: Path | None) -> str:
    if not isinstance(path, str):
        raise ExperimentError(f"'{name}' must be a file name, not {path!r}.")
    path = Path(path).expanduser()
    return str((path if path.is_absolute() else (base or Path.cwd()) / path).resolve())


def _whole_ticks(seconds) -> bool:
    """Whether ``seconds`` is a whole number of sensing ticks, one at least."""
    ticks = seconds / SENSING_PERIOD if _number(seconds) else float("nan")
    return math.isfinite(ticks) and abs(ticks - round(ticks)) <= 1e-6 and round(ticks) >= 1


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _positive(value, name: str) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise ExperimentError(f"'{name}' must be a positive number, not {value!r}.")


def _whole(value, name: str, minimum: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ExperimentError(f"'{name}' must be a whole number, not {value!r}.")
    if value < minimum:
        raise ExperimentError(f"'{name}' must be at least {minimum}, not {value}.")
