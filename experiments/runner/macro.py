"""The PFSM as the runner sees it (``PFSMRun``), the model an experiment asks for, and its calibration from a
3D run folder.

The detection areas' sizes are not typed here: the robot's and the seed's radii are read from
``models/khepera.xml`` and ``models/seed.xml`` once compiled, and the detection range is measured with the
3D model's IR sensors (``mjsim.ir_bench.seed_notice_distance``, at the clustering controller's notice
threshold) unless the experiment's ``[pfsm]`` table gives one.

A PFSM run is one task for all its replications. It is stored as the folder's ``timeseries.csv`` and
``pfsm.json`` last (the experiment, the model, a summary and the time series' SHA-256); ``assemble`` adds
the figure.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from controllers.clustering import ClusteringParameters
from experiments.errors import UserError
from experiments.experiment import Experiment, PFSMOptions
from experiments.records import (TIMESERIES_COLUMNS, RunFolder, as_json, damaged, digests, read_json, write_columns,
                                 write_json)
from experiments.runner.simulator import Assembled, Stored, Task
from pfsm import PFSM, Calibration, Geometry, Records, calibrate, interference, iteration_path, paper_tables
from pfsm.calibration import encounters_by_size, handling_episodes

MARKER = "pfsm.json"


def _size_sources() -> list:
    """The files the measured sizes rest on, found without importing them (and MuJoCo with them)."""
    from mjsim import assets

    here = Path(assets.__file__).parent
    return [assets.ROBOT_XML, assets.SEED_XML] + [here / f"{name}.py" for name in ("ir", "ir_bench", "raycast", "world")]


@dataclass(frozen=True)
class ModelSizes:
    """What the 3D model says about the sizes the detection areas are made of, m."""

    robot_radius: float
    seed_radius: float
    detection_range: float
    robot_reach: float  # centre to centre: a robot's front sensors notice another robot this close

    @classmethod
    def measure(cls, notice_threshold: int | None = None) -> "ModelSizes":
        """Read the radii from the MJCF and measure the seed's notice distance: about a second the first
        time, then read from the user's cache (``mjsim.cache``), keyed by the files the measurement rests on
        (the robot and seed models, the IR code) and the threshold."""
        from mjsim import cache

        threshold = ClusteringParameters().notice_threshold if notice_threshold is None else notice_threshold
        return cls(**cache.remembered("model_sizes", _size_sources, {"notice_threshold": threshold},
                                      lambda: cls._measured(threshold)))

    @staticmethod
    def _measured(threshold: int) -> dict:
        import mujoco

        from mjsim import assets
        from mjsim.ir_bench import robot_notice_reach, seed_notice_distance

        robot = mujoco.MjModel.from_xml_path(str(assets.ROBOT_XML))
        seed = mujoco.MjModel.from_xml_path(str(assets.SEED_XML))
        return {"robot_radius": float(robot.geom("body").size[0]), "seed_radius": float(seed.geom("seed").size[0]),
                "detection_range": seed_notice_distance(threshold), "robot_reach": robot_notice_reach(threshold)}

    def geometry(self, options: PFSMOptions, arena: float, seeds: int) -> Geometry:
        """The detection areas' sizes in an ``arena`` (m) of ``seeds``, the options' where they give them."""
        # area law "sweep": the path of an iteration, its time at the start (PFSM.iteration_time) at any speed
        sweep = iteration_path(arena ** 2, seeds) if options.area_law == "sweep" else 0.0
        return Geometry(seed_radius=self.seed_radius,
                        robot_radius=self.robot_radius if options.robot_radius is None else options.robot_radius,
                        detection_range=self.detection_range if options.detection_range is None
                        else options.detection_range,
                        seed_spacing=options.seed_spacing, area_law=options.area_law, sweep=sweep)


def read_calibration(path: str | Path) -> Calibration:
    """A ``calibration.json``, checked.

    Raises:
      UserError: for a missing, damaged or foreign file.
    """
    path = Path(path)
    if not path.is_file():
        raise UserError(f"There is no calibration file {path}")
    try:
        return Calibration.from_dict(read_json(path))
    except ValueError as error:
        raise UserError(f"{path} is {error}")


def pfsm_model(experiment: Experiment, sizes: ModelSizes, calibration: Calibration | None = None) -> PFSM:
    """The PFSM of ``experiment``: the paper's tables, or a calibration (given, or named in ``[pfsm]``), its
    constants taken at the experiment's interference with ``pfsm.interference`` (``pfsm.interference``)."""
    options = experiment.pfsm_options()
    if calibration is None and options.calibration is not None:
        calibration = read_calibration(options.calibration)
    if calibration is None:
        if options.interference:
            raise UserError("pfsm.interference needs a calibration measured in 3D runs of 2 robots or more")
        construction, destruction = paper_tables()
        rates = {"single_seed": options.single_seed}
    else:
        construction, destruction = calibration.construction, calibration.destruction
        rates = {"encounter_rate": calibration.encounter_rate, "lone_drop_rate": calibration.lone_drop_rate}
        if options.single_seed:
            raise UserError("A calibrated PFSM takes its lone drops from the calibration; leave pfsm.single_seed out")
        if options.interference:
            if calibration.interference is None:
                raise UserError("This calibration holds no interference ("
                                + calibration.details.get("interference_note", "calibrated before it was measured")
                                + "); calibrate again from 3D runs of 2 robots or more")
            construction, destruction, encounter, lone = calibration.interference.adjust(
                construction, destruction, experiment.robots, experiment.arena ** 2)
            rates = {"encounter_rate": encounter, "lone_drop_rate": lone}
    geometry = sizes.geometry(options, experiment.arena, experiment.seeds)
    return PFSM(robots=experiment.robots, seeds=experiment.seeds, arena=experiment.arena,
                construction=construction, destruction=destruction, geometry=geometry,
                speed=options.speed, time_step=options.time_step, **rates)


