"""``khepera reproduce``: the paper's figures 9 to 13, 3D and PFSM side by side, and one report
(``experiments.reproduction.reproduce``)."""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

from experiments.reproduction.plan import FIGURES


def add_parser(commands) -> None:
    from experiments.cli import add_runner_options

    reproduce = commands.add_parser(
        "reproduce", help="the paper's figures 9 to 13 in 3D and in the PFSM, with a report",
        description="Re-make the paper's figures 9 to 13: every experiment file they name (experiments/paper/) "
                    "in 3D, in the PFSM with the paper's tables, and in the PFSM calibrated on the 3D runs of "
                    "the reference setting; then one PNG and one CSV per figure and report.md. Runs already in "
                    "the output folder are kept.")
    reproduce.add_argument("figures", nargs="+", metavar="{" + ",".join(FIGURES) + ",all}",
                           help="the figures to make")
    reproduce.add_argument("--replications", type=int, help="replications of every file, 3D and PFSM (quick look)")
    reproduce.add_argument("--duration", type=float, help="simulated seconds of every file, 3D and PFSM (quick look)")
    reproduce.add_argument("--undecided-replications", type=int, metavar="N", dest="undecided_replications",
                           help="then run the 3D settings behind every claim still undecided in 3D again with N "
                                "replications (the ones there are kept), and report again")
    add_runner_options(reproduce)
    reproduce.add_argument("--out", type=Path, default=Path("out/reproduce"),
                           help="output folder (default out/reproduce)")
    reproduce.set_defaults(handler=handle)


def handle(args) -> None:
    from experiments.errors import RunsFailed
    from experiments.reproduction.reproduce import reproduce

    done = reproduce(args.figures, args.out, replications=args.replications, duration=args.duration,
                     undecided_replications=args.undecided_replications,
                     backend=args.backend, jobs=args.jobs, address=args.address, ship_code=args.ship_code,
                     command="khepera " + " ".join(shlex.quote(a) for a in sys.argv[1:]))
    print(f"Reproduced {', '.join(dict.fromkeys(args.figures))} in {done.seconds / 60:.1f} minutes: wrote "
          f"{done.report}, " + ", ".join(done.files))
    for claim in done.claims:
        verdicts = "; ".join(f"{m} {claim.verdict(m)}" for m in claim.results)
        print(f"  {claim.where}: {claim.paper[:70]}... {verdicts}")
    if done.failures:
        raise RunsFailed(f"{len(done.failures)} run(s) failed (listed above and in {done.report}); the figures "
                         f"and report are made from the others")
