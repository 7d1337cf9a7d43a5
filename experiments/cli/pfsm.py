"""``khepera pfsm``: the paper's probabilistic model, with the paper's tables or calibrated on a 3D run."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from experiments.errors import RunsFailed, UserError
from experiments.experiment import Experiment
from experiments.records import RunFolder, write_json


def add_parser(commands) -> None:
    from experiments.cli import add_experiment_options

    pfsm = commands.add_parser(
        "pfsm", help="the paper's probabilistic finite state machine (PFSM)",
        description="Run the paper's PFSM (section 2.2) for an experiment: with the paper's Tables 1 and 2, "
                    "or with tables and encounter rates measured in a 3D run folder (--calibrate-from). "
                    "It writes the files khepera run writes: timeseries.csv, run.json, mean_cluster_size.png.")
    add_experiment_options(pfsm, "out/pfsm")
    pfsm.add_argument("--calibrate-from", type=Path, dest="calibrate_from", metavar="DIR",
                      help="a khepera run folder: estimate the tables and rates from its encounters, write "
                           "calibration.json, and run with them (the experiment defaults to that run's)")
    pfsm.add_argument("--calibration", type=Path, metavar="FILE",
                      help="run with the tables and rates of a calibration.json written before")
    pfsm.add_argument("--min-count", type=int, default=10, dest="min_count",
                      help="with --calibrate-from: sizes with fewer encounters take the fitted P(n) (default 10)")
    pfsm.add_argument("--single-seed", type=float, dest="single_seed", metavar="P",
                      help="probability that a robot carrying a seed and finding no cluster drops it alone "
                           "(paper's tables only; default 0)")
    pfsm.add_argument("--time-step", choices=["initial", "following"], dest="time_step",
                      help="an iteration's duration from the clusters at the start (default) or following them")
    pfsm.set_defaults(handler=handle)


def handle(args) -> None:
    from experiments.cli import experiment_from_args
    from experiments.runner.macro import ModelSizes, pfsm_model, read_calibration

    if args.calibrate_from and args.calibration:
        raise UserError("Give --calibrate-from or --calibration, not both")
    source = RunFolder(args.calibrate_from) if args.calibrate_from else None
    base = Experiment(**source.metadata()["experiment"]) if source is not None else None
    experiment = _pfsm_overrides(experiment_from_args(args, base=base), args)
    sizes = ModelSizes.measure()
    calibration = None
    args.out.mkdir(parents=True, exist_ok=True)
    if source is not None:
        calibration = calibrate_from(source, sizes, experiment, args.min_count)
        write_json(args.out / "calibration.json", calibration.to_dict())
        print_calibration(calibration, args.out / "calibration.json")
    elif args.calibration:
        calibration = read_calibration(args.calibration)
    try:
        model = pfsm_model(experiment, sizes, calibration)
    except ValueError as error:
        raise UserError(str(error))
    outcome = run_model(experiment, model, args.out, backend=args.backend, jobs=args.jobs, address=args.address,
                        extra={"calibration": str(args.calibrate_from or args.calibration or "paper tables")})
    if outcome.failed:
        raise RunsFailed(f"the PFSM run failed: {outcome.failed[0]}")
    print_summary(RunFolder(args.out).metadata(), args.out, already=bool(outcome.skipped and not outcome.ran))


def _pfsm_overrides(experiment: Experiment, args) -> Experiment:
    """The command line's say over the ``[pfsm]`` table: --duration and --replications win over it too."""
    from experiments.experiment import ExperimentError

    options = dict(experiment.pfsm)
    for key, value in (("duration", args.duration), ("replications", args.replications),
                       ("record_every", args.record_every),
                       ("single_seed", args.single_seed), ("time_step", args.time_step)):
        if value is not None:
            options[key] = value
    if args.calibrate_from or args.calibration:
        options.pop("calibration", None)
    try:
        return dataclasses.replace(experiment, pfsm=options).validated()
    except ExperimentError as error:
        raise UserError(str(error))