def duration_and_replications(experiment: Experiment) -> tuple[float, int]:
    options = experiment.pfsm_options()
    return (options.duration or experiment.duration, options.replications or experiment.replications)


def describe(model: PFSM) -> dict:
    """What ``run.json`` says of the model: enough to tell two models apart, and to read the run."""
    n = model.seeds + 1
    return {"construction": [round(float(v), 6) for v in model.construction.values(n)],
            "destruction": [round(float(v), 6) for v in model.destruction.values(n)],
            "construction_fit": [model.construction.fit.a, model.construction.fit.b],
            "destruction_fit": [model.destruction.fit.a, model.destruction.fit.b],
            "geometry": model.geometry.to_dict(),
            "detection_area_m2": [round(float(a), 8) for a in model.geometry.detection_area(np.arange(1, n + 1))],
            "single_seed": model.single_seed, "encounter_rate": model.encounter_rate,
            "lone_drop_rate": model.lone_drop_rate, "speed": model.speed, "time_step": model.time_step,
            "iteration_time_s": model.iteration_time()}


def simulate_pfsm(experiment: Experiment, model: PFSM, threads: int | None = None) -> Records:
    """The PFSM's records of ``experiment`` (its own duration, replications and recording where it has them)."""
    duration, replications = duration_and_replications(experiment)
    every = experiment.pfsm_options().record_every or experiment.record_every
    return model.simulate(duration, replications, experiment.seed, every, threads=threads)


