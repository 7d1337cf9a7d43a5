"""The ``khepera`` command: the clustering experiment in 3D and in the PFSM, the paper's figures, the
sensor-calibration studies. Each subcommand's module parses and prints; the work is the library's."""

from __future__ import annotations

import argparse
import atexit
import os
import signal
import sys
import threading
import tomllib
from pathlib import Path

import numpy as np

from experiments.errors import RunsFailed, UserError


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
            if len(parts) != 3 or not all(np.isfinite(parts)) or parts[2] <= 0 or parts[1] < parts[0]:
                raise ValueError
            if (parts[1] - parts[0]) / parts[2] > 100_000:
                raise ValueError
            start, stop, step = parts
            return np.round(np.arange(start, stop + step / 2, step), 9)
        values = np.array([float(p) for p in text.split(",")])
        if not np.all(np.isfinite(values)):
            raise ValueError
        return values
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"'{text}' is not a range: write start:stop:step with a positive step (at most 100000 of them), a list "
            f"a,b,c or a number, each finite")


def positive_int(text: str) -> int:
    return _whole(text, 1, "must be at least 1")


def non_negative_int(text: str) -> int:
    return _whole(text, 0, "must be 0 or more")


def _whole(text: str, minimum: int, otherwise: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a whole number")
    if value < minimum:
        raise argparse.ArgumentTypeError(f"{value} {otherwise}")
    return value


def positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number")
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{value:g} must be positive")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="khepera", description=(
        "A MuJoCo Khepera I with its Gripper turret, and Martinoli and Mondada's seed-clustering "
        "experiment re-run in 3D contact dynamics and in the paper's probabilistic model (PFSM)."))
    parser.add_argument("--version", action="version", version=version_text())
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser,
                                     metavar="{run,pfsm,reproduce,render,measure,calibrate,export,view}")
    from experiments.cli import calibrate, export, measure, pfsm, render, reproduce, run

    run.add_parser(commands)
    pfsm.add_parser(commands)
    reproduce.add_parser(commands)
    render.add_parser(commands)
    measure.add_parser(commands)
    calibrate.add_parser(commands, _Parser)
    export.add_parser(commands)
    return parser


def version_text() -> str:
    from importlib import metadata

    from mjsim.assets import model_version

    try:
        package = metadata.version("khepera-mujoco")
    except metadata.PackageNotFoundError:
        package = "not installed"
    return f"khepera {package} (Khepera model {model_version()})"


def add_experiment_options(parser, out: str) -> None:
    """The options ``khepera run`` and ``khepera pfsm`` share: the experiment, the runner, the output."""
    parser.add_argument("experiment", nargs="?", type=Path, help="an experiment file (TOML)")
    parser.add_argument("--robots", type=int, help="number of robots (default 3)")
    parser.add_argument("--seeds", type=int, help="number of seeds (default 20)")
    parser.add_argument("--arena", type=float, help="inner side of the square arena in metres (default 0.8)")
    parser.add_argument("--duration", type=float, help="simulated seconds (default 1200)")
    parser.add_argument("--replications", type=int, help="independent replications (default 1)")
    parser.add_argument("--seed", type=int, help="random seed of the experiment (default 0)")
    parser.add_argument("--record-every", type=float, dest="record_every", metavar="SECONDS",
                        help="simulated seconds between rows of the time series (default 1)")
    add_runner_options(parser)
    parser.add_argument("--out", type=Path, default=Path(out), help=f"output folder (default {out})")


def add_runner_options(parser) -> None:
    parser.add_argument("--jobs", type=int, default=None,
                        help="runs at once (default: as many as there are cores)")
    parser.add_argument("--backend", choices=["local", "ray"], default="local",
                        help="local processes (default) or a Ray cluster")
    parser.add_argument("--address", default=None,
                        help="with --backend ray: the address of a running Ray cluster (default: start one here)")
    parser.add_argument("--ship-code", action="store_true", dest="ship_code",
                        help="with --backend ray: send this checkout to the cluster's workers (Ray's runtime "
                             "environment), for workers that do not have the package installed")


