"""Offscreen rendering speed: one photo frame (1280 x 960, soft shadows) and one plan-view frame, and the
annotated video of a default 1200 s run at 10x (120 s of video at 30 fps), timed on this machine.

Targets: a photo frame within 50 ms; the video within 90 s of wall time. Without a run folder it runs the
default experiment first (into a temporary folder; not timed).

    python benchmarks/render_speed.py [RUN_FOLDER] [--frames 20] [--no-video]
"""

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from experiments.pictures import RunRecord, render_video
from mjsim import render


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", nargs="?", type=Path, help="a khepera run folder (default: run one)")
    parser.add_argument("--frames", type=int, default=20, help="frames timed per view")
    parser.add_argument("--no-video", action="store_true")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as scratch:
        folder = args.folder
        if folder is None:
            from experiments.runs import run_3d
            from experiments.experiment import Experiment

            folder = Path(scratch) / "run"
            run_3d(Experiment(), folder, progress=False)
        record = RunRecord.open(folder)
        for view, size in (("photo", (1280, 960)), ("top", (960, 960))):
            camera = render.ArenaView(record.world, view, size=size)
            camera.render(record.qpos(0.0))
            times = []
            for t in np.linspace(0, record.duration, args.frames):
                qpos = record.qpos(t)
                started = time.perf_counter()
                camera.render(qpos)
                times.append(time.perf_counter() - started)
            camera.close()
            print(f"{view} view {size[0]} x {size[1]}: median {np.median(times) * 1000:.1f} ms a frame, "
                  f"best {min(times) * 1000:.1f} ms ({args.frames} frames){'; target 50 ms' if view == 'photo' else ''}")
        if not args.no_video:
            started = time.perf_counter()
            frames = render_video(record, Path(scratch) / "video.mp4", progress=False)
            wall = time.perf_counter() - started
            print(f"annotated video of {record.duration:g} s at 10x, 30 fps: {frames} frames in {wall:.1f} s "
                  f"({wall / frames * 1000:.1f} ms a frame); target 90 s")


if __name__ == "__main__":
    main()
