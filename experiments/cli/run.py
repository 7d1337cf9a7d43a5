"""``khepera run``: the clustering experiment in 3D, its records, its figure and its pictures."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from experiments.errors import RunsFailed, UserError
from experiments.experiment import Experiment
from experiments.records import RunFolder


def add_parser(commands) -> None:
    from experiments.cli import add_experiment_options

    run = commands.add_parser("run", help="the clustering experiment in 3D (default: the paper's reference setting)",
                              description="Run the seed-clustering experiment in 3D. Without options: 3 robots, "
                                          "20 seeds, an 80 x 80 cm arena, 1200 simulated seconds, one "
                                          "replication. Options override the experiment file. Running again "
                                          "into the same folder goes on where it stopped.")
    add_experiment_options(run, "out/run")
    run.add_argument("--cluster-distance", type=float, dest="cluster_distance",
                     help="seeds whose centres are this close (m) belong to one cluster (default 0.03)")
    run.add_argument("--video", action="store_true", help="also render video.mp4 of the first replication")
    run.set_defaults(handler=handle)


def handle(args) -> None:
    from experiments.cli import experiment_from_args

    experiment = experiment_from_args(args, cluster_distance=args.cluster_distance)
    check_layout(experiment)
    run_experiment(experiment, args.out, jobs=args.jobs, video=args.video, backend=args.backend,
                   address=args.address)


def check_layout(experiment: Experiment) -> None:
    """Build the first replication's world once, so that an impossible layout fails before any work."""
    from mjsim.world import WorldConfig, WorldError, build_world

    try:
        build_world(WorldConfig(arena=experiment.arena, robots=experiment.robots, seeds=experiment.seeds,
                                timestep=experiment.timestep))
    except WorldError as error:
        raise UserError(str(error))


def configuration(experiment: Experiment, out: Path, name: str = "", video: bool = False):
    """The 3D configuration of ``experiment`` in ``out``, finishing with its figure and pictures."""
    from experiments import pictures, plotting
    from experiments.runner import Configuration

    def finish(config):
        plotting.run_figure(config.folder)
        if config.folder.done_replications():
            pictures.start_and_end(config.folder, video=video)

    return Configuration(name=name or out.name, simulator="3d", experiment=experiment, folder=RunFolder(out),
                         finish=finish)


def run_experiment(experiment: Experiment, out: Path, jobs: int | None = None, video: bool = False,
                   progress: bool | None = None, backend: str = "local", address: str | None = None) -> dict:
    """Run the replications not yet in ``out``; returns the folder's run.json.

    Raises:
      RunsFailed: when some replication failed (the others are stored).
      KeyboardInterrupt: after storing what finished, when interrupted.
    """
    from experiments import runner

    config = configuration(experiment, out, video=video)
    outcome = runner.run([config], backend=backend, jobs=jobs, address=address, progress=progress)
    meta = RunFolder(out).metadata()
    if outcome.skipped and not outcome.ran and not outcome.failed:
        print(f"All {experiment.replications} replication(s) of this experiment are already in {out}; "
              f"nothing to run.")
    print_summary(meta, out)
    if outcome.interrupted:
        raise KeyboardInterrupt
    if outcome.failed:
        raise RunsFailed(f"{len(outcome.failed)} of {experiment.replications} replications failed "
                         f"(see above and {out}/run.json); the others are in {out}")
    return meta


def print_summary(meta: dict, out: Path) -> None:
    e = meta["experiment"]
    done = meta.get("replications_done", 0)
    if meta.get("status") == "interrupted":
        print(f"Interrupted after {done} of {e['replications']} replications.")
    if not done:
        return
    final = np.array([np.nan if v is None else v for v in meta["final_mean_cluster_size"]], float)
    print(f"{e['robots']} robots, {e['seeds']} seeds, {e['arena']:g} m arena, {e['duration']:g} s x "
          f"{done} replication(s)")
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
    if wall > 0:
        ran = sum(meta["replication_wall_time_s"])
        print(f"  {meta['sim_time_s']:g} simulated s in {wall:.1f} s of wall time "
              f"({meta['sim_time_s'] / wall:.1f}x real time); the replications took {ran:.1f} s in all")
    written = [name for name in ("timeseries.csv", "encounters.csv", "occupancy.csv", "run.json",
                                 "mean_cluster_size.png", "start.png", "end.png", "start_photo.png", "end_photo.png",
                                 "video.mp4")
               if (out / name).exists()]
    print(f"  wrote {out}/{', '.join(written)} and replications/")