def add_controller_options(parser) -> None:
    parser.add_argument("--controller", metavar="SPEC",
                        help="the robots' controller: package.module:Class, path/to/file.py:Class, or one of "
                             "clustering (the paper's, default), braitenberg, random-walk; the experiment "
                             "file's [controller] arguments are dropped when it names another class")
    parser.add_argument("--controller-arg", action="append", default=[], dest="controller_args",
                        metavar="KEY=VALUE", help="a keyword argument of the controller (VALUE as in TOML: "
                                                  "6, 0.5, true, 'text', [1, 2]); repeat for more")
    parser.add_argument("--measure", metavar="SPEC", help="a function of the world's truth called at every "
                                                          "recorded moment: module:function or file.py:function")
    parser.add_argument("--ir", type=Path, metavar="FILE",
                        help="an IR model file (khepera calibrate ir --fit) for the robots' sensors")


def experiment_from_args(args, base=None, **more):
    """The experiment the file and the options describe, or ``base`` (default: the reference setting)
    without a file; a bad one is a UserError."""
    from experiments.experiment import Experiment, ExperimentError

    try:
        experiment = Experiment.from_toml(args.experiment) if args.experiment else (base or Experiment())
        controller = _controller_table(experiment, getattr(args, "controller", None),
                                       getattr(args, "controller_args", []))
        return experiment.with_overrides(robots=args.robots, seeds=args.seeds, arena=args.arena,
                                         duration=args.duration, replications=args.replications,
                                         seed=args.seed, record_every=args.record_every, controller=controller,
                                         measure=getattr(args, "measure", None),
                                         ir=str(args.ir) if getattr(args, "ir", None) else None, **more)
    except ExperimentError as error:
        raise UserError(str(error))
    except TypeError as error:  # a TOML value of the wrong kind for a dataclass field
        raise UserError(f"The experiment is malformed ({error})")


def _controller_table(experiment, spec: str | None, arguments: list[str]) -> dict | None:
    """The ``[controller]`` table the options make of the experiment's: ``spec`` for its class (the
    arguments the file gave another class dropped) and ``arguments`` (KEY=VALUE) on top."""
    from experiments import loading
    from experiments.experiment import ExperimentError

    if spec is None and not arguments:
        return None
    table = dict(experiment.controller)
    if spec is not None:
        try:
            chosen = loading.canonical(spec)
        except loading.LoadError as error:
            raise ExperimentError(f"{str(error).rstrip('.')}.")
        if chosen != experiment.controller_class:
            table = {}
        table["class"] = chosen
    for text in arguments:
        key, equals, value = text.partition("=")
        if not equals or not key.strip().isidentifier():
            raise ExperimentError(f"--controller-arg wants KEY=VALUE, not '{text}'.")
        try:
            table[key.strip()] = tomllib.loads(f"value = {value}")["value"]
        except tomllib.TOMLDecodeError:
            table[key.strip()] = value  # plain text
    return table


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


def _stop_on_sigterm() -> None:
    """SIGTERM stops a command as Ctrl-C does: what finished is kept, the workers are stopped."""

    def stop(signum, frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, stop)


def console() -> None:
    """The ``khepera`` command: ``main``, then, after a command that runs no code of the user's and leaves no
    thread working (``khepera pfsm``), the end of the process without the interpreter's teardown, once the
    output is flushed and the exit handlers have run. Unloading numba's compiled code takes 0.3 to 0.4 s,
    a tenth of such a command, and everything it wrote is closed already."""
    args = main()
    working = [t for t in threading.enumerate() if t is not threading.main_thread() and not t.daemon]
    if getattr(args, "quick_exit", False) and not working:
        sys.stdout.flush()
        sys.stderr.flush()
        atexit._run_exitfuncs()
        os._exit(0)


def main(argv: list[str] | None = None) -> argparse.Namespace:
    """Run the command line ``argv`` (default: the process's); its parsed arguments."""
    argv = sys.argv[1:] if argv is None else argv
    args = build_parser().parse_args(_join_negative_values(list(argv)))
    _stop_on_sigterm()
    try:
        args.handler(args)
    except RunsFailed as error:
        _fail(str(error), status=1)
    except UserError as error:
        _fail(str(error))
    except KeyboardInterrupt:
        _fail("Interrupted; what was finished is kept in the output folder, and the same command goes on from "
              "there", status=130)
    except OSError as error:
        _fail(f"{error.strerror or error}: {error.filename}" if error.filename else str(error))
    return args


if __name__ == "__main__":
    main()
