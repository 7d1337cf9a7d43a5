"""``khepera render DIR``: pictures and videos of a finished 3D run, from its recorded poses."""

from __future__ import annotations

import time
from pathlib import Path

from experiments.errors import UserError


def add_parser(commands) -> None:
    from experiments.cli import positive_float, positive_int

    render = commands.add_parser(
        "render", help="re-render a 3D run from its recorded poses: moments and videos",
        description="Render moments and videos of a khepera run folder from the poses it recorded, without "
                    "simulating again. Without --time and --video: the start and the end, in both views.")
    render.add_argument("folder", type=Path, help="a khepera run output folder")
    render.add_argument("--time", type=float, nargs="+", dest="times", metavar="T",
                        help="simulated seconds to render (default: the start and the end)")
    render.add_argument("--view", choices=["top", "photo", "both"], default=None,
                        help="the plan view, the photo view, or both (default: both for moments, top for video)")
    render.add_argument("--replication", type=int, default=None, help="which replication (default: the first)")
    render.add_argument("--video", action="store_true", help="render a video of the whole replication")
    render.add_argument("--speed", type=positive_float, default=10.0,
                        help="simulated seconds per second of video (default 10)")
    render.add_argument("--fps", type=positive_int, default=30, help="frames per second of video (default 30)")
    render.add_argument("--plain", action="store_true", help="moments without the time, rings and legend")
    render.add_argument("--out", type=Path, default=None, help="output folder (default: DIR/render)")
    render.set_defaults(handler=handle)


def handle(args) -> None:
    from experiments.pictures import RunRecord, moments, render_video

    record = RunRecord.open(args.folder, args.replication)
    out = args.out or args.folder / "render"
    times = args.times if args.times is not None else ([] if args.video else [0.0, record.duration])
    for t in times:
        if not 0 <= t <= record.duration + 1e-9:
            raise UserError(f"Time {t:g} s is outside the recorded run (0 to {record.duration:g} s)")
    written = []
    started = time.perf_counter()
    if times:
        views = ["top", "photo"] if args.view in (None, "both") else [args.view]
        written += moments(record, times, views, out, annotate=not args.plain)
    if args.video:
        views = ["top"] if args.view is None else (["top", "photo"] if args.view == "both" else [args.view])
        out.mkdir(parents=True, exist_ok=True)
        for view in views:
            name = f"video_r{record.replication}{'' if view == 'top' else '_' + view}.mp4"
            frames = render_video(record, out / name, view=view, speed=args.speed, fps=args.fps)
            written.append(f"{name} ({frames} frames)")
    if not written:
        raise UserError("Nothing was rendered")
    print(f"Rendered replication {record.replication} of {args.folder} in {time.perf_counter() - started:.1f} s: "
          f"wrote {out}/{', '.join(written)}")
