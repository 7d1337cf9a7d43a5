"""What a reproduction runs: the figures of ``experiments/paper/figures.toml`` and the experiment files they name.

Every file a chosen figure names runs once per model, into ``<out>/<model>/<file name>/``:

- ``3d``: the 3D simulation (``khepera run``);
- ``pfsm``: the PFSM with the paper's tables (``khepera pfsm``);
- ``pfsm-following``: the same with the iteration's duration following the clusters as they merge;
- ``pfsm-calibrated``: the PFSM with the tables and rates measured in the 3D runs of ``calibrate_on``
  (which therefore always runs in 3D), predicting every other setting without recalibrating;
- ``pfsm-interference``: the same calibration with its constants taken at each setting's interference
  between robots, measured in the same 3D runs (``pfsm.interference``).

Files under a figure's ``pfsm_only`` run in the ``pfsm`` model alone.
"""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass
from pathlib import Path

from experiments.errors import UserError
from experiments.experiment import Experiment, ExperimentError

PAPER = Path(__file__).resolve().parents[1] / "paper"
FIGURES = ("fig9", "fig10", "fig11", "fig12", "fig13")
MODELS = ("3d", "pfsm", "pfsm-following", "pfsm-calibrated", "pfsm-interference")
CALIBRATED = ("pfsm-calibrated", "pfsm-interference")  # the models calibrated on the 3D runs
#: What a model sets in an experiment's ``[pfsm]`` table beyond the plain PFSM's (``model_experiment``).
PFSM_OPTIONS = {"pfsm-following": {"time_step": "following"}, "pfsm-interference": {"interference": True}}
MODEL_NAMES = {"3d": "3D simulation", "pfsm": "PFSM, paper's tables", "pfsm-following":
               "PFSM, paper's tables, iterations following the clusters", "pfsm-calibrated": "PFSM, calibrated on 3D",
               "pfsm-interference": "PFSM, calibrated on 3D, with interference"}


def model_experiment(model: str, experiment: Experiment) -> Experiment:
    """``experiment`` as ``model`` runs it: its ``[pfsm]`` table with the model's options (``PFSM_OPTIONS``)."""
    options = PFSM_OPTIONS.get(model)
    return dataclasses.replace(experiment, pfsm={**experiment.pfsm, **options}) if options else experiment


@dataclass(frozen=True)
class Figure:
    name: str
    caption: str
    runs: tuple[str, ...]
    label: str
    times: tuple[float, ...]
    rows: tuple[tuple[str, ...], ...] = ()
    quantity: str = "mean_cluster_size"
    pfsm_only: tuple[str, ...] = ()
    pfsm_times: tuple[float, ...] = ()

    @property
    def panel_rows(self) -> tuple[tuple[str, ...], ...]:
        return self.rows or (self.runs,)


@dataclass
class Plan:
    figures: dict[str, Figure]
    experiments: dict[str, Experiment]
    calibrate_on: str
    out: Path

    def names(self, model: str) -> list[str]:
        """The experiment files that run in ``model``, in the order the figures name them."""
        names = []
        for figure in self.figures.values():
            names += list(figure.runs) + (list(figure.pfsm_only) if model == "pfsm" else [])
        if model in ("3d", *CALIBRATED):
            names.append(self.calibrate_on)
        return list(dict.fromkeys(names))

    def folder(self, model: str, name: str) -> Path:
        return self.out / model / name

    def label(self, name: str, figure: Figure) -> str:
        e = self.experiments[name]
        text = figure.label.format(robots=e.robots, seeds=e.seeds, arena=e.arena, arena_cm=round(e.arena * 100))
        return text.replace("1 robots", "1 robot") if text.startswith("1 robots") else text


def load_plan(which: list[str], out: Path, replications: int | None = None, duration: float | None = None,
              directory: Path = PAPER) -> Plan:
    """The plan for the figures ``which`` ("all" for every one), with every file's replications and
    duration (3D and PFSM) replaced by ``replications`` and ``duration`` where given.

    Raises:
      UserError: for an unknown figure, or a missing or malformed file.
    """
    path = directory / "figures.toml"
    try:
        table = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise UserError(f"There is no {path}")
    except tomllib.TOMLDecodeError as error:
        raise UserError(f"{path} is not valid TOML ({error})")
    chosen = list(FIGURES) if "all" in which else list(dict.fromkeys(which))
    unknown = [w for w in chosen if w not in table]
    if unknown:
        raise UserError(f"Unknown figure '{unknown[0]}'; choose among {', '.join(FIGURES)} or all")
    fields = {f.name for f in dataclasses.fields(Figure)} - {"name"}
    figures = {}
    for name in chosen:
        entry = table[name]
        extra = set(entry) - fields
        if extra:
            raise UserError(f"Unknown key '{sorted(extra)[0]}' for {name} in {path}")
        try:
            figures[name] = Figure(name=name, **{k: tuple(tuple(r) for r in v) if k == "rows" else
                                                 (tuple(v) if isinstance(v, list) else v) for k, v in entry.items()})
        except TypeError as error:
            raise UserError(f"{name} in {path} is incomplete ({error})")
    calibrate_on = table.get("calibrate_on", "reference")
    names = {calibrate_on}
    for figure in figures.values():
        names |= set(figure.runs) | set(figure.pfsm_only)
    experiments = {}
    for name in sorted(names):
        try:
            experiment = Experiment.from_toml(directory / f"{name}.toml")
            pfsm = dict(experiment.pfsm)
            for key, value in (("replications", replications), ("duration", duration)):
                if value is not None and key in pfsm:
                    pfsm[key] = value
            experiment = dataclasses.replace(experiment, pfsm=pfsm).with_overrides(
                replications=replications, duration=duration)
        except ExperimentError as error:
            raise UserError(str(error))
        experiments[name] = experiment
    return Plan(figures=figures, experiments=experiments, calibrate_on=calibrate_on, out=out)