def calibrate_from(source: RunFolder, sizes, experiment: Experiment, min_count: int = 10):
    """The calibration estimated from a 3D run folder's encounters and occupancy."""
    from pfsm import calibrate

    meta = source.metadata()
    if meta["simulator"] != "3d":
        raise UserError(f"{source.path} is a PFSM run; calibrate from a 3D run folder (khepera run)")
    encounters, occupancy = source.table("encounters.csv"), source.table("occupancy.csv")
    run_experiment = Experiment(**meta["experiment"])
    geometry = sizes.geometry(experiment.pfsm_options())
    try:
        calibration = calibrate(zip(encounters["carrying"], encounters["cluster_size"], encounters["outcome"],
                                    encounters["clusters_present"]),
                                zip(occupancy["carrying"], occupancy["n_clusters"], occupancy["seeds_on_floor"],
                                    occupancy["robot_seconds"]),
                                geometry, run_experiment.arena ** 2, min_count=min_count)
    except ValueError as error:
        raise UserError(f"Cannot calibrate from {source.path}: {error}")
    calibration.details["source"] = {"folder": str(source.path), "experiment": meta["experiment"],
                                     "replications": meta.get("replications_done")}
    return calibration


def run_model(experiment: Experiment, model, out: Path, backend: str = "local", jobs: int | None = None,
              address: str | None = None, extra: dict | None = None, name: str = "", progress: bool | None = None):
    from experiments import plotting, runner

    config = runner.Configuration(name=name or out.name, simulator="pfsm", experiment=experiment,
                                  folder=RunFolder(out), model=model, extra=extra or {},
                                  finish=lambda c: plotting.run_figure(c.folder))
    return runner.run([config], backend=backend, jobs=jobs, address=address, progress=progress)


def print_calibration(calibration, path: Path) -> None:
    from pfsm import PAPER_CONSTRUCTION, PAPER_DESTRUCTION

    print(f"Calibration from {calibration.details['source']['folder']} "
          f"({calibration.details['source']['replications']} replications):")
    print(f"  {'size':>4s} | {'found':>5s} {'built':>5s} {'share':>5s} {'used':>5s} {'paper':>5s} | "
          f"{'found':>5s} {'took':>5s} {'share':>5s} {'used':>5s} {'paper':>5s}")
    sizes = sorted({int(n) for name in ("construction", "destruction") for n in calibration.counts[name]})
    for n in sizes:
        cells = []
        for name, paper in (("construction", PAPER_CONSTRUCTION), ("destruction", PAPER_DESTRUCTION)):
            row = calibration.counts[name].get(str(n))
            given = f"{paper[n]:5.2f}" if n < len(paper) else f"{'-':>5s}"
            if row is None:
                cells.append(f"{0:5d} {0:5d} {'-':>5s} {float(getattr(calibration, name).fit(n)):5.2f} {given}")
            else:
                mark = "" if row["source"] == "measured" else "*"
                cells.append(f"{row['found']:5d} {row['changed']:5d} {row['share']:5.2f} "
                             f"{row['used']:4.2f}{mark or ' '} {given}")
        print(f"  {n:4d} | {cells[0]} | {cells[1]}")
    print("  (* fitted P(n) = 1 / (a + b (n - 1)): fewer encounters than --min-count)")
    k = calibration.encounter_rate
    print(f"  encounter rate per robot-second per unit of relative detection area: {k[0]:.4f} without a seed, "
          f"{k[1]:.4f} with one; lone drops {calibration.lone_drop_rate:.5f} per carrying robot-second")
    print(f"  wrote {path}")


def print_summary(meta: dict, out: Path, already: bool = False) -> None:
    from experiments.records import timeseries_arrays

    if already:
        print(f"This PFSM run is already in {out}; nothing to run.")
    e, model = meta["experiment"], meta["model"]
    times, columns = timeseries_arrays(RunFolder(out))
    final = columns["mean_cluster_size"][:, -1]
    print(f"PFSM ({meta.get('calibration', 'paper tables')}): {e['robots']} robots, {e['seeds']} seeds, "
          f"{e['arena']:g} m arena, {times[-1]:g} s x {len(final)} replication(s), "
          f"iteration {model['iteration_time_s']:.3f} s ({model['time_step']})")
    print(f"  mean cluster size at the end: {np.nanmean(final):.2f}"
          + (f" (sd {np.nanstd(final, ddof=1):.2f})" if len(final) > 1 else ""))
    print(f"  largest cluster: {int(columns['largest_cluster'][:, -1].max())}; "
          f"pick-ups {int(columns['pickups'][:, -1].sum())}, drops {int(columns['drops'][:, -1].sum())}")
    if meta.get("wall_time_s"):
        print(f"  {meta['sim_time_s']:g} simulated s in {meta['wall_time_s']:.2f} s of wall time")
    print(f"  wrote {out}/timeseries.csv, run.json, mean_cluster_size.png")
