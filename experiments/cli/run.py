"""``khepera run``: the clustering experiment (or one's own) in 3D, its records, its figure and its pictures."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from experiments.errors import UserError


def add_parser(commands) -> None:
    from experiments.cli import add_controller_options, add_experiment_options

    run = commands.add_parser("run", help="the clustering experiment in 3D (default: the paper's reference setting)",
                              description="Run the seed-clustering experiment in 3D. Without options: 3 robots, "
                                          "20 seeds, an 80 x 80 cm arena, 1200 simulated seconds, one "
                                          "replication, the paper's controller. Options override the experiment "
                                          "file. Running again into the same folder goes on where it stopped.")
    add_experiment_options(run, "out/run")
    add_controller_options(run)
    run.add_argument("--cluster-distance", type=float, dest="cluster_distance",
                     help="seeds whose centres are this close (m) belong to one cluster (default 0.03)")
    run.add_argument("--video", action="store_true", help="also render video.mp4 of the first replication")
    run.set_defaults(handler=handle)


def handle(args) -> None:
    from experiments.cli import experiment_from_args
    from experiments.runs import run_3d

    experiment = experiment_from_args(args, cluster_distance=args.cluster_distance)
    try:
        done = run_3d(experiment, args.out, jobs=args.jobs, video=args.video, backend=args.backend,
                      address=args.address, ship_code=args.ship_code)
    except KeyboardInterrupt:
        _print_if_any(args.out)
        raise
    meta = done.metadata
    outcome = done.outcome
    if outcome.repaired:
        print(f"All {experiment.replications} replication(s) of this experiment were stored in {args.out}; "
              f"its other files are made again from them.")
    elif outcome.skipped and not outcome.ran and not outcome.failed:
        print(f"All {experiment.replications} replication(s) of this experiment are already in {args.out}; "
              f"nothing to run.")
    print_summary(meta, args.out, timed=outcome.ran > 0)
    if args.video and not (args.out / "video.mp4").exists():
        problem = next((w for w in meta.get("warnings", []) if w.startswith("no pictures")), "it was not made")
        raise UserError(f"The records are whole in {args.out}, but video.mp4 is not: {problem}")


def _print_if_any(out: Path) -> None:
    from experiments.records import RunFolder

    try:
        meta = RunFolder(out).metadata()
    except UserError:
        return
    print_summary(meta, out)


def print_summary(meta: dict, out: Path, timed: bool = True) -> None:
    """What the folder's ``run.json`` says; ``timed``: with the wall time, of replications run just now."""
    e = meta["experiment"]
    done = meta.get("replications_done", 0)
    if meta.get("status") == "interrupted":
        print(f"Interrupted after {done} of {e['replications']} replications.")
    if not done:
        return
    final = np.array([np.nan if v is None else v for v in meta["final_mean_cluster_size"]], float)
    controller = meta.get("controller", {}).get("class", "")
    print(f"{e['robots']} robots, {e['seeds']} seeds, {e['arena']:g} m arena, {e['duration']:g} s x "
          f"{done} replication(s)" + (f", controller {controller}" if controller else ""))
    if np.isnan(final).all():
        print("  mean cluster size at the end: none, no seed on the floor")
    else:
        print(f"  mean cluster size at the end: {np.nanmean(final):.2f}"
              + (f" (sd {np.nanstd(final, ddof=1):.2f}, each: {', '.join(f'{v:.2f}' for v in final)})"
                 if done > 1 else ""))
    print(f"  largest cluster: {max(meta['final_largest_cluster'])}; pick-ups {sum(meta['pickups'])}, "
          f"drops {sum(meta['drops'])}")
    warnings = [w for w in meta["mujoco_warnings"] if w]
    print(f"  MuJoCo warnings: {warnings if warnings else 'none'}")
    wall = meta.get("wall_time_s") or 0.0
    if timed and wall > 0 and meta.get("status") == "finished":
        ran = sum(meta["replication_wall_time_s"])
        print(f"  {meta['sim_time_s']:g} simulated s in {wall:.1f} s of wall time "
              f"({meta['sim_time_s'] / wall:.1f}x real time); the replications took {ran:.1f} s in all")
    written = [name for name in ("timeseries.csv", "encounters.csv", "occupancy.csv", "run.json",
                                 "mean_cluster_size.png", "start.png", "end.png", "start_photo.png", "end_photo.png",
                                 "video.mp4")
               if (out / name).exists()]
    print(f"  wrote {out}/{', '.join(written)} and replications/")
