"""The runner: configurations of either simulator become tasks, run on local processes or on Ray.

A *configuration* is one experiment in one simulator, with its run folder (``experiments.records``). It
becomes tasks: one per replication in 3D, one for all replications in the PFSM (which simulates them at
once). Every task's seed derives from the experiment's (``SeedSequence(seed)``, child per replication), so
where and in which order a task runs does not change its result.

``run`` executes the tasks not yet done, longest first, on a backend (``experiments.runner.backends``:
``"local"`` processes over all cores by default, or ``"ray"``), stores each result as it comes in, and
finishes a configuration (its folder's tables, ``run.json``, figures and pictures) once its last task is
in. A configuration already finished in its folder is skipped; a folder holding a different experiment is
refused. A failing task is reported with its configuration and seed while the others go on. One progress
bar counts the runs and the simulated seconds.
"""

from __future__ import annotations

import dataclasses
import platform
import sys
import time
from dataclasses import dataclass, field
from importlib import metadata
from typing import Callable

from tqdm import tqdm

from experiments.errors import UserError
from experiments.experiment import Experiment
from experiments.records import RunFolder, as_json, write_json

PACKAGES = ("mujoco", "numpy", "numba", "trimesh", "opencv-python-headless", "imageio", "matplotlib", "tqdm", "ray")


@dataclass(frozen=True)
class Task:
    """One unit of work: a 3D replication, or every replication of a PFSM configuration."""

    simulator: str
    experiment: Experiment
    replication: int | None  # None: all (PFSM)
    label: str  # the configuration's name, for messages
    model: object = None  # the PFSM (pfsm.PFSM) for a PFSM task

    @property
    def sim_seconds(self) -> float:
        if self.simulator == "3d":
            return self.experiment.duration
        from experiments.runner.macro import duration_and_replications

        duration, replications = duration_and_replications(self.experiment)
        return duration * replications

    @property
    def cost(self) -> float:
        """A rough relative cost, to start the longest tasks first."""
        if self.simulator == "pfsm":
            return 0.0
        return self.experiment.duration * (2.0 + self.experiment.robots + self.experiment.seeds / 20)

    def seed_text(self) -> str:
        where = f", replication {self.replication} (seed sequence spawn key ({self.replication},))" \
            if self.replication is not None else ""
        return f"{self.label}: {self.simulator}, seed {self.experiment.seed}{where}"


def execute(task: Task, progress: Callable[[float], None] | None = None, threaded: bool | str = False,
            threads: int | None = None):
    """Run one task; returns its result (``three_d.Replication`` or ``pfsm.Records``)."""
    if task.simulator == "3d":
        from experiments.runner.three_d import run_replication

        return run_replication(task.experiment, task.replication, progress=progress, threaded=threaded)
    from experiments.runner.macro import run_pfsm

    records = run_pfsm(task.experiment, task.model, threads=threads)
    if progress is not None:
        progress(task.sim_seconds)
    return records


