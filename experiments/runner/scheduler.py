"""``run``: configurations of any simulator become tasks, run on a backend, stored as they come in, and their
folders made whole.

A *configuration* is one experiment in one simulator, with its run folder (``experiments.records``). For
each one, ``run``

1. refuses a folder that holds another configuration's records (its ``run.json``, or where that is gone,
   its stored tasks), in one sentence;
2. adopts the tasks stored whole that match the experiment (``Simulator.stored``); a damaged one runs again;
3. runs the missing tasks, longest first, on the backend (``experiments.runner.backends``: local processes
   over all cores by default, or Ray), storing each as it comes in; a failing task is reported with its
   configuration and seed while the others go on;
4. once all its tasks are stored, rebuilds its folder-level files (``Simulator.assemble``) and writes
   ``run.json`` last, "finished", with the SHA-256 of every file. A configuration whose folder is whole
   already is skipped; one whose tasks are all stored but whose folder is not whole (interrupted while it
   was assembled, a file damaged or removed) is assembled again.

Every task's seed derives from the experiment's (``SeedSequence(seed)``, child per replication), so where
and in which order a task runs does not change its result. One progress bar counts the runs and the
simulated seconds.
"""

from __future__ import annotations

import platform
import time
from dataclasses import dataclass, field
from importlib import metadata as package_metadata

from experiments.errors import UserError
from experiments.experiment import Experiment, ExperimentError
from experiments.records import DamagedFile, RunFolder, as_json, damaged, digests, write_json
from experiments.runner.progress import RunBar
from experiments.runner.simulator import Simulator, Task
from mjsim.numerics import numerics

PACKAGES = ("khepera-mujoco", "mujoco", "numpy", "numba", "trimesh", "opencv-python-headless", "imageio", "matplotlib",
            "tqdm", "ray")


@dataclass
class Configuration:
    """One experiment in one simulator, and its run folder.

    Args:
      name: how messages and figures call it.
      simulator: the simulator (``ThreeD()``, ``PFSMRun(model)``).
      experiment: what to run.
      folder: where its records go.
      extra: more for its ``run.json`` (a calibration's source, say).
    """

    name: str
    simulator: Simulator
    experiment: Experiment
    folder: RunFolder
    extra: dict = field(default_factory=dict)

    def description(self) -> dict:
        """What must match for a folder's records to belong to this configuration."""
        return {"simulator": self.simulator.name, "experiment": self.experiment.to_dict(),
                **self.simulator.description(self.experiment)}

    def check_folder(self) -> None:
        """Refuse a folder that holds another configuration's records.

        Raises:
          UserError: naming what differs.
        """
        if not self.folder.exists():
            return
        path = self.folder.metadata_path
        try:
            existing = self.folder.metadata()
        except DamagedFile:
            return  # a run.json cut short: the stored tasks say what the folder holds
        except UserError as error:
            raise UserError(f"{error}; choose another output folder")
        mine = as_json({**self.description(), "experiment": self.experiment.identity()})
        theirs = {key: existing.get(key) for key in mine}
        if isinstance(theirs.get("experiment"), dict):
            try:
                theirs["experiment"] = as_json(Experiment.from_dict(theirs["experiment"], str(path)).identity())
            except ExperimentError as error:
                raise UserError(f"{str(error).rstrip('.')}; choose another output folder")
        if theirs != mine:
            differ = [k for k in mine if theirs.get(k) != mine[k]]
            detail = ""
            if "experiment" in differ:
                keys = [k for k in mine["experiment"]
                        if (theirs.get("experiment") or {}).get(k) != mine["experiment"][k]]
                detail = f" ({', '.join(keys)} differ)"
            raise UserError(f"{self.folder.path} holds the records of another {differ[0]}{detail}; "
                            f"choose another output folder or remove it")

    def whole(self, stored: list) -> bool:
        """Whether every task is stored, the folder finished, and every file it makes there and as its
        ``run.json`` lists it."""
        if len(stored) != len(self.simulator.keys(self.experiment)) or not self.folder.exists():
            return False
        try:
            meta = self.folder.metadata()
        except UserError:
            return False
        files = meta.get("files")
        return (meta.get("status") == "finished" and isinstance(files, dict)
                and set(self.simulator.files(self.experiment)) <= set(files) and not damaged(self.folder.path, files))

    def metadata(self, backend: str, jobs: int) -> dict:
        content = {**self.description(), "name": self.name, **self.simulator.metadata(self.experiment)}
        content["random_seeds"] = {"experiment_seed": self.experiment.seed,
                                   "replication_spawn_keys": [list(s.spawn_key)
                                                              for s in self.experiment.replication_seeds()]}
        content["versions"] = versions()
        content["machine"] = platform.platform()
        content["numerics"] = numerics()
        content["backend"] = backend
        content["jobs"] = jobs
        return {**content, **self.extra}


