"""What the PFSM predicts beyond the plotted runs: its expected curves against the 3D simulation, and how the
single-seed option moves the long run. Cheap, so run with many replications."""

from __future__ import annotations

import dataclasses

import numpy as np

from experiments.reproduction.plan import model_experiment
from experiments.runner.macro import duration_and_replications, pfsm_model, simulate_pfsm

EXPECTED_REPLICATIONS = 1000  # replications of the PFSM for its expected curve
SWEEP_REPLICATIONS = 100


def largest_error(predicted, three_d, end: float) -> tuple[float, float] | None:
    """The largest relative error of ``predicted(t)`` against the 3D mean at every minute from 5 minutes to
    ``end``, and the minute it falls at (None before 5 minutes)."""
    minutes = np.arange(300.0, end + 1e-9, 60.0)
    if not len(minutes):
        return None
    errors = [abs(predicted(t) / three_d.at(t) - 1) for t in minutes]
    worst = int(np.argmax(errors))
    return float(errors[worst]), float(minutes[worst])


def expected_errors(plan, sizes, calibration, curves) -> list[dict]:
    """How far each PFSM lies from the 3D mean, for every setting the figures hold (``largest_error``, to the
    end of the 3D runs): "paper", "calibrated" and "interference" (the calibrated PFSM at the setting's
    interference), the expected curves (the means of ``EXPECTED_REPLICATIONS`` replications, so that the
    PFSM's own spread drops out), and "plotted", the calibrated PFSM's replications of the figures; and
    "pickups": per robot by the end, the 3D runs' mean and each PFSM's expected (by its label)."""
    from experiments.records import RunFolder, timeseries_arrays

    rows = []
    for name in plan.names("pfsm-calibrated"):
        three_d = curves.get(("3d", name))
        if three_d is None or three_d.times[-1] < 300.0:
            continue
        experiment = plan.experiments[name]
        end = float(three_d.times[-1])
        row = {"name": name, "calibrated_on": name == plan.calibrate_on}
        _, three_d_columns = timeseries_arrays(RunFolder(plan.folder("3d", name)))
        row["pickups"] = {"3d": float(three_d_columns["pickups"][:, -1].mean()) / experiment.robots}
        interfering = model_experiment("pfsm-interference", experiment)
        for label, model in (("paper", pfsm_model(experiment, sizes)),
                             ("calibrated", pfsm_model(experiment, sizes, calibration) if calibration else None),
                             ("interference", pfsm_model(interfering, sizes, calibration)
                              if calibration and calibration.interference else None)):
            if model is None:
                continue
            records = model.simulate(end, EXPECTED_REPLICATIONS, experiment.seed, 60.0)
            mean = np.nanmean(records.mean_cluster_size, axis=0)
            row[label] = largest_error(lambda t: mean[int(round(t / 60))], three_d, end)
            row["pickups"][label] = float(records.pickups[:, -1].mean()) / experiment.robots
        if "interference" in row:  # the 3D mean's own standard error where the interference PFSM is worst
            t = row["interference"][1]
            row["noise"] = three_d.at(t, three_d.sd) / np.sqrt(three_d.replications) / three_d.at(t)
        plotted = curves.get(("pfsm-calibrated", name))
        if plotted is not None:
            row["plotted"] = largest_error(plotted.at, three_d, min(end, float(plotted.times[-1])))
        rows.append(row)
    return rows


def interference_shares(plan, sizes, calibration) -> list[dict]:
    """For every 3D setting of the plan, the share of robot-time near another robot measured in its runs and
    the share the calibration's law gives (``pfsm.interference``): the check of that law."""
    from experiments.runner.macro import interference_records
    from pfsm.interference import share_near

    if calibration is None or calibration.interference is None:
        return []
    law = calibration.interference
    rows = []
    for name, folder, experiment in _finished_3d(plan):
        measured = share_near(interference_records(folder, experiment), law.distance)
        rows.append({"name": name, "robots": experiment.robots, "surface": experiment.arena ** 2,
                     "measured": measured, "law": law.share_at(experiment.robots, experiment.arena ** 2),
                     "calibrated_on": name == plan.calibrate_on})
    return rows


def time_budgets(plan, sizes) -> list[dict]:
    """For every finished 3D setting of the plan, where its robots' time went and how long an encounter took
    (``experiments.runner.macro.encounter_budget``): what the PFSM's constant rates leave out."""
    from experiments.runner.macro import encounter_budget

    rows = []
    for name, folder, experiment in _finished_3d(plan):
        geometry = sizes.geometry(experiment.pfsm_options(), experiment.arena, experiment.seeds)
        budget = encounter_budget(folder, experiment, geometry).get("time_budget")
        if budget:
            rows.append({"name": name, "robots": experiment.robots, "seeds": experiment.seeds,
                         "surface": experiment.arena ** 2, "calibrated_on": name == plan.calibrate_on, **budget})
    return rows


def _finished_3d(plan):
    """(name, folder, experiment) of every 3D setting of the plan whose run folder is finished."""
    from experiments.records import RunFolder

    for name in plan.names("3d"):
        folder = RunFolder(plan.folder("3d", name))
        if folder.exists() and folder.metadata().get("status") == "finished":
            yield name, folder, plan.experiments[name]


SWEEP = (0.0, 0.01, 0.02, 0.05, 0.11, 0.2)
SWEEP_TIMES = (1200, 2400, 7200, 86400, 604800)


def single_seed_sweep(plan, sizes) -> list[tuple[float, list[float]]]:
    """The 7-day PFSM of figure 13's single-seed file with other single-seed probabilities."""
    figure = plan.figures["fig13"]
    if not figure.pfsm_only:
        return []
    base = plan.experiments[figure.pfsm_only[0]]
    rows = []
    for value in SWEEP:
        experiment = dataclasses.replace(base, pfsm={**base.pfsm, "single_seed": value,
                                                     "replications": SWEEP_REPLICATIONS})
        records = simulate_pfsm(experiment, pfsm_model(experiment, sizes))
        mean = np.nanmean(records.mean_cluster_size, axis=0)
        duration, _ = duration_and_replications(experiment)
        rows.append((value, [float(mean[int(np.argmin(np.abs(records.times - min(t, duration))))])
                             for t in SWEEP_TIMES]))
    return rows