@dataclass
class Configuration:
    """One experiment in one simulator, and its run folder.

    Args:
      name: how messages and figures call it.
      simulator: "3d" or "pfsm".
      experiment: what to run.
      folder: where its records go.
      model: the PFSM (``pfsm.PFSM``) for "pfsm".
      finish: called with the configuration once all its tasks are in (figures, pictures).
      extra: more for its ``run.json`` (a calibration's source, say).
    """

    name: str
    simulator: str
    experiment: Experiment
    folder: RunFolder
    model: object = None
    finish: Callable[["Configuration"], None] | None = None
    extra: dict = field(default_factory=dict)
    failures: list[str] = field(default_factory=list)
    wall_time_s: float = 0.0
    _started: float = 0.0
    _records: object = None  # the PFSM's records once in (a 3D replication's live in its folder)

    def description(self) -> dict:
        """What must match for a folder's records to belong to this configuration."""
        content = {"simulator": self.simulator, "experiment": self.experiment.to_dict()}
        if self.simulator == "pfsm":
            from experiments.runner.macro import describe

            content["model"] = describe(self.model)
        return content

    def check_folder(self) -> None:
        """Refuse a folder that holds another configuration's records."""
        if not self.folder.exists():
            return
        try:
            existing = self.folder.metadata()
        except UserError as error:
            raise UserError(f"{error}; choose another output folder")
        mine = as_json(self.description())
        theirs = {key: existing.get(key) for key in mine}
        if theirs != mine:
            differ = [k for k in mine if theirs.get(k) != mine[k]]
            detail = ""
            if "experiment" in differ:
                keys = [k for k in mine["experiment"] if (theirs.get("experiment") or {}).get(k) != mine["experiment"][k]]
                detail = f" ({', '.join(keys)} differ)"
            raise UserError(f"{self.folder.path} holds the records of another {differ[0]}{detail}; "
                            f"choose another output folder or remove it")

    def finished(self) -> bool:
        if not self.folder.exists():
            return False
        meta = self.folder.metadata()
        return meta.get("status") == "finished"

    def tasks(self) -> list[Task]:
        """The tasks not done yet."""
        if self.finished():
            return []
        if self.simulator == "pfsm":
            return [Task("pfsm", self.experiment, None, self.name, self.model)]
        done = set(self.folder.done_replications())
        return [Task("3d", self.experiment, i, self.name) for i in range(self.experiment.replications)
                if i not in done]

    def start(self, backend: str, jobs: int) -> None:
        self.folder.path.mkdir(parents=True, exist_ok=True)
        self._started = time.perf_counter()
        write_json(self.folder.metadata_path, {**self.metadata(backend, jobs), "status": "running"})

    def store(self, task: Task, result) -> None:
        if self.simulator == "3d":
            from experiments.runner.three_d import save_replication

            save_replication(self.folder, self.experiment, result)
            self.folder.assemble()
        else:
            from experiments.runner.macro import save_pfsm

            save_pfsm(self.folder, result)
            self._records = result

    def complete(self, backend: str, jobs: int, interrupted: bool) -> None:
        """Write the folder's run.json with the status, and make its figures when it is finished."""
        self.wall_time_s = time.perf_counter() - self._started if self._started else 0.0
        done = len(self.folder.done_replications()) if self.simulator == "3d" else int(self._records is not None)
        expected = self.experiment.replications if self.simulator == "3d" else 1
        status = "finished" if done == expected else ("interrupted" if interrupted else "failed")
        summary = summarise(self)
        write_json(self.folder.metadata_path, {**self.metadata(backend, jobs), "status": status,
                                               "wall_time_s": round(self.wall_time_s, 3),
                                               "failures": self.failures, **summary})
        if done and self.finish is not None:
            self.finish(self)

    def metadata(self, backend: str, jobs: int) -> dict:
        from experiments.runner.three_d import replication_seeds

        content = {**self.description(), "name": self.name}
        if self.simulator == "3d":
            content["controller_parameters"] = dataclasses.asdict(self.experiment.controller_parameters())
        content["random_seeds"] = {"experiment_seed": self.experiment.seed,
                                   "replication_spawn_keys": [list(s.spawn_key)
                                                              for s in replication_seeds(self.experiment)]}
        content["versions"] = versions()
        content["machine"] = platform.platform()
        content["backend"] = backend
        content["jobs"] = jobs
        return {**content, **self.extra}


def versions() -> dict:
    found = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            found[name] = None
    return found


def summarise(configuration: Configuration) -> dict:
    """The summary that goes into run.json, from the folder's records."""
    folder = configuration.folder
    if configuration.simulator == "3d":
        import json

        reps = []
        for i in folder.done_replications():
            reps.append(json.loads((folder.replication_dir(i) / "replication.json").read_text()))
        if not reps:
            return {"replications_done": 0}
        return {"replications_done": len(reps),
                "sim_time_s": configuration.experiment.duration * len(reps),
                "final_mean_cluster_size": [r["final"].get("mean_cluster_size") for r in reps],
                "final_largest_cluster": [r["final"].get("largest_cluster") for r in reps],
                "pickups": [r["final"].get("pickups") for r in reps],
                "drops": [r["final"].get("drops") for r in reps],
                "mujoco_warnings": [r["mujoco_warnings"] for r in reps],
                "replication_wall_time_s": [r["wall_time_s"] for r in reps],
                "discrimination_decisions": [r["discrimination_decisions"] for r in reps],
                "behaviour_share": [r["behaviour_share"] for r in reps]}
    records = configuration._records
    if records is None:
        return {"replications_done": 0}
    from experiments.runner.macro import duration_and_replications

    duration, replications = duration_and_replications(configuration.experiment)
    return {"replications_done": replications, "sim_time_s": duration * replications,
            "final_mean_cluster_size_mean": float(records.mean_cluster_size[:, -1].mean()),
            "final_largest_cluster_mean": float(records.largest_cluster[:, -1].mean())}