def versions() -> dict:
    """The versions a run rests on: Python, this package and its robot model, and the packages it uses."""
    from mjsim.assets import model_version

    found = {"python": platform.python_version(), "khepera_model": model_version()}
    for name in PACKAGES:
        try:
            found[name] = package_metadata.version(name)
        except package_metadata.PackageNotFoundError:
            found[name] = None
    return found


@dataclass
class Outcome:
    """What ``run`` did."""

    ran: int = 0
    skipped: int = 0
    failed: list[str] = field(default_factory=list)
    interrupted: bool = False
    wall_time_s: float = 0.0
    repaired: int = 0  # configurations whose folder was made whole without running anything


@dataclass
class _Plan:
    """One configuration in one ``run`` call: its tasks to run, and how it goes."""

    configuration: Configuration
    pending: list[Task]
    stored: int
    whole: bool
    failures: list[str] = field(default_factory=list)
    started: float = 0.0
    remaining: int = 0  # tasks still out; -1 while the folder is assembled


def pending_tasks(configurations: list[Configuration]) -> list[Task]:
    """The tasks of ``configurations`` not stored yet (their folders checked first)."""
    return [t for c in configurations for t in _plan(c, notes=[]).pending]


def _plan(configuration: Configuration, notes: list[str]) -> _Plan:
    configuration.check_folder()
    simulator, experiment = configuration.simulator, configuration.experiment
    stored = simulator.stored(configuration.folder, experiment) if configuration.folder.path.is_dir() else None
    keys = stored.keys if stored else []
    if stored:
        notes += stored.damaged
    if configuration.whole(keys):
        return _Plan(configuration, [], len(keys), whole=True)
    texts = experiment.texts()
    pending = [Task(simulator, experiment, key, configuration.name, texts)
               for key in simulator.keys(experiment) if key not in keys]
    return _Plan(configuration, pending, len(keys), whole=False, remaining=len(pending))


