"""``khepera pfsm``: the paper's probabilistic model, with the paper's tables or calibrated on a 3D run."""

from __future__ import annotations

import dataclasses
from pathlib import Path


from experiments.errors import UserError
from experiments.experiment import Experiment
from experiments.records import RunFolder, write_json


def add_parser(commands) -> None:
    from experiments.cli import add_experiment_options, positive_int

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
    pfsm.add_argument("--interference", action="store_true", default=None,
                      help="with a calibration: take its rates and tables at this setting's interference between "
                           "robots (measured in the calibration's 3D runs, carried here by robots and surface)")
    pfsm.add_argument("--min-count", type=positive_int, default=10, dest="min_count",
                      help="with --calibrate-from: sizes with fewer encounters take the fitted P(n) (default 10)")
    pfsm.add_argument("--single-seed", type=float, dest="single_seed", metavar="P",
                      help="probability that a robot carrying a seed and finding no cluster drops it alone "
                           "(paper's tables only; default 0)")
    pfsm.add_argument("--time-step", choices=["initial", "following"], dest="time_step",
                      help="an iteration's duration from the clusters at the start (default) or following them")
    pfsm.set_defaults(handler=handle, quick_exit=True)  # no code of the user's runs: see cli.console


def handle(args) -> None:
    from experiments import plotting
    from experiments.cli import experiment_from_args
    from experiments.runner.macro import ModelSizes, calibrate_from, read_calibration
    from experiments.runs import checked, pfsm_configuration, run_pfsm

    plotting.pyplot()  # loaded with the other libraries: the run's wall time is the run's, not an import's

    if args.calibrate_from and args.calibration:
        raise UserError("Give --calibrate-from or --calibration, not both")
    if args.interference and not (args.calibrate_from or args.calibration):
        raise UserError("--interference goes with a calibration: give --calibrate-from DIR or --calibration FILE")
    source = RunFolder(args.calibrate_from) if args.calibrate_from else None
    if source is not None and args.out.resolve() == source.path.resolve():
        raise UserError(f"--out must be another folder than the 3D run {source.path} it calibrates from")
    base = None
    if source is not None:
        base = Experiment.from_dict(source.metadata()["experiment"], f"{source.path}/run.json")
    experiment = checked(_pfsm_overrides(experiment_from_args(args, base=base), args))
    sizes = ModelSizes.measure()
    calibration, where = None, "paper tables"
    if source is not None:
        calibration, where = calibrate_from(source, sizes, experiment, args.min_count), str(source.path)
    elif args.calibration:
        calibration, where = read_calibration(args.calibration), str(args.calibration)
    pfsm_configuration(experiment, args.out, sizes, calibration, source=where).check_folder()  # before writing
    if source is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        write_json(args.out / "calibration.json", calibration.to_dict())
        print_calibration(calibration, args.out / "calibration.json")
    done = run_pfsm(experiment, args.out, calibration, where, sizes, backend=args.backend, jobs=args.jobs,
                    address=args.address, ship_code=args.ship_code)
    print_summary(done.metadata, args.out, already=bool(done.outcome.skipped and not done.outcome.ran))


def _pfsm_overrides(experiment: Experiment, args) -> Experiment:
    """The command line's say over the ``[pfsm]`` table: --duration and --replications win over it too."""
    from experiments.runs import with_pfsm_options

    experiment = with_pfsm_options(experiment, duration=args.duration, replications=args.replications,
                                   record_every=args.record_every, single_seed=args.single_seed,
                                   time_step=args.time_step, interference=args.interference)
    if args.calibrate_from or args.calibration:
        table = {k: v for k, v in experiment.pfsm.items() if k != "calibration"}
        experiment = dataclasses.replace(experiment, pfsm=table)
    return experiment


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
    found = calibration.interference
    if found is None:
        print(f"  interference: not measured ({calibration.details.get('interference_note', '')})")
    else:
        print(f"  interference: {found.share:.1%} of robot-time within {found.distance * 1000:.0f} mm of another "
              f"robot (kappa {found.kappa * 1e4:.0f} cm^2); near another, encounter rates "
              f"{found.rate_near[0]:.4f} and {found.rate_near[1]:.4f} against {found.rate_alone[0]:.4f} and "
              f"{found.rate_alone[1]:.4f} alone, changes x{found.destruction_factor[1]:.2f} and "
              f"x{found.construction_factor[1]:.2f} of the tables' (--interference uses them)")
    print(f"  wrote {path}")


def print_summary(meta: dict, out: Path, already: bool = False) -> None:
    """What ``run.json`` says of the run (its summary, written from the records when they were made)."""
    if already:
        print(f"This PFSM run is already in {out}; nothing to run.")
    e, model, summary = meta["experiment"], meta["model"], meta
    sd = summary.get("final_mean_cluster_size_sd")
    print(f"PFSM ({meta.get('calibration', 'paper tables')}): {e['robots']} robots, {e['seeds']} seeds, "
          f"{e['arena']:g} m arena, {summary['duration_s']:g} s x {summary['replications_done']} replication(s), "
          f"iteration {model['iteration_time_s']:.3f} s ({model['time_step']})")
    print(f"  mean cluster size at the end: {summary['final_mean_cluster_size_mean']:.2f}"
          + (f" (sd {sd:.2f})" if sd is not None else ""))
    print(f"  largest cluster: {summary['final_largest_cluster_max']}; "
          f"pick-ups {summary['pickups']}, drops {summary['drops']}")
    if meta.get("wall_time_s"):
        print(f"  {meta['sim_time_s']:g} simulated s in {meta['wall_time_s']:.2f} s of wall time")
    print(f"  wrote {out}/timeseries.csv, run.json, mean_cluster_size.png")
