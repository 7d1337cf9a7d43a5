"""``khepera run``: the clustering experiment, its records, its figures and its pictures."""

from __future__ import annotations

import csv
import dataclasses
import json
import multiprocessing
import os
import platform
import sys
import time
from importlib import metadata
from pathlib import Path

import numpy as np
from tqdm import tqdm

from experiments.errors import UserError
from experiments.experiment import Experiment, ExperimentError
from experiments.runner import (COLUMNS, Replication, cores_to_spare, replication_seeds, replication_world,
                                run_replication)

PACKAGES = ("mujoco", "numpy", "trimesh", "opencv-python-headless", "imageio", "matplotlib", "tqdm")


def add_parser(commands) -> None:
    run = commands.add_parser("run", help="the clustering experiment (default: the paper's reference setting)",
                              description="Run the seed-clustering experiment. Without options: 3 robots, "
                                          "20 seeds, an 80 x 80 cm arena, 1200 simulated seconds, one "
                                          "replication. Options override the experiment file.")
    run.add_argument("experiment", nargs="?", type=Path, help="an experiment file (TOML)")
    run.add_argument("--robots", type=int, help="number of robots (default 3)")
    run.add_argument("--seeds", type=int, help="number of seeds (default 20)")
    run.add_argument("--arena", type=float, help="inner side of the square arena in metres (default 0.8)")
    run.add_argument("--duration", type=float, help="simulated seconds (default 1200)")
    run.add_argument("--replications", type=int, help="independent replications (default 1)")
    run.add_argument("--seed", type=int, help="random seed of the experiment (default 0)")
    run.add_argument("--cluster-distance", type=float, dest="cluster_distance",
                     help="seeds whose centres are this close (m) belong to one cluster (default 0.03)")
    run.add_argument("--jobs", type=int, default=None,
                     help="replications run at once (default: as many as there are cores)")
    run.add_argument("--video", action="store_true", help="also render video.mp4 of replication 0")
    run.add_argument("--out", type=Path, default=Path("out/run"), help="output folder (default out/run)")
    run.set_defaults(handler=handle)


def handle(args) -> None:
    try:
        experiment = Experiment.from_toml(args.experiment) if args.experiment else Experiment()
        experiment = experiment.with_overrides(robots=args.robots, seeds=args.seeds, arena=args.arena,
                                               duration=args.duration, replications=args.replications,
                                               seed=args.seed, cluster_distance=args.cluster_distance)
        _check_layout(experiment)
    except ExperimentError as error:
        raise UserError(str(error))
    if args.jobs is not None and args.jobs < 1:
        raise UserError(f"--jobs must be at least 1, not {args.jobs}")
    run_experiment(experiment, args.out, jobs=args.jobs, video=args.video)


def _check_layout(experiment: Experiment) -> None:
    """Build the first replication's world once, so that an impossible layout fails before any work."""
    from mjsim.world import WorldConfig, WorldError, build_world

    try:
        build_world(WorldConfig(arena=experiment.arena, robots=experiment.robots, seeds=experiment.seeds,
                                timestep=experiment.timestep))
    except WorldError as error:
        raise ExperimentError(str(error))


