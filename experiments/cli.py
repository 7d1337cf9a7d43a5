"""The ``khepera`` command: the clustering experiment and the sensor-calibration studies."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from experiments.errors import UserError


class _Parser(argparse.ArgumentParser):
    """argparse that reports a bad command line as one sentence and exit status 2."""

    def error(self, message):
        _fail(message[0].upper() + message[1:], status=2)


def _fail(message: str, status: int = 2):
    message = message.rstrip()
    print(f"khepera: {message}{'' if message.endswith('.') else '.'}", file=sys.stderr)
    sys.exit(status)


def number_range(text: str) -> np.ndarray:
    """``start:stop:step`` (stop included), a comma list, or one number."""
    try:
        if ":" in text:
            parts = [float(p) for p in text.split(":")]
            if len(parts) != 3 or parts[2] <= 0 or parts[1] < parts[0]:
                raise ValueError
            start, stop, step = parts
            return np.round(np.arange(start, stop + step / 2, step), 9)
        return np.array([float(p) for p in text.split(",")])
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"'{text}' is not a range: write start:stop:step with a positive step, a list a,b,c or a number")


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a whole number")
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value} must be at least 1")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="khepera", description=(
        "A MuJoCo Khepera I with its Gripper turret, and Martinoli and Mondada's seed-clustering "
        "experiment re-run in 3D contact dynamics."))
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser,
                                     metavar="{run,calibrate}")
    from experiments import run_cli

    run_cli.add_parser(commands)

    calibrate = commands.add_parser("calibrate", help="sensor-calibration studies")
    studies = calibrate.add_subparsers(dest="study", required=True, parser_class=_Parser,
                                       metavar="{ir,discrimination}")
    ir = studies.add_parser("ir", help="IR response curves and lobes against a wall, a seed or a robot")
    ir.add_argument("--target", choices=["wall", "seed", "robot"], default="wall",
                    help="what stands in front of the robot (default: wall)")
    ir.add_argument("--distances", type=number_range, default=number_range("5:45:2"),
                    help="distances from the body surface in mm, start:stop:step (default 5:45:2)")
    ir.add_argument("--headings", type=number_range, default=number_range("-180:180:2"),
                    help="robot headings to the target in degrees, 0 = facing it (default -180:180:2)")
    ir.add_argument("--samples", type=positive_int, default=5, help="readings per pose (default 5)")
    ir.add_argument("--seed", type=int, default=0, help="random seed for the gains and noise (default 0)")
    ir.add_argument("--nominal", action="store_true", help="gain 1 on every sensor and no noise")
    ir.add_argument("--out", type=Path, default=Path("out/calibrate-ir"), help="output folder")
    ir.set_defaults(handler=_calibrate_ir)

    discrimination = studies.add_parser("discrimination", help="the paper's seed/obstacle discrimination test")
    from experiments import discrimination_cli

    discrimination_cli.add_arguments(discrimination)
    return parser


def _calibrate_ir(args) -> None:
    from experiments import calibrate_ir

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


def _join_negative_values(argv: list[str]) -> list[str]:
    """Let ``--headings -180:180:2`` through: argparse would take the value for an option."""
    joined, i = [], 0
    while i < len(argv):
        token = argv[i]
        if (token.startswith("--") and "=" not in token and i + 1 < len(argv)
                and len(argv[i + 1]) > 1 and argv[i + 1][0] == "-" and argv[i + 1][1] in "0123456789."):
            joined.append(f"{token}={argv[i + 1]}")
            i += 2
        else:
            joined.append(token)
            i += 1
    return joined


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    args = build_parser().parse_args(_join_negative_values(list(argv)))
    try:
        args.handler(args)
    except UserError as error:
        _fail(str(error))
    except KeyboardInterrupt:
        _fail("Interrupted; what was finished is in the output folder", status=130)
    except OSError as error:
        _fail(f"{error.strerror or error}: {error.filename}" if error.filename else str(error))


if __name__ == "__main__":
    main()
