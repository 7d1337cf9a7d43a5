"""``khepera calibrate ir|discrimination``: the sensor-calibration studies."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from experiments.errors import UserError


def add_parser(commands, parser_class) -> None:
    from experiments.cli import non_negative_int, number_range, positive_int

    calibrate = commands.add_parser("calibrate", help="sensor-calibration studies")
    studies = calibrate.add_subparsers(dest="study", required=True, parser_class=parser_class,
                                       metavar="{ir,discrimination}")
    ir = studies.add_parser("ir", help="IR response curves and lobes against a wall, a seed or a robot; or "
                                       "(--fit) the IR model fitted to one's own robot's readings",
                            description="Without --fit: the model's readings on the IR bench. With --fit DATA.csv "
                                        "(the columns of ir_response.csv, measured on one's own robot): the IR "
                                        "response, lobe width and sensor gains fitted to it, written as "
                                        "ir_model.json, which an experiment names with ir = \"...\".")
    ir.add_argument("--fit", type=Path, metavar="DATA.csv",
                    help="fit the IR model to these readings (target,distance_mm,heading_deg,sensor,reading"
                         "[,reading_sd]) instead of measuring the model's")
    ir.add_argument("--target", choices=["wall", "seed", "robot"], default="wall",
                    help="what stands in front of the robot (default: wall)")
    ir.add_argument("--distances", type=number_range, default=number_range("5:45:2"),
                    help="distances from the body surface in mm, start:stop:step (default 5:45:2)")
    ir.add_argument("--headings", type=number_range, default=number_range("-180:180:2"),
                    help="robot headings to the target in degrees, 0 = facing it (default -180:180:2)")
    ir.add_argument("--samples", type=positive_int, default=5, help="readings per pose (default 5)")
    ir.add_argument("--seed", type=non_negative_int, default=0, help="random seed for the gains and noise (default 0)")
    ir.add_argument("--nominal", action="store_true", help="gain 1 on every sensor and no noise")
    ir.add_argument("--out", type=Path, default=Path("out/calibrate-ir"), help="output folder")
    ir.set_defaults(handler=calibrate_ir)

    discrimination = studies.add_parser("discrimination", help="the paper's seed/obstacle discrimination test")
    discrimination.add_argument("--trials", type=positive_int, default=200, help="objects met (default 200)")
    discrimination.add_argument("--seed", type=non_negative_int, default=0, help="random seed (default 0)")
    discrimination.add_argument("--out", type=Path, default=Path("out/calibrate-discrimination"),
                                help="output folder")
    discrimination.set_defaults(handler=calibrate_discrimination)


def calibrate_ir(args) -> None:
    from experiments.studies import calibrate_ir

    if args.fit is not None:
        return fit_ir(args)
    if np.any(args.distances < 0):
        raise UserError("Distances must not be negative")
    summary = calibrate_ir.run(args.target, args.distances, args.headings, args.samples, args.out,
                               args.seed, args.nominal, progress=sys.stderr.isatty())
    print(f"IR calibration against a {args.target}: {len(args.distances)} distances x "
          f"{len(args.headings)} headings x {args.samples} samples")
    fit = summary["fitted_response"]
    print(f"  response fitted to the measured median: RMS {fit['rms_error']:.1f} counts, "
          f"gain spread (log sd) {fit['gain_log_sd']:.2f}")
    if summary.get("rms_vs_measured_median") is not None:
        print(f"  this robot's median best reading vs the real median, 17-37 mm: "
              f"RMS {summary['rms_vs_measured_median']:.1f} counts")
    print(f"  wrote {args.out}/ir_response.csv, ir_response.png, ir_lobes.png, ir_calibration.json")


def fit_ir(args) -> None:
    from experiments.studies import calibrate_ir

    summary = calibrate_ir.fit(args.fit, args.out)
    model = summary["model"]
    p, r = model.parameters, model.response
    print(f"IR model fitted to {summary['readings']} readings of {args.fit}: RMS {summary['rms_error']:.1f} counts "
          f"(largest residual {summary['largest_residual']:.0f})")
    print(f"  lobe width (sigma) {p.lobe_sigma_deg:.2f} deg, offset {r.offset_mm:.3f} mm, scale {r.scale:.6g}, "
          f"threshold {r.threshold:.6g}, noise sd {p.noise_sd:.2f} counts ({summary['noise_sd_from']})")
    print(f"  sensor gains {', '.join(f'{g:.2f}' for g in summary['gains'])} (log sd {r.gain_log_sd:.2f}; "
          f"fitted: sensors {', '.join(map(str, summary['sensors_fitted']))})")
    print(f"  wrote {args.out}/ir_model.json, ir_fit_residuals.csv, ir_fit.png; name it in an experiment file "
          f"with ir = \"{args.out / 'ir_model.json'}\"")


def calibrate_discrimination(args) -> None:
    from experiments.studies import discrimination

    trials = discrimination.run_trials(args.trials, np.random.default_rng(args.seed),
                                       progress=sys.stderr.isatty())
    summary = discrimination.write(args.out, trials)
    print(f"Discrimination test: {summary['trials']} trials, correct rate {summary['correct_rate']:.3f} "
          f"(the paper cites 0.89)")
    header = "  object        " + "".join(f"{d:>10s}" for d in discrimination.DECISIONS) + "   correct"
    print(header)
    for obj in discrimination.OBJECTS:
        row = summary["confusion"][obj]
        total = sum(row.values())
        right = row[discrimination.TRUTH[obj]] / total if total else float("nan")
        print(f"  {obj:<14s}" + "".join(f"{row[d]:>10d}" for d in discrimination.DECISIONS) + f"   {right:7.2f}")
    by_size = ", ".join(f"{n} seeds {called} of {met}"
                        for n, (called, met) in summary["arrays_called_seed"].items())
    if by_size:
        print(f"  seed arrays called a seed, by size: {by_size}")
    print(f"  wrote {args.out}/discrimination_confusion.csv, discrimination_trials.csv, discrimination.png")