def run_experiment(experiment: Experiment, out: Path, jobs: int | None = None, video: bool = False,
                   progress: bool | None = None) -> list[Replication]:
    """Run every replication, writing records as they finish; returns the replications done."""
    out.mkdir(parents=True, exist_ok=True)
    progress = sys.stderr.isatty() if progress is None else progress
    jobs = min(experiment.replications, jobs or os.cpu_count() or 1)
    threaded = cores_to_spare(jobs)
    metadata_ = _metadata(experiment, jobs, threaded)
    _write_json(out / "run.json", {**metadata_, "status": "running"})
    started = time.perf_counter()
    done: list[Replication] = []
    status = "finished"
    bar = tqdm(total=experiment.replications * experiment.duration, unit="sim s", disable=not progress,
               desc=f"{experiment.robots} robots, {experiment.seeds} seeds", smoothing=0.05)
    try:
        if jobs == 1:
            for index in range(experiment.replications):
                done.append(run_replication(experiment, index, progress=bar.update, threaded=threaded))
                _write_records(out, experiment, done)
        else:
            done = _run_parallel(experiment, jobs, threaded, bar,
                                 lambda reps: _write_records(out, experiment, reps))
    except KeyboardInterrupt:
        status = "interrupted"
    finally:
        bar.close()
    done.sort(key=lambda r: r.index)
    _write_records(out, experiment, done)
    wall = time.perf_counter() - started
    summary = _summary(experiment, done)
    _write_json(out / "run.json", {**metadata_, "status": status, "wall_time_s": round(wall, 3),
                                   "sim_time_s": experiment.duration * len(done), **summary})
    if done:
        _figures(out, experiment, done)
        _pictures(out, experiment, done[0], video)
    _print_summary(experiment, done, wall, out, status)
    if status == "interrupted":
        raise KeyboardInterrupt
    return done


def _run_parallel(experiment: Experiment, jobs: int, threaded: bool, bar, write) -> list[Replication]:
    context = multiprocessing.get_context("spawn")
    with context.Manager() as manager:
        ticks = manager.Queue()
        with context.Pool(jobs) as pool:
            pending = [pool.apply_async(_replication_job, (experiment, i, ticks, threaded))
                       for i in range(experiment.replications)]
            done = []
            while pending:
                while not ticks.empty():
                    bar.update(ticks.get())
                for job in [j for j in pending if j.ready()]:
                    pending.remove(job)
                    done.append(job.get())
                    write(sorted(done, key=lambda r: r.index))
                time.sleep(0.1)
            while not ticks.empty():
                bar.update(ticks.get())
    return done


def _replication_job(experiment: Experiment, index: int, ticks, threaded: bool) -> Replication:
    return run_replication(experiment, index, progress=ticks.put, threaded=threaded)


def _metadata(experiment: Experiment, jobs: int, threaded: bool) -> dict:
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    seeds = replication_seeds(experiment)
    return {
        "experiment": experiment.to_dict(),
        "controller_parameters": dataclasses.asdict(experiment.controller_parameters()),
        "random_seeds": {"experiment_seed": experiment.seed,
                         "replication_spawn_keys": [list(s.spawn_key) for s in seeds]},
        "versions": {"python": platform.python_version(), **versions},
        "machine": platform.platform(),
        "jobs": jobs,
        "threads_per_replication": 2 if threaded else 1,
    }


def _write_json(path: Path, content: dict) -> None:
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(content, indent=2, default=_json_default))
    tmp.replace(path)


