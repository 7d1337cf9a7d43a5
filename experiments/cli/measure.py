"""``khepera measure DIR --from-images``: clusters measured from rendered plan views, beside the ground truth."""

from __future__ import annotations

import time
from pathlib import Path

from experiments.errors import UserError

MOST_MOMENTS = 100_000  # a replication's moments measured: a day's worth at one a second


def add_parser(commands) -> None:
    from experiments.cli import positive_float

    measure = commands.add_parser(
        "measure", help="measure the clusters of a 3D run from pictures, as an experimenter with a camera would",
        description="Render the plan view of a khepera run folder's recorded moments, find the seeds in the "
                    "pictures (mjsim.vision), follow them from moment to moment, apply the cluster rule, and write timeseries_vision.csv, "
                    "vision.json and vision.png beside the ground truth.")
    measure.add_argument("folder", type=Path, help="a khepera run output folder")
    measure.add_argument("--from-images", action="store_true", dest="from_images", required=True,
                         help="measure from rendered pictures (the only way, for now)")
    measure.add_argument("--every", type=positive_float, default=10.0, help="simulated seconds between moments (default 10)")
    measure.add_argument("--per-frame", action="store_true", dest="per_frame",
                         help="read each picture alone instead of following the seeds from moment to moment "
                              "(a seed a robot hides is then not counted)")
    measure.add_argument("--out", type=Path, default=None, help="output folder (default: DIR)")
    measure.set_defaults(handler=handle)


def handle(args) -> None:
    from experiments.pictures import RunRecord
    from experiments.studies.vision_check import measure_run, write
    from mjsim.simulation import SENSING_PERIOD

    record = RunRecord.open(args.folder)  # a 3D run folder with a finished replication, or one sentence why not
    if args.every < SENSING_PERIOD:
        raise UserError(f"--every must be at least the {SENSING_PERIOD * 1000:g} ms sensing period, not {args.every:g} s")
    if record.duration / args.every > MOST_MOMENTS:
        raise UserError(f"--every {args.every:g} s makes {record.duration / args.every:.0f} moments a replication; "
                        f"give at most {MOST_MOMENTS} (--every {record.duration / MOST_MOMENTS:.3g} or more)")
    out = args.out or args.folder
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    moments = measure_run(args.folder, every=args.every, track=not args.per_frame)
    if not moments:
        raise UserError(f"{args.folder} has no moment to measure")
    summary = write(out, moments)
    print(f"Measured {summary['moments']} moments from pictures in {time.perf_counter() - started:.1f} s:")
    counted = "on the floor, hidden or not" if not args.per_frame else "on the floor and not hidden"
    print(f"  seeds counted right ({counted}) in {summary['count_right']:.1%} of moments: "
          f"{_share(summary['count_right_with_none_hidden'], 'none')} of those with no seed hidden, "
          f"{_share(summary['count_right_with_one_hidden'], 'none')} of those with one")
    print(f"  mean cluster size within 5 % of the ground truth in {_share(summary['size_within_5_percent'])} of "
          f"moments, of the ground truth of the seeds the camera can see in "
          f"{_share(summary['size_within_5_percent_of_visible'])}")
    print(f"  seeds hidden from the camera (under a robot's arm, in its fingers' grasp) in "
          f"{summary['moments_with_hidden_seeds']:.1%} of moments, {summary['hidden_seeds_per_moment']:.2f} a moment; "
          f"a seed more than half covered in {summary['moments_with_covered_seeds']:.1%}")
    print(f"  wrote {out}/timeseries_vision.csv, vision.json, vision.png")


def _share(value: float | None, otherwise: str = "none (no moment with a seed on the floor)") -> str:
    return f"{value:.1%}" if value is not None and value == value else otherwise
