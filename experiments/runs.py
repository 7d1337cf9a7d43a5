"""Running an experiment from Python: what ``khepera run`` and ``khepera pfsm`` do, as functions.

    from experiments import Experiment, run_3d

    run = run_3d(Experiment(robots=2, seeds=10, duration=300,
                            controller={"class": "my_controller.py:Avoider", "speed": 6}), "out/mine")
    run.metadata["final_mean_cluster_size"]

Each writes a run folder (``experiments.records``) that ``khepera render`` and ``khepera measure`` read, and
goes on where it stopped when called again with the same experiment and folder.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

from experiments.errors import RunsFailed, UserError
from experiments.experiment import Experiment, ExperimentError
from experiments.records import RunFolder
from experiments.runner import Configuration, Outcome, PFSMRun, run


@dataclass(frozen=True)
class Run:
    """What ``run_3d`` or ``run_pfsm`` did, and the folder it did it in."""

    folder: RunFolder
    outcome: Outcome

    @property
    def metadata(self) -> dict:
        """The folder's ``run.json``."""
        return self.folder.metadata()


def checked(experiment: Experiment) -> Experiment:
    """``experiment`` validated, and its layout tried: the robots and seeds fit in the arena (the PFSM's runs
    are held to it too, so that one experiment reads the same in both simulators).

    Raises:
      UserError: in one sentence.
    """
    from experiments.runner.macro import ModelSizes
    from mjsim.layout import WorldConfig, WorldError, check_layout

    try:
        experiment = experiment.validated()
    except ExperimentError as error:
        raise UserError(str(error))
    try:
        check_layout(WorldConfig(arena=experiment.arena, robots=experiment.robots, seeds=experiment.seeds,
                                 timestep=experiment.timestep), ModelSizes.measure().seed_radius)
    except WorldError as error:
        raise UserError(str(error))
    return experiment


def configuration_3d(experiment: Experiment, out: Path, name: str = "", video: bool = False,
                     pictures: bool = True) -> Configuration:
    """The 3D configuration of ``experiment`` in ``out``, with its figure, and its pictures unless not
    ``pictures``."""
    from experiments.runner import ThreeD

    return Configuration(name=name or Path(out).name, simulator=ThreeD(pictures=pictures, video=video),
                         experiment=experiment, folder=RunFolder(out))


def run_3d(experiment: Experiment, out: Path | str, jobs: int | None = None, video: bool = False,
           pictures: bool = True, progress: bool | None = None, backend: str = "local",
           address: str | None = None, ship_code: bool = False) -> Run:
    """Run the replications of ``experiment`` not yet in ``out`` in 3D, and make the folder whole.

    Raises:
      UserError: for a bad experiment or a folder that holds another one.
      RunsFailed: when some replication failed (the others are stored).
      KeyboardInterrupt: after storing what finished, when interrupted.
    """
    experiment = checked(experiment)
    outcome = run([configuration_3d(experiment, Path(out), video=video, pictures=pictures)], backend=backend,
                  jobs=jobs, address=address, progress=progress, ship_code=ship_code)
    return _ended(Run(RunFolder(out), outcome), experiment.replications)


def pfsm_configuration(experiment: Experiment, out: Path, sizes=None, calibration=None, name: str = "",
                       source: str = "paper tables", figure: bool = True) -> Configuration:
    """The PFSM configuration of ``experiment`` in ``out``: the paper's tables, or ``calibration``
    (``pfsm.Calibration``, from ``source``).

    Raises:
      UserError: for a model that cannot be made.
    """
    from experiments.runner.macro import ModelSizes, pfsm_model

    sizes = ModelSizes.measure() if sizes is None else sizes
    try:
        model = pfsm_model(experiment, sizes, calibration)
    except ValueError as error:
        raise UserError(str(error))
    return Configuration(name=name or Path(out).name, simulator=PFSMRun(model, figure=figure), experiment=experiment,
                         folder=RunFolder(out), extra={"calibration": source})


def run_pfsm(experiment: Experiment, out: Path | str, calibration=None, source: str = "paper tables",
             sizes=None, jobs: int | None = None, progress: bool | None = None, backend: str = "local",
             address: str | None = None, ship_code: bool = False) -> Run:
    """Run the PFSM of ``experiment`` into ``out`` (see ``pfsm_configuration``), unless it is there.

    Raises:
      UserError: for a bad experiment, a layout the 3D world refuses, or a folder that holds another run.
      RunsFailed: when the run failed.
    """
    experiment = checked(experiment)
    configuration = pfsm_configuration(experiment, Path(out), sizes, calibration, source=source)
    outcome = run([configuration], backend=backend, jobs=jobs, address=address, progress=progress,
                  ship_code=ship_code)
    return _ended(Run(RunFolder(out), outcome), 1)


def _ended(done: Run, tasks: int) -> Run:
    if done.outcome.interrupted:
        raise KeyboardInterrupt
    if done.outcome.failed:
        raise RunsFailed(f"{len(done.outcome.failed)} of {tasks} runs failed (see above and "
                         f"{done.folder.path}/run.json); the others are in {done.folder.path}")
    return done


def with_pfsm_options(experiment: Experiment, **options) -> Experiment:
    """``experiment`` with these ``[pfsm]`` options (None: left as they are).

    Raises:
      UserError: for a bad option.
    """
    table = {**experiment.pfsm, **{k: v for k, v in options.items() if v is not None}}
    try:
        return dataclasses.replace(experiment, pfsm=table).validated()
    except ExperimentError as error:
        raise UserError(str(error))