def _json_default(value):
    if isinstance(value, (np.integer, np.floating)):
        return value.item()
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def _write_records(out: Path, experiment: Experiment, reps: list[Replication]) -> None:
    tmp = out / "timeseries.csv.tmp"
    with open(tmp, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(COLUMNS)
        for rep in sorted(reps, key=lambda r: r.index):
            for row in rep.rows:
                writer.writerow([f"{v:.6g}" if isinstance(v, float) else v for v in row])
    tmp.replace(out / "timeseries.csv")
    for rep in reps:
        path = out / f"poses_{rep.index}.npz"
        if not path.exists():
            np.savez_compressed(path, time_s=np.array(rep.pose_times), qpos=np.array(rep.poses))


def _summary(experiment: Experiment, reps: list[Replication]) -> dict:
    if not reps:
        return {"replications_done": 0}
    final = [r.rows[-1] for r in reps]
    return {
        "replications_done": len(reps),
        "final_mean_cluster_size": [row[2] for row in final],
        "final_largest_cluster": [row[4] for row in final],
        "pickups": [row[6] for row in final],
        "drops": [row[7] for row in final],
        "mujoco_warnings": [r.warnings for r in reps],
        "replication_wall_time_s": [round(r.wall_time_s, 3) for r in reps],
        "discrimination_decisions": [r.decisions for r in reps],
        "behaviour_share": [{k: round(v / max(1, sum(r.behaviours.values())), 4)
                             for k, v in sorted(r.behaviours.items())} for r in reps],
    }


def _figures(out: Path, experiment: Experiment, reps: list[Replication]) -> None:
    from experiments import plotting

    plt = plotting.pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    series = [np.array([[row[1], row[2]] for row in r.rows]) for r in reps]
    length = min(len(s) for s in series)
    times = series[0][:length, 0]
    values = np.array([s[:length, 1] for s in series])
    for s in series:
        ax.plot(s[:, 0], s[:, 1], color="C0", alpha=0.25, lw=0.8)
    mean = values.mean(axis=0)
    ax.plot(times, mean, color="C0", lw=2, label=f"mean of {len(reps)} replication(s)")
    if len(reps) > 1:
        sd = values.std(axis=0, ddof=1)
        ax.fill_between(times, mean - sd, mean + sd, color="C0", alpha=0.2, label="± 1 sd")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("mean cluster size (seeds)")
    ax.set_title(f"{experiment.robots} robots, {experiment.seeds} seeds, "
                 f"{experiment.arena * 100:.0f} x {experiment.arena * 100:.0f} cm arena (3D simulation)")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left")
    fig.tight_layout()
    fig.savefig(out / "mean_cluster_size.png", dpi=120)
    plt.close(fig)


def _pictures(out: Path, experiment: Experiment, rep: Replication, video: bool) -> None:
    """start.png and end.png (figure 1 of the paper) and, if asked, video.mp4, from the recorded poses."""
    from mjsim import render

    world, _, _ = replication_world(experiment, rep.index)
    try:
        camera = render.ArenaCamera(world)
    except Exception as error:  # no OpenGL here: the records are still complete
        print(f"khepera: no pictures: offscreen rendering failed ({error}).", file=sys.stderr)
        return
    try:
        render.save_png(out / "start.png", camera.render(rep.poses[0]))
        render.save_png(out / "end.png", camera.render(rep.poses[-1]))
        if video:
            frames = (camera.render(q) for q in rep.poses)
            render.save_video(out / "video.mp4", frames, fps=30)
    finally:
        camera.close()


def _print_summary(experiment: Experiment, reps: list[Replication], wall: float, out: Path, status: str) -> None:
    if status == "interrupted":
        print(f"Interrupted after {len(reps)} of {experiment.replications} replications.")
    if not reps:
        return
    final = np.array([r.rows[-1][2] for r in reps])
    sim = experiment.duration * len(reps)
    print(f"{experiment.robots} robots, {experiment.seeds} seeds, {experiment.arena:g} m arena, "
          f"{experiment.duration:g} s x {len(reps)} replication(s)")
    if np.isnan(final).all():
        print("  mean cluster size at the end: none, no seed on the floor")
    else:
        print(f"  mean cluster size at the end: {final.mean():.2f}"
              + (f" (sd {final.std(ddof=1):.2f}, each: {', '.join(f'{v:.2f}' for v in final)})" if len(reps) > 1
                 else ""))
    print(f"  largest cluster: {max(r.rows[-1][4] for r in reps)}; pick-ups {sum(r.rows[-1][6] for r in reps)}, "
          f"drops {sum(r.rows[-1][7] for r in reps)}")
    warnings = [r.warnings for r in reps if r.warnings]
    print(f"  MuJoCo warnings: {warnings if warnings else 'none'}")
    print(f"  {sim:g} simulated s in {wall:.1f} s of wall time ({sim / wall:.1f}x real time)")
    print(f"  wrote {out}/timeseries.csv, run.json, mean_cluster_size.png, start.png, end.png"
          + (", video.mp4" if (out / "video.mp4").exists() else ""))
