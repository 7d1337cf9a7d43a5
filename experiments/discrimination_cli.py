"""``khepera calibrate discrimination``: the paper's seed/obstacle reliability test."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np


def add_arguments(parser) -> None:
    from experiments.cli import positive_int

    parser.add_argument("--trials", type=positive_int, default=200, help="objects met (default 200)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    parser.add_argument("--out", type=Path, default=Path("out/calibrate-discrimination"), help="output folder")
    parser.set_defaults(handler=handle)


def handle(args) -> None:
    from experiments import discrimination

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
