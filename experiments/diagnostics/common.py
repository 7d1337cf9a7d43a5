"""The replication diagnostics' shared parts: their command line and their counts summed over replications."""

from __future__ import annotations

import argparse
import collections
import sys
from pathlib import Path
from typing import Callable

from experiments.experiment import Experiment, ExperimentError


def parse_experiment(description: str, argv: list[str] | None, duration: float | None = None
                     ) -> Experiment | None:
    """The experiment the arguments name; ``duration`` is the default for ``--duration`` (None: the file's).

    For a missing or malformed experiment file or an impossible override, says why on stderr in one
    sentence and returns None.
    """
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("experiment", nargs="?", type=Path, help="experiment file (TOML)")
    parser.add_argument("--replications", type=int, default=None)
    parser.add_argument("--duration", type=float, default=duration,
                        help="simulated seconds" + (f" (default {duration:g})" if duration else ""))
    args = parser.parse_args(argv)
    try:
        experiment = Experiment.from_toml(args.experiment) if args.experiment else Experiment()
        return experiment.with_overrides(duration=args.duration, replications=args.replications)
    except (ExperimentError, OSError) as error:
        print(f"khepera: {error}", file=sys.stderr)
        return None


def total_over_replications(experiment: Experiment, count: Callable[[Experiment, int], collections.Counter]
                            ) -> collections.Counter:
    """The sum of ``count(experiment, index)`` over the experiment's replications."""
    total = collections.Counter()
    for index in range(experiment.replications):
        total.update(count(experiment, index))
    return total