@dataclass(frozen=True)
class PFSMRun:
    """The PFSM of ``model`` (``Simulator``); ``figure``: ``mean_cluster_size.png``."""

    model: PFSM
    figure: bool = True
    name: str = "pfsm"
    per_core: bool = False

    def description(self, experiment: Experiment) -> dict:
        return {"model": describe(self.model)}

    def metadata(self, experiment: Experiment) -> dict:
        return {}

    def files(self, experiment: Experiment) -> list[str]:
        return ["timeseries.csv"] + ["mean_cluster_size.png"] * self.figure

    def keys(self, experiment: Experiment) -> list:
        return [None]

    def sim_seconds(self, experiment: Experiment) -> float:
        duration, replications = duration_and_replications(experiment)
        return duration * replications

    def cost(self, experiment: Experiment) -> float:
        return 0.0

    def warm_up(self):
        """Load the kernel from numba's cache (or compile it, a few seconds the first time) here and now."""
        self.model.simulate(1.0, 1, 0, 1.0)
        return None

    def run(self, task: Task, progress: Callable[[float], None] | None, threaded, threads) -> Records:
        records = simulate_pfsm(task.experiment, self.model, threads)
        if progress is not None:
            progress(self.sim_seconds(task.experiment))
        return records

    def stored(self, folder: RunFolder, experiment: Experiment) -> Stored:
        path = folder.path / MARKER
        if not path.exists():
            return Stored([])
        try:
            marker = read_json(path)
        except UserError:
            return Stored([], [f"{path} is damaged; the PFSM runs again"])
        mine = as_json({"experiment": experiment.to_dict(), **self.description(experiment)})
        if {k: marker.get(k) for k in mine} != mine:
            return Stored([], [f"{path} is of another PFSM run; it runs again"])
        if "pickups" not in marker.get("summary", {}):
            return Stored([], [f"{path} was written by an older version; the PFSM runs again"])
        broken = damaged(folder.path, marker.get("files", {}))
        if broken:
            return Stored([], [f"{folder.path / broken[0]} is damaged; the PFSM runs again"])
        return Stored([None])

    def store(self, folder: RunFolder, task: Task, result: Records) -> None:
        from experiments import plotting

        (folder.path / MARKER).unlink(missing_ok=True)
        save_pfsm(folder, result)
        if self.figure:  # drawn from the records in hand; ``assemble`` draws it from the file where it is missing
            series = {name: getattr(result, name) for name in TIMESERIES_COLUMNS[2:]}
            plotting.run_figure(folder, task.experiment, (result.times, series), "pfsm")
        duration, replications = duration_and_replications(task.experiment)
        final = result.mean_cluster_size[:, -1]
        summary = {"replications_done": replications, "sim_time_s": duration * replications,
                   "duration_s": float(result.times[-1]),
                   "final_mean_cluster_size_mean": _mean(final),
                   "final_mean_cluster_size_sd": float(np.nanstd(final, ddof=1)) if np.isfinite(final).sum() > 1
                   else None,
                   "final_largest_cluster_mean": _mean(result.largest_cluster[:, -1]),
                   "final_largest_cluster_max": int(result.largest_cluster[:, -1].max()),
                   "pickups": int(result.pickups[:, -1].sum()), "drops": int(result.drops[:, -1].sum())}
        write_json(folder.path / MARKER, {"experiment": task.experiment.to_dict(), **self.description(task.experiment),
                                          "summary": summary, "files": digests(folder.path, ["timeseries.csv"])})

    def assemble(self, folder: RunFolder, experiment: Experiment) -> Assembled:
        from experiments import plotting

        if self.figure and not (folder.path / "mean_cluster_size.png").exists():
            plotting.run_figure(folder, experiment)
        return Assembled(self.summarise(folder, experiment))

    def summarise(self, folder: RunFolder, experiment: Experiment) -> dict:
        try:
            return read_json(folder.path / MARKER)["summary"]
        except (UserError, KeyError):
            return {"replications_done": 0}


def _mean(values: np.ndarray) -> float | None:
    finite = values[np.isfinite(values)]
    return float(finite.mean()) if len(finite) else None


def save_pfsm(folder: RunFolder, records: Records) -> None:
    """The time series, with the columns of ``khepera run``."""
    reps, n = records.mean_cluster_size.shape
    table = np.empty((reps * n, len(TIMESERIES_COLUMNS)))
    table[:, 0] = np.repeat(np.arange(reps), n)
    table[:, 1] = np.tile(records.times, reps)
    for i, column in enumerate(TIMESERIES_COLUMNS[2:], start=2):
        table[:, i] = getattr(records, column).reshape(-1)
    write_columns(folder.path / "timeseries.csv", {
        column: table[:, i] if column in ("mean_cluster_size", "time_s") else table[:, i].astype(np.int64)
        for i, column in enumerate(TIMESERIES_COLUMNS)})


def calibrate_from(source: RunFolder, sizes: ModelSizes, experiment: Experiment, min_count: int = 10) -> Calibration:
    """The PFSM's calibration estimated from a finished 3D run folder's encounters and occupancy, with what its
    poses tell beside them (``encounter_budget``) and the interference where they allow it.

    Raises:
      UserError: for a folder that is not a finished 3D run of a controller reporting its decisions, or
        whose records cannot be read or calibrated on.
    """
    records = CalibrationRecords.read(source, sizes, experiment, min_count)
    try:
        calibration = records.calibrate()
    except ValueError as error:
        raise UserError(f"Cannot calibrate from {source.path}: {error}")
    meta = source.metadata()
    calibration.details["source"] = {"folder": str(source.path), "experiment": meta["experiment"],
                                     "replications": meta.get("replications_done")}
    try:  # optional, as the interference
        calibration.details.update(encounter_budget(source, records.experiment, records.geometry))
    except UserError as error:
        calibration.details["encounter_budget_note"] = str(error).rstrip(".")
    return calibration


