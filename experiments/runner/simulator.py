"""What the runner asks of a simulator, and the task it hands a backend.

The runner knows tasks, backends and folders; a simulator tells it the rest through ``Simulator``, so that
adding a third (a Gymnasium rollout, a batch on a GPU) adds a class, not branches. Two implement it:
``experiments.runner.three_d.ThreeD`` (one task per replication) and ``experiments.runner.pfsm.PFSMRun``
(one task for all replications, which the PFSM simulates at once).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Protocol

from experiments.experiment import Experiment
from experiments.records import RunFolder


@dataclass(frozen=True)
class Stored:
    """What a folder holds of a configuration's tasks: the keys stored whole, and a note for each that
    was stored but damaged (it runs again)."""

    keys: list
    damaged: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class Assembled:
    """What ``Simulator.assemble`` made: the summary for ``run.json``, and warnings (pictures that could not
    be made, say)."""

    summary: dict
    warnings: list[str] = field(default_factory=list)


class Simulator(Protocol):
    """One simulator of an experiment, as the runner sees it. ``run`` is pure: the same task gives the same
    result on any backend, so a simulator object travels to workers with its tasks (it must pickle)."""

    name: str  # the folder's kind, in its run.json: "3d", "pfsm"
    per_core: bool  # its tasks each keep a core busy for long (3D); False: short ones (the PFSM)

    def description(self, experiment: Experiment) -> dict:
        """What a folder's records must match besides the simulator and the experiment (the PFSM's model)."""

    def metadata(self, experiment: Experiment) -> dict:
        """More for ``run.json``, not compared (the controller's full parameters, say)."""

    def files(self, experiment: Experiment) -> list[str]:
        """The folder-level files ``assemble`` makes: a folder lacking one is not whole."""

    def keys(self, experiment: Experiment) -> list:
        """The tasks of an experiment: replication indices (3D), or one for all (PFSM)."""

    def sim_seconds(self, experiment: Experiment) -> float:
        """Simulated seconds one task covers, for the progress bar."""

    def cost(self, experiment: Experiment) -> float:
        """A rough relative cost of one task, to start the longest first."""

    def warm_up(self):
        """Start compiling, in the background, what its tasks will need (``mjsim.warm_up``); returns what
        ``mjsim.warm_up.finish`` waits for, or None."""

    def run(self, task: "Task", progress: Callable[[float], None] | None, threaded, threads: int | None):
        """Run one task, calling ``progress(seconds)`` as simulated time passes; returns its result."""

    def stored(self, folder: RunFolder, experiment: Experiment) -> Stored:
        """The tasks stored whole in ``folder``.

        Raises:
          UserError: for a stored task of another experiment.
        """

    def store(self, folder: RunFolder, task: "Task", result) -> None:
        """Store one task's result, its marker last."""

    def assemble(self, folder: RunFolder, experiment: Experiment) -> Assembled:
        """The folder-level files, rebuilt from the stored tasks (all stored); idempotent."""

    def summarise(self, folder: RunFolder, experiment: Experiment) -> dict:
        """The summary for ``run.json`` of what is stored so far."""


@dataclass(frozen=True)
class Task:
    """One unit of work: a simulator, its experiment, which part (``key``), and the text of the files the
    experiment names, so that a worker anywhere runs the same code."""

    simulator: Simulator
    experiment: Experiment
    key: int | None
    label: str  # the configuration's name, for messages
    texts: dict = field(default_factory=dict)

    @property
    def sim_seconds(self) -> float:
        return self.simulator.sim_seconds(self.experiment)

    @property
    def cost(self) -> float:
        return self.simulator.cost(self.experiment)

    def run(self, progress: Callable[[float], None] | None = None, threaded: bool | str = False,
            threads: int | None = None):
        return self.simulator.run(self, progress, threaded, threads)

    def seed_text(self) -> str:
        where = f", replication {self.key} (seed sequence spawn key ({self.key},))" if self.key is not None else ""
        return f"{self.label}: {self.simulator.name}, seed {self.experiment.seed}{where}"


def execute(task: Task, progress: Callable[[float], None] | None = None, threaded: bool | str = False,
            threads: int | None = None):
    """Run one task; what every backend calls (tests replace it to inject failures)."""
    return task.run(progress, threaded, threads)
