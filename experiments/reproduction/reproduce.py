"""The paper's figures 9 to 13, 3D and PFSM side by side, and one report: what ``khepera reproduce`` does.

See ``experiments.reproduction.plan`` for what runs where. The 3D runs and the PFSM with the paper's tables
run first, on the runner; then the PFSM is calibrated on the reference setting's 3D runs and run for every
setting; then the figures, their CSV files and ``report.md`` are made from the run folders, always, so
that a reproduction interrupted or damaged at any moment is made whole by running it again. Running again
into the same folder keeps every finished run and does only what is missing.
"""

from __future__ import annotations

import dataclasses
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from experiments.errors import UserError
from experiments.records import RunFolder, write_json


@dataclass(frozen=True)
class Reproduction:
    """What ``reproduce`` made: the report, the paper's claims checked, the files written beside it, the
    runs that failed (the rest is made from the others) and the wall time."""

    report: Path
    claims: list
    files: list[str]
    failures: list[str]
    seconds: float


def reproduce(figures: list[str], out: Path, replications: int | None = None, duration: float | None = None,
              backend: str = "local", jobs: int | None = None, address: str | None = None,
              progress: bool | None = None, command: str = "khepera reproduce", ship_code: bool = False,
              undecided_replications: int | None = None) -> Reproduction:
    """Run what is missing, then write the figures and the report. With ``undecided_replications``, the 3D
    settings behind every claim undecided in 3D (``verdicts``) then run with that many replications, the
    ones there kept, and everything after them is made again.

    Raises:
      UserError: for an unknown figure, a bad number, or a folder of another reproduction.
      KeyboardInterrupt: after keeping what finished.
    """
    from experiments.reproduction import claims, figures as drawing, report, verdicts
    from experiments.reproduction.plan import load_plan, model_experiment
    from experiments.reproduction.predictions import (expected_errors, interference_shares, single_seed_sweep,
                                                        time_budgets)
    from experiments.runner.macro import ModelSizes, describe, pfsm_model
    from experiments.runs import checked, pfsm_configuration

    for value, name in ((replications, "--replications"), (duration, "--duration"),
                        (undecided_replications, "--undecided-replications")):
        if value is not None and value <= 0:
            raise UserError(f"{name} must be positive, not {value:g}")
    started = time.perf_counter()
    plan = load_plan(figures, out, replications=replications, duration=duration)
    for name in plan.names("3d"):
        checked(plan.experiments[name])
    out.mkdir(parents=True, exist_ok=True)
    sizes = ModelSizes.measure()

    def pfsm(model_name: str, name: str, calibration=None):
        experiment = model_experiment(model_name, plan.experiments[name])
        source = str(plan.folder("3d", plan.calibrate_on)) if calibration else "paper tables"
        return pfsm_configuration(experiment, plan.folder(model_name, name), sizes, calibration, name=name,
                                  source=source, figure=False)

    while True:
        curves, calibration, notes, failures = _run(plan, out, sizes, pfsm, backend, jobs, address, progress,
                                                    ship_code)
        checked_claims = claims.check_all(plan, curves)
        verdicts.support(plan, curves, checked_claims, redraw=_redraw(plan, sizes) if calibration else None)
        more = [n for n in verdicts.undecided_runs(plan, checked_claims)
                if undecided_replications and plan.experiments[n].replications < undecided_replications]
        if not more:
            break
        print(f"khepera: {len(more)} 3D setting(s) behind undecided claims run again with {undecided_replications} "
              f"replications: {', '.join(more)}", file=sys.stderr)
        for name in more:
            plan.experiments[name] = dataclasses.replace(plan.experiments[name], replications=undecided_replications)
    files = []
    for figure in plan.figures.values():
        files += drawing.draw(plan, figure, curves, out)
    reference = pfsm_model(plan.experiments[plan.calibrate_on], sizes)
    info = describe(reference)
    info["area_1"] = info["detection_area_m2"][0]
    sweep = single_seed_sweep(plan, sizes) if "fig13" in plan.figures else None
    expected = expected_errors(plan, sizes, calibration, curves)
    shares = interference_shares(plan, sizes, calibration)
    budgets = time_budgets(plan, sizes) if calibration else []
    path = out / "report.md"
    report.write(path, plan, curves, checked_claims, calibration.to_dict() if calibration else None, info, sweep,
                 expected, command, time.perf_counter() - started, files, failures, notes, shares, budgets)
    return Reproduction(path, checked_claims, files, failures, time.perf_counter() - started)