@dataclass(frozen=True)
class CalibrationRecords:
    """What a finished 3D run folder holds that a calibration is estimated from, read once: to calibrate on
    all its replications, or on any draw of them (``calibrate``). ``poses``: each replication's records for
    the interference (``interference_records``), or None with the reason in ``note``."""

    experiment: Experiment  # the run's own
    geometry: Geometry
    reach: float  # m, centre to centre: where a robot is near another
    min_count: int
    encounters: dict
    occupancy: dict
    poses: dict | None
    note: str = ""

    @classmethod
    def read(cls, source: RunFolder, sizes: ModelSizes, experiment: Experiment, min_count: int = 10
             ) -> "CalibrationRecords":
        """Raises UserError for a folder that is not a finished 3D run of a controller reporting its decisions,
        or whose records cannot be read."""
        if isinstance(min_count, bool) or not isinstance(min_count, int) or min_count < 1:
            raise UserError(f"--min-count must be a whole number of at least 1, not {min_count!r}")
        meta = source.metadata()
        if meta["simulator"] != "3d":
            raise UserError(f"{source.path} is a PFSM run; calibrate from a 3D run folder (khepera run)")
        if meta.get("status") != "finished":
            raise UserError(f"{source.path} is not a finished run (its run.json says {meta.get('status')!r}); "
                            f"run it again to finish it, then calibrate from it")
        if meta.get("encounters_from", "decisions") != "decisions":
            raise UserError(f"The controller of {source.path} reports no decisions, so its encounters hold no "
                            f"cluster found and left; the PFSM cannot be calibrated from it")
        run_experiment = Experiment.from_dict(meta["experiment"], f"{source.path}/run.json")
        records = cls(experiment=run_experiment,
                      geometry=sizes.geometry(experiment.pfsm_options(), run_experiment.arena, run_experiment.seeds),
                      reach=sizes.robot_reach, min_count=min_count, encounters=source.table("encounters.csv"),
                      occupancy=source.table("occupancy.csv"), poses=None)
        try:  # optional: a folder without readable poses still calibrates the rest
            poses = dict(zip(source.done_replications(), interference_records(source, run_experiment)))
        except UserError as error:
            return dataclasses.replace(records, note=str(error).rstrip("."))
        if sorted(poses) != records.replications:
            return dataclasses.replace(records, note=f"{source.path} holds poses for replications {sorted(poses)}, "
                                                     f"not {records.replications}")
        return dataclasses.replace(records, poses=poses)

    @property
    def replications(self) -> list[int]:
        """The replications recorded, in order."""
        return sorted({int(r) for r in self.occupancy["replication"]})

    def calibrate(self, replications: list[int] | None = None) -> Calibration:
        """The calibration on ``replications`` (default: all; a replication given twice counts twice), with
        the interference where the poses allow it (otherwise the reason is its details' ``interference_note``).

        Raises:
          ValueError: where they hold too few encounters to estimate a table.
        """
        def rows(table):
            if replications is None:
                return np.arange(len(table["replication"]))
            return np.concatenate([np.flatnonzero(table["replication"] == r) for r in replications])

        e, o = rows(self.encounters), rows(self.occupancy)
        surface = self.experiment.arena ** 2
        calibration = calibrate(zip(self.encounters["carrying"][e], self.encounters["cluster_size"][e],
                                    self.encounters["outcome"][e], self.encounters["clusters_present"][e]),
                                zip(self.occupancy["carrying"][o], self.occupancy["n_clusters"][o],
                                    self.occupancy["seeds_on_floor"][o], self.occupancy["robot_seconds"][o]),
                                self.geometry, surface, min_count=self.min_count)
        if self.poses is None:
            calibration.details["interference_note"] = self.note
            return calibration
        drawn = [self.poses[r] for r in (self.replications if replications is None else replications)]
        try:  # runs of one robot, or in which no robot came near another, still calibrate the rest
            found = interference.measure(drawn, calibration.construction, calibration.destruction, self.geometry,
                                         surface, self.reach)
        except ValueError as error:
            calibration.details["interference_note"] = str(error).rstrip(".")
            return calibration
        return dataclasses.replace(calibration, interference=found)


