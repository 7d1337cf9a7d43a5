"""A configuration in the PFSM: the model an experiment asks for, its sizes read from the 3D model.

The detection areas' sizes are not typed here: the robot's and the seed's radii are read from
``models/khepera.xml`` and ``models/seed.xml`` once compiled, and the detection range is measured with the
3D model's IR sensors (``mjsim.calibration.seed_notice_distance``, at the clustering controller's notice
threshold) unless the experiment's ``[pfsm]`` table gives one.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from controllers.clustering import ClusteringParameters
from experiments.errors import UserError
from experiments.experiment import Experiment, PFSMOptions
from experiments.records import TIMESERIES_COLUMNS, RunFolder, write_csv
from pfsm import PFSM, Calibration, Geometry, Records, paper_tables


@dataclass(frozen=True)
class ModelSizes:
    """What the 3D model says about the sizes the detection areas are made of, m."""

    robot_radius: float
    seed_radius: float
    detection_range: float

    @classmethod
    def measure(cls, notice_threshold: int | None = None) -> "ModelSizes":
        """Read the radii from the MJCF and measure the seed's notice distance (about a second)."""
        import mujoco

        from mjsim import assets
        from mjsim.calibration import seed_notice_distance

        robot = mujoco.MjModel.from_xml_path(str(assets.ROBOT_XML))
        seed = mujoco.MjModel.from_xml_path(str(assets.SEED_XML))
        threshold = ClusteringParameters().notice_threshold if notice_threshold is None else notice_threshold
        return cls(robot_radius=float(robot.geom("body").size[0]), seed_radius=float(seed.geom("seed").size[0]),
                   detection_range=seed_notice_distance(threshold))

    def geometry(self, options: PFSMOptions) -> Geometry:
        return Geometry(seed_radius=self.seed_radius, robot_radius=self.robot_radius,
                        detection_range=self.detection_range if options.detection_range is None
                        else options.detection_range,
                        seed_spacing=options.seed_spacing)


def read_calibration(path: str | Path) -> Calibration:
    try:
        return Calibration.from_dict(json.loads(Path(path).read_text()))
    except FileNotFoundError:
        raise UserError(f"There is no calibration file {path}")
    except json.JSONDecodeError:
        raise UserError(f"{path} is not valid JSON")
    except ValueError as error:
        raise UserError(f"{path} is {error}")


def pfsm_model(experiment: Experiment, sizes: ModelSizes, calibration: Calibration | None = None) -> PFSM:
    """The PFSM of ``experiment``: the paper's tables, or a calibration (given, or named in ``[pfsm]``)."""
    options = experiment.pfsm_options()
    if calibration is None and options.calibration is not None:
        calibration = read_calibration(options.calibration)
    if calibration is None:
        construction, destruction = paper_tables()
        rates = {"single_seed": options.single_seed}
    else:
        construction, destruction = calibration.construction, calibration.destruction
        rates = {"encounter_rate": calibration.encounter_rate, "lone_drop_rate": calibration.lone_drop_rate}
        if options.single_seed:
            raise UserError("A calibrated PFSM takes its lone drops from the calibration; leave pfsm.single_seed out")
    return PFSM(robots=experiment.robots, seeds=experiment.seeds, arena=experiment.arena,
                construction=construction, destruction=destruction, geometry=sizes.geometry(options),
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


def run_pfsm(experiment: Experiment, model: PFSM, threads: int | None = None) -> Records:
    duration, replications = duration_and_replications(experiment)
    every = experiment.pfsm_options().record_every or experiment.record_every
    return model.simulate(duration, replications, experiment.seed, every, threads=threads)


def save_pfsm(folder: RunFolder, records: Records) -> None:
    """The time series, with the columns of ``khepera run``."""
    reps, n = records.mean_cluster_size.shape
    table = np.empty((reps * n, len(TIMESERIES_COLUMNS)))
    table[:, 0] = np.repeat(np.arange(reps), n)
    table[:, 1] = np.tile(records.times, reps)
    for i, column in enumerate(TIMESERIES_COLUMNS[2:], start=2):
        table[:, i] = getattr(records, column).reshape(-1)
    integer = [c != "mean_cluster_size" and c != "time_s" for c in TIMESERIES_COLUMNS]
    rows = ([int(v) if whole else float(v) for v, whole in zip(row, integer)] for row in table)
    write_csv(folder.path / "timeseries.csv", TIMESERIES_COLUMNS, rows)