class RunBar:
    """One progress bar over one or several ``run`` calls: simulated seconds (of the 3D runs when there are
    any, else of the PFSM runs) and, in its description, the runs done of all."""

    def __init__(self, seconds: float, runs: int, counted: str = "3d", show: bool | None = None):
        self.counted = counted
        self.runs, self.done = runs, 0
        self.bar = tqdm(total=seconds, unit="sim s", smoothing=0.05, dynamic_ncols=True,
                        disable=not (sys.stderr.isatty() if show is None else show))
        self.bar.set_description(f"runs 0/{runs}")

    def advance(self, task: Task, seconds: float) -> None:
        if task.simulator == self.counted:
            self.bar.update(seconds)

    def run_done(self, task: Task, reported: float) -> None:
        self.done += 1
        self.bar.set_description(f"runs {self.done}/{self.runs}")
        self.advance(task, max(0.0, task.sim_seconds - reported))

    def close(self) -> None:
        self.bar.close()

    @classmethod
    def for_tasks(cls, tasks: list[Task], show: bool | None = None, more_runs: int = 0) -> "RunBar":
        counted = "3d" if any(t.simulator == "3d" for t in tasks) else "pfsm"
        return cls(sum(t.sim_seconds for t in tasks if t.simulator == counted), len(tasks) + more_runs, counted,
                   show)


@dataclass
class Outcome:
    """What ``run`` did."""

    ran: int = 0
    skipped: int = 0
    failed: list[str] = field(default_factory=list)
    interrupted: bool = False
    wall_time_s: float = 0.0


def pending_tasks(configurations: list[Configuration]) -> list[Task]:
    return [t for c in configurations for t in c.tasks()]


def run(configurations: list[Configuration], backend: str = "local", jobs: int | None = None,
        address: str | None = None, progress: bool | None = None, bar: RunBar | None = None) -> Outcome:
    """Run every configuration's pending tasks; see the module's docstring.

    Args:
      backend: "local" (processes, ``jobs`` at once, default one per core) or "ray" (``address`` of a
        cluster, or a local Ray started for the run).
      progress: show the progress bar (default: when stderr is a terminal); ``bar``: use this one.

    Raises:
      UserError: for a folder that holds another configuration, or an unknown backend.
    """
    from experiments.runner import backends
    from mjsim import warm_up

    if backend not in backends.BACKENDS:
        raise UserError(f"Unknown backend '{backend}'; choose one of {', '.join(backends.BACKENDS)}")
    if jobs is not None and jobs < 1:
        raise UserError(f"--jobs must be at least 1, not {jobs}")
    for configuration in configurations:
        configuration.check_folder()
    started = time.perf_counter()
    pending = {id(c): c.tasks() for c in configurations}
    tasks = sorted((t for ts in pending.values() for t in ts), key=lambda t: -t.cost)
    outcome = Outcome(skipped=sum(c.experiment.replications if c.simulator == "3d" else 1
                                  for c in configurations) - len(tasks))
    if not tasks:
        outcome.wall_time_s = time.perf_counter() - started
        return outcome
    owner = {}
    for c in configurations:
        for t in pending[id(c)]:
            owner[id(t)] = c
    active = [c for c in configurations if pending[id(c)]]
    workers = backends.workers(backend, jobs, len([t for t in tasks if t.simulator == "3d"]) or 1)
    for c in active:
        c.start(backend, workers)
    own_bar = bar is None
    if own_bar:
        bar = RunBar.for_tasks(tasks, progress)
    remaining = {id(c): len(pending[id(c)]) for c in active}

    def finished(task: Task, result, error: str | None, reported: float) -> None:
        configuration = owner[id(task)]
        bar.run_done(task, reported)
        if error is None:
            configuration.store(task, result)
            outcome.ran += 1
        else:
            message = f"{task.seed_text()} failed: {error}"
            configuration.failures.append(message)
            outcome.failed.append(message)
            tqdm.write(f"khepera: {message}", file=sys.stderr)
        remaining[id(configuration)] -= 1
        if remaining[id(configuration)] == 0:
            configuration.complete(backend, workers, interrupted=False)

    here = backend == "local" or address is None  # the tasks run on this machine, with its numba cache
    compiling = warm_up.start() if here and any(t.simulator == "3d" for t in tasks) else None
    try:
        backends.execute_all(backend, tasks, workers, address, bar.advance, finished)
    except KeyboardInterrupt:
        outcome.interrupted = True
    finally:
        warm_up.finish(compiling)
        if own_bar:
            bar.close()
        for c in active:
            if remaining[id(c)] > 0:
                c.complete(backend, workers, interrupted=True)
    outcome.wall_time_s = time.perf_counter() - started
    return outcome