def encounter_budget(source: RunFolder, experiment: Experiment, geometry: Geometry) -> dict:
    """What the poses of a 3D run folder tell of its encounters beyond the calibration's counts:
    ``encounters_by_size`` (``pfsm.calibration.encounters_by_size``: how often a cluster of each size is found,
    against the detection-area law) and, for a controller with a searching behaviour, ``time_budget``: the
    shares of robot-time spent searching, with clusters (the runs of records out of searching that hold an
    encounter, ``pfsm.calibration.handling_episodes``) and otherwise (walls, robots, deadlocks), and the
    seconds an encounter takes, without and with a seed.

    Raises:
      UserError: for a folder without readable poses.
    """
    from controllers.api import SEARCHING
    from mjsim.clusters import measure, recorded_seed_centres

    world, recorded = _recorded_poses(source, experiment)
    model = world.model
    columns = [model.jnt_qposadr[model.body_jntadr[b]] for b in world.seed_body_ids]
    encounters = source.table("encounters.csv")
    sizes = experiment.seeds + 2
    found, cluster_seconds = np.zeros((2, sizes)), np.zeros((2, sizes))
    records, searched, handled = 0, 0, 0
    lengths: list[list[float]] = [[], []]
    timed = True
    for r, poses in recorded:
        step = float(poses.times[1] - poses.times[0]) if len(poses.times) > 1 else 1.0
        rows = np.flatnonzero((encounters["replication"] == r) & (encounters["cluster_size"] >= 1))
        for i in rows:
            found[int(encounters["carrying"][i]), int(encounters["cluster_size"][i])] += 1
        centres = recorded_seed_centres(poses.qpos, columns, model.geom_pos[world.seed_geom_ids])
        for t in range(len(poses.times)):
            labels = measure(centres[t], experiment.cluster_distance).labels
            by_size = np.bincount(np.bincount(labels[labels >= 0]), minlength=sizes)[:sizes]
            carrying = int(np.count_nonzero(poses.carrying[t]))
            cluster_seconds[0] += step * (experiment.robots - carrying) * by_size
            cluster_seconds[1] += step * carrying * by_size
        timed = timed and SEARCHING in poses.names
        if timed:
            searching = poses.behaviour == poses.names.index(SEARCHING)
            with_clusters = np.zeros(searching.shape, bool)
            for carrying in (0, 1):
                mine = rows[encounters["carrying"][rows] == carrying]
                spans, mask = handling_episodes(searching, poses.times,
                                                zip(encounters["time_s"][mine], encounters["robot"][mine]))
                lengths[carrying] += spans
                with_clusters |= mask
            handled += int(np.count_nonzero(with_clusters))
            records += searching.size
            searched += int(np.count_nonzero(searching))
    out = {"encounters_by_size": encounters_by_size(found, cluster_seconds, geometry)}
    if timed and records:
        out["time_budget"] = {"searching": searched / records, "with_clusters": handled / records,
                              "otherwise": (records - searched - handled) / records,
                              "seconds_per_encounter": [float(np.mean(v)) if v else None for v in lengths],
                              "encounters": [len(v) for v in lengths]}
    return out


def _recorded_poses(source: RunFolder, experiment: Experiment):
    """The world of a 3D run folder (its first replication's: every replication's has the same model) and
    each finished replication's poses as read, (replication, ``PoseRecord``), in turn."""
    from experiments.records import read_poses
    from experiments.runner.replication import replication_world

    world, _, _ = replication_world(experiment, 0)
    nq = world.model.nq
    return world, ((r, read_poses(source.replication_dir(r) / "poses.npz", experiment.robots, nq))
                   for r in source.done_replications())


def interference_records(source: RunFolder, experiment: Experiment) -> list[interference.Replication]:
    """Each finished replication of a 3D run folder as ``pfsm.interference`` reads it: the robots'
    positions and whether each carries a seed, every second from its poses, with the clusters and the
    seeds on the floor of its time series and its encounters."""
    from experiments.records import last_at

    world, recorded = _recorded_poses(source, experiment)
    model = world.model
    columns = [model.jnt_qposadr[model.body_jntadr[b]] for b in world.robot_body_ids]
    series, encounters = source.table("timeseries.csv"), source.table("encounters.csv")
    out = []
    for r, poses in recorded:
        positions = np.stack([poses.qpos[:, [c, c + 1]] for c in columns], axis=1)
        mine = series["replication"] == r
        times = series["time_s"][mine]
        rows = [last_at(times, t) for t in poses.times]
        clusters = series["n_clusters"][mine][rows]
        on_floor = experiment.seeds - series["carried"][mine][rows]
        here = np.flatnonzero(encounters["replication"] == r)
        events = [(float(encounters["time_s"][i]), int(encounters["robot"][i]), bool(encounters["carrying"][i]),
                   int(encounters["cluster_size"][i]), str(encounters["outcome"][i])) for i in here]
        out.append(interference.Replication(poses.times, positions, poses.carrying, clusters, on_floor, events))
    return out
