"""``khepera reproduce``: the paper's figures 9 to 13, 3D and PFSM side by side, and one report.

See ``experiments.reproduction.plan`` for what runs where. The 3D runs and the PFSM with the paper's tables
run first, on the runner; then the PFSM is calibrated on the reference setting's 3D runs and run for every
setting; then the figures, their CSV files and ``report.md`` are made from the run folders. Running again
into the same folder keeps every finished run and does only what is missing.
"""

from __future__ import annotations

import dataclasses
import shlex
import sys
import time
from pathlib import Path

from experiments.errors import RunsFailed, UserError
from experiments.records import RunFolder, write_json
from experiments.reproduction.plan import FIGURES


def add_parser(commands) -> None:
    from experiments.cli import add_runner_options

    reproduce = commands.add_parser(
        "reproduce", help="the paper's figures 9 to 13 in 3D and in the PFSM, with a report",
        description="Re-make the paper's figures 9 to 13: every experiment file they name (experiments/paper/) "
                    "in 3D, in the PFSM with the paper's tables, and in the PFSM calibrated on the 3D runs of "
                    "the reference setting; then one PNG and one CSV per figure and report.md. Runs already in "
                    "the output folder are kept.")
    reproduce.add_argument("figures", nargs="+", metavar="{" + ",".join(FIGURES) + ",all}",
                           help="the figures to make")
    reproduce.add_argument("--replications", type=int, help="replications of every file, 3D and PFSM (quick look)")
    reproduce.add_argument("--duration", type=float, help="simulated seconds of every file, 3D and PFSM (quick look)")
    add_runner_options(reproduce)
    reproduce.add_argument("--out", type=Path, default=Path("out/reproduce"),
                           help="output folder (default out/reproduce)")
    reproduce.set_defaults(handler=handle)


def handle(args) -> None:
    reproduce(args.figures, args.out, replications=args.replications, duration=args.duration,
              backend=args.backend, jobs=args.jobs, address=args.address,
              command="khepera " + " ".join(shlex.quote(a) for a in sys.argv[1:]))


def reproduce(figures: list[str], out: Path, replications: int | None = None, duration: float | None = None,
              backend: str = "local", jobs: int | None = None, address: str | None = None,
              progress: bool | None = None, command: str = "khepera reproduce") -> Path:
    """Run what is missing, then write the figures and the report; returns the report's path.

    Raises:
      RunsFailed: when runs failed (the figures and report are made from the others).
      KeyboardInterrupt: after keeping what finished.
    """
    from experiments import runner
    from experiments.cli.pfsm import calibrate_from
    from experiments.cli.run import check_layout, configuration
    from experiments.reproduction import claims, figures as drawing, report
    from experiments.reproduction.curves import load_curve
    from experiments.reproduction.predictions import expected_errors, single_seed_sweep
    from experiments.reproduction.plan import load_plan
    from experiments.runner.macro import ModelSizes, describe, pfsm_model

    for value, name in ((replications, "--replications"), (duration, "--duration")):
        if value is not None and value <= 0:
            raise UserError(f"{name} must be positive, not {value:g}")
    started = time.perf_counter()
    plan = load_plan(figures, out, replications=replications, duration=duration)
    for name in plan.names("3d"):
        check_layout(plan.experiments[name])
    out.mkdir(parents=True, exist_ok=True)
    sizes = ModelSizes.measure()

    def pfsm_configuration(model_name: str, name: str, calibration=None):
        experiment = plan.experiments[name]
        if model_name == "pfsm-following":
            experiment = dataclasses.replace(experiment, pfsm={**experiment.pfsm, "time_step": "following"})
        model = pfsm_model(experiment, sizes, calibration)
        source = str(plan.folder("3d", plan.calibrate_on)) if calibration else "paper tables"
        return runner.Configuration(name=name, simulator="pfsm", experiment=experiment,
                                    folder=RunFolder(plan.folder(model_name, name)), model=model,
                                    extra={"calibration": source}, finish=None)

    first = [configuration(plan.experiments[n], plan.folder("3d", n), name=n) for n in plan.names("3d")]
    first += [pfsm_configuration(m, n) for m in ("pfsm", "pfsm-following") for n in plan.names(m)]
    calibrated_names = plan.names("pfsm-calibrated")
    for c in first:
        c.check_folder()
    bar = runner.RunBar.for_tasks(runner.pending_tasks(first), progress, more_runs=len(calibrated_names))
    failures: list[str] = []
    try:
        outcome = runner.run(first, backend=backend, jobs=jobs, address=address, bar=bar)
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
            second = [pfsm_configuration("pfsm-calibrated", n, calibration) for n in calibrated_names]
            outcome = runner.run(second, backend=backend, jobs=jobs, address=address, bar=bar)
            failures += outcome.failed
            if outcome.interrupted:
                raise KeyboardInterrupt
    finally:
        bar.close()

    curves = {}
    for model in ("3d", "pfsm", "pfsm-following", "pfsm-calibrated"):
        for name in plan.names(model):
            folder = RunFolder(plan.folder(model, name))
            if folder.exists() and folder.metadata().get("status") == "finished":
                curves[(model, name)] = load_curve(folder)
    files = []
    for figure in plan.figures.values():
        files += drawing.draw(plan, figure, curves, out)
    reference = pfsm_model(plan.experiments[plan.calibrate_on], sizes)
    info = describe(reference)
    info["area_1"] = info["detection_area_m2"][0]
    sweep = single_seed_sweep(plan, sizes) if "fig13" in plan.figures else None
    expected = expected_errors(plan, sizes, calibration, curves)
    checked = claims.check_all(plan, curves)
    path = out / "report.md"
    report.write(path, plan, curves, checked, calibration.to_dict() if calibration else None, info, sweep,
                 expected, command, time.perf_counter() - started, files, failures, notes)
    print(f"Reproduced {', '.join(plan.figures)} in {(time.perf_counter() - started) / 60:.1f} minutes: "
          f"wrote {out}/report.md, " + ", ".join(files))
    for claim in checked:
        verdicts = "; ".join(f"{m} {('holds' if h else 'does not hold') if h is not None else 'not checked'}"
                             for m, (h, _) in claim.results.items())
        print(f"  {claim.figure}: {claim.paper[:70]}... {verdicts}")
    if failures:
        raise RunsFailed(f"{len(failures)} run(s) failed (listed above and in {out}/report.md); the figures and "
                         f"report are made from the others")
    return path