def _redraw(plan, sizes):
    """The calibrated PFSMs made again in each resample of the verdicts, from the calibration setting's runs."""
    from experiments.reproduction.verdicts import CalibratedRedraw
    from experiments.runner.macro import CalibrationRecords

    source = RunFolder(plan.folder("3d", plan.calibrate_on))
    return CalibratedRedraw(plan, sizes, CalibrationRecords.read(source, sizes, plan.experiments[plan.calibrate_on]))


def _run(plan, out: Path, sizes, pfsm, backend: str, jobs, address, progress, ship_code: bool):
    """The plan's runs that are missing, the calibration, and the curves: (curves, calibration, notes,
    failures)."""
    from experiments import runner
    from experiments.reproduction.curves import load_curve
    from experiments.reproduction.plan import MODELS
    from experiments.runner.macro import calibrate_from
    from experiments.runs import configuration_3d

    first = [configuration_3d(plan.experiments[n], plan.folder("3d", n), name=n) for n in plan.names("3d")]
    first += [pfsm(m, n) for m in ("pfsm", "pfsm-following") for n in plan.names(m)]
    calibrated_names = plan.names("pfsm-calibrated")  # those of pfsm-interference too
    for c in first:
        c.check_folder()
    bar = runner.RunBar.for_tasks(runner.pending_tasks(first), progress, more_runs=2 * len(calibrated_names))
    failures: list[str] = []
    try:
        outcome = runner.run(first, backend=backend, jobs=jobs, address=address, bar=bar, ship_code=ship_code)
        failures += outcome.failed
        if outcome.interrupted:
            raise KeyboardInterrupt
        calibration, notes = None, []
        source = RunFolder(plan.folder("3d", plan.calibrate_on))
        if source.exists() and source.metadata().get("status") == "finished":
            try:
                calibration = calibrate_from(source, sizes, plan.experiments[plan.calibrate_on])
            except UserError as error:  # runs too short to calibrate on: the rest still stands
                notes.append(f"No calibrated PFSM: {error}")
                print(f"khepera: {notes[-1]}", file=sys.stderr)
        else:
            notes.append(f"No calibrated PFSM: the 3D runs of {plan.calibrate_on} did not all finish.")
        if calibration is not None:
            write_json(out / "calibration.json", calibration.to_dict())
            second = [pfsm("pfsm-calibrated", n, calibration) for n in calibrated_names]
            if calibration.interference is not None:
                second += [pfsm("pfsm-interference", n, calibration) for n in calibrated_names]
            else:
                notes.append("No PFSM with interference: " + calibration.details.get("interference_note", ""))
            for configuration in second:  # the calibration moved (more 3D replications): its PFSMs run again
                try:
                    configuration.check_folder()
                except UserError:
                    shutil.rmtree(configuration.folder.path)
            outcome = runner.run(second, backend=backend, jobs=jobs, address=address, bar=bar, ship_code=ship_code)
            failures += outcome.failed
            if outcome.interrupted:
                raise KeyboardInterrupt
    finally:
        bar.close()

    curves = {}
    for model in MODELS:
        for name in plan.names(model):
            folder = RunFolder(plan.folder(model, name))
            if folder.exists() and folder.metadata().get("status") == "finished":
                curves[(model, name)] = load_curve(folder)
    return curves, calibration, notes, failures