def run(configurations: list[Configuration], backend: str = "local", jobs: int | None = None,
        address: str | None = None, progress: bool | None = None, bar: RunBar | None = None,
        ship_code: bool = False) -> Outcome:
    """Run every configuration's missing tasks and make its folder whole; see the module's docstring.

    Args:
      backend: "local" (processes, ``jobs`` at once, default one per core) or "ray" (``address`` of a
        cluster, or a local Ray started for the run; ``ship_code``: send this checkout to its workers,
        ``backends.checkout``).
      progress: show the progress bar (default: when stderr is a terminal); ``bar``: use this one.

    Raises:
      UserError: for a folder that holds another configuration, or an unknown backend.
    """
    from experiments.runner import backends
    from mjsim import warm_up

    if backend not in backends.BACKENDS:
        raise UserError(f"Unknown backend '{backend}'; choose one of {', '.join(backends.BACKENDS)}")
    if jobs is not None and (isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1):
        raise UserError(f"--jobs must be at least 1, not {jobs}")
    if ship_code and backend != "ray":
        raise UserError("--ship-code sends the code to a Ray cluster's workers; give it with --backend ray")
    started = time.perf_counter()
    notes: list[str] = []
    plans = [_plan(c, notes) for c in configurations]
    tasks = sorted((t for p in plans for t in p.pending), key=lambda t: -t.cost)
    outcome = Outcome(skipped=sum(p.stored for p in plans))
    own_bar = bar is None
    if own_bar:
        bar = RunBar.for_tasks(tasks, progress)
    for note in notes:
        bar.write(f"khepera: {note}.")
    workers = backends.workers(backend, jobs, len([t for t in tasks if t.simulator.per_core]) or 1)
    owner = {id(t): p for p in plans for t in p.pending}

    def finished(task: Task, result, error: str | None, reported: float) -> None:
        plan = owner[id(task)]
        bar.run_done(task, reported)
        if error is None:
            plan.configuration.simulator.store(plan.configuration.folder, task, result)
            outcome.ran += 1
        else:
            message = f"{task.seed_text()} failed: {error}"
            plan.failures.append(message)
            outcome.failed.append(message)
            bar.write(f"khepera: {message}")
        plan.remaining -= 1
        if plan.remaining == 0:
            _complete(plan, backend, workers, outcome, bar)

    try:
        for plan in plans:
            if not plan.pending and not plan.whole:
                _start(plan, backend, workers)
                _complete(plan, backend, workers, outcome, bar)  # nothing to run, but not whole: repair
                outcome.repaired += 1
        here = backend == "local" or address is None  # the tasks run on this machine, with its numba cache
        simulators = {t.simulator.name: t.simulator for t in tasks}.values()
        # before the plans' clocks start: a run's wall time is its own, not the loading of compiled code
        compiling = [s.warm_up() for s in simulators] if here else []
        try:
            for plan in plans:
                if plan.pending:
                    _start(plan, backend, workers)
            if tasks:
                backends.execute_all(backend, tasks, workers, address, bar.advance, finished, ship_code)
        except BaseException:
            for process in compiling:
                warm_up.stop(process)
            raise
        for process in compiling:
            warm_up.finish(process)
    except KeyboardInterrupt:
        outcome.interrupted = True
    finally:
        if own_bar:
            bar.close()
        for plan in plans:
            if plan.started and plan.remaining != 0:
                _write_status(plan, backend, workers, "interrupted")
    outcome.wall_time_s = time.perf_counter() - started
    return outcome


def _start(plan: _Plan, backend: str, workers: int) -> None:
    configuration = plan.configuration
    configuration.folder.path.mkdir(parents=True, exist_ok=True)
    configuration.folder.remove_partials()
    plan.started = time.perf_counter()
    _write_status(plan, backend, workers, "running")


def _complete(plan: _Plan, backend: str, workers: int, outcome: Outcome, bar: RunBar) -> None:
    """All of the plan's tasks are back: the folder-level files from what is stored, then run.json."""
    configuration = plan.configuration
    simulator, folder, experiment = configuration.simulator, configuration.folder, configuration.experiment
    plan.remaining = -1  # being assembled: an interruption now leaves it "interrupted"
    if plan.failures:  # every other task is stored (or was whole already)
        _write_status(plan, backend, workers, "failed")
        plan.remaining = 0
        return
    assembled = simulator.assemble(folder, experiment)
    for warning in assembled.warnings:
        bar.write(f"khepera: {warning.rstrip('.')}.")
    folder.remove_partials()
    _write_status(plan, backend, workers, "finished", assembled.summary, simulator.files(experiment),
                  assembled.warnings)
    plan.remaining = 0


def _write_status(plan: _Plan, backend: str, workers: int, status: str, summary: dict | None = None,
                  files: list[str] | None = None, warnings: list[str] | None = None) -> None:
    configuration = plan.configuration
    wall = time.perf_counter() - plan.started if plan.started else 0.0
    content = {**configuration.metadata(backend, workers), "status": status, "wall_time_s": round(wall, 3),
               "failures": plan.failures}
    if status == "running":
        content.pop("wall_time_s")
    content.update(summary if summary is not None else configuration.simulator.summarise(
        configuration.folder, configuration.experiment))
    if warnings:
        content["warnings"] = warnings
    if files is not None:
        content["files"] = digests(configuration.folder.path, files)
    write_json(configuration.folder.metadata_path, content)
