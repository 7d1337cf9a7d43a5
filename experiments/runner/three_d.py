"""The 3D simulation as the runner sees it: one task per replication, stored in ``replications/<index>/``.

A replication (``experiments.runner.replication``) is stored with its time series, encounters, occupancy
and poses, and ``replication.json`` last: the experiment, a summary, and the SHA-256 of each of its files.
A stored replication is adopted only when its experiment is the folder's and its files are whole; one of
another experiment is refused, a damaged one runs again. The folder's tables are the stored replications'
put together in order after each one is stored, so that what finished can be read while the others run;
its figure and pictures (``experiments.pictures``) are made once all are in.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from experiments import loading
from experiments.errors import UserError
from experiments.experiment import Experiment, ExperimentError
from experiments.records import (DONE_MARKER, ENCOUNTER_COLUMNS, OCCUPANCY_COLUMNS, TABLES, RunFolder, damaged,
                                 digests, join_tables, read_json, write_csv, write_json, write_poses)
from experiments.runner.replication import Replication, run_replication
from experiments.runner.simulator import Assembled, Stored, Task

REPLICATION_FILES = ("timeseries.csv", "encounters.csv", "occupancy.csv", "poses.npz")
PICTURES = ("start.png", "end.png", "start_photo.png", "end_photo.png")


@dataclass(frozen=True)
class ThreeD:
    """The 3D simulation (``Simulator``). ``figure``: ``mean_cluster_size.png``; ``pictures``: the arena
    at the start and the end; ``video``: ``video.mp4`` of the first replication."""

    figure: bool = True
    pictures: bool = True
    video: bool = False
    name: str = "3d"
    per_core: bool = True

    def description(self, experiment: Experiment) -> dict:
        return {}

    def metadata(self, experiment: Experiment) -> dict:
        import numpy as np

        cls = loading.controller_class(experiment.controller_class, experiment.texts())
        example = loading.build_controller(cls, experiment.controller_arguments, np.random.default_rng(0),
                                           experiment.controller_class)
        content = {"controller": {"class": experiment.controller_class,
                                  "arguments": experiment.controller_arguments}}
        parameters = getattr(example, "parameters", None)
        if parameters is not None:
            content["controller_parameters"] = dict(parameters)
        return content

    def files(self, experiment: Experiment) -> list[str]:
        return (list(TABLES) + ["mean_cluster_size.png"] * self.figure + list(PICTURES) * (self.pictures or self.video)
                + ["video.mp4"] * self.video)

    def keys(self, experiment: Experiment) -> list[int]:
        return list(range(experiment.replications))

    def sim_seconds(self, experiment: Experiment) -> float:
        return experiment.duration

    def cost(self, experiment: Experiment) -> float:
        return experiment.duration * (2.0 + experiment.robots + experiment.seeds / 20)

    def warm_up(self):
        from mjsim import warm_up

        return warm_up.start()

    def run(self, task: Task, progress: Callable[[float], None] | None, threaded, threads) -> Replication:
        return run_replication(task.experiment, task.key, progress=progress, threaded=threaded, texts=task.texts)

    def stored(self, folder: RunFolder, experiment: Experiment) -> Stored:
        """The replications stored whole; a damaged one's marker is removed, so that it runs again."""
        keys, notes = [], []
        for index in folder.done_replications():
            if index >= experiment.replications:
                continue
            path = folder.replication_dir(index)
            try:
                marker = read_json(path / DONE_MARKER)
            except UserError:
                notes.append(f"{path / DONE_MARKER} is damaged; replication {index} runs again")
                (path / DONE_MARKER).unlink()  # not done: nothing reads it as done any more
                continue
            _check_experiment(marker.get("experiment"), experiment, path)
            broken = damaged(path, marker.get("files", {}))
            if broken:
                notes.append(f"{path / broken[0]} is damaged; replication {index} runs again")
                (path / DONE_MARKER).unlink()
                continue
            keys.append(index)
        return Stored(keys, notes)

    def store(self, folder: RunFolder, task: Task, result: Replication) -> None:
        path = folder.replication_dir(result.index)
        path.mkdir(parents=True, exist_ok=True)
        (path / DONE_MARKER).unlink(missing_ok=True)  # a stale marker must not vouch for the new files
        write_csv(path / "timeseries.csv", result.columns, result.rows)
        write_csv(path / "encounters.csv", ENCOUNTER_COLUMNS, result.encounters)
        write_csv(path / "occupancy.csv", OCCUPANCY_COLUMNS, result.occupancy)
        write_poses(path / "poses.npz", result.pose_record())
        write_json(path / DONE_MARKER, {"experiment": task.experiment.to_dict(), **result.summary(),
                                        "files": digests(path, REPLICATION_FILES)})
        join_replications(folder, task.experiment)

    def assemble(self, folder: RunFolder, experiment: Experiment) -> Assembled:
        from experiments import pictures, plotting

        join_replications(folder, experiment)
        warnings = []
        if self.figure:
            plotting.run_figure(folder, experiment)
        if self.pictures or self.video:
            _, problem = pictures.start_and_end(folder, video=self.video)
            if problem:
                warnings.append(problem)
        return Assembled(summarise(folder, experiment), warnings)

    def summarise(self, folder: RunFolder, experiment: Experiment) -> dict:
        return summarise(folder, experiment)


def _check_experiment(content, experiment: Experiment, path) -> None:
    """Refuse a stored replication of another experiment than ``experiment``, in one sentence."""
    try:
        theirs = Experiment.from_dict(content, f"{path}/{DONE_MARKER}").to_dict()
    except ExperimentError as error:
        raise UserError(f"{str(error).rstrip('.')}; choose another output folder or remove it")
    mine = experiment.identity()
    differ = [k for k in mine if theirs.get(k) != mine[k]]
    if differ:
        raise UserError(f"{path} holds a replication of another experiment ({', '.join(differ)} differ); "
                        f"choose another output folder or remove it")


def join_replications(folder: RunFolder, experiment: Experiment) -> None:
    """The folder's tables: the stored replications' put together, in order."""
    done = [i for i in folder.done_replications() if i < experiment.replications]
    for name in TABLES:
        join_tables([folder.replication_dir(i) / name for i in done], folder.path / name)


def summarise(folder: RunFolder, experiment: Experiment) -> dict:
    """The summary that goes into run.json, from the stored replications' markers."""
    reps = [read_json(folder.replication_dir(i) / DONE_MARKER) for i in folder.done_replications()
            if i < experiment.replications]
    if not reps:
        return {"replications_done": 0}
    return {"replications_done": len(reps),
            "sim_time_s": experiment.duration * len(reps),
            "final_mean_cluster_size": [r["final"].get("mean_cluster_size") for r in reps],
            "final_largest_cluster": [r["final"].get("largest_cluster") for r in reps],
            "pickups": [r["final"].get("pickups") for r in reps],
            "drops": [r["final"].get("drops") for r in reps],
            "mujoco_warnings": [r["mujoco_warnings"] for r in reps],
            "replication_wall_time_s": [r["wall_time_s"] for r in reps],
            "encounters_from": reps[0].get("encounters_from", "decisions"),
            "discrimination_decisions": [r["discrimination_decisions"] for r in reps],
            "behaviour_share": [r["behaviour_share"] for r in reps]}
