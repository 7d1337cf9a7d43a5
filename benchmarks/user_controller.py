"""The runner's loop with a trivial controller of one's own against the same loop with the paper's, each
beside the physics of its own trajectory, in one run (the machine is shared and noisy).

A user's controller is named by the experiment (here ``realtime.py``'s ``Wander``: straight ahead, on the
spot away from what the front sensors see) and reports neither behaviours nor decisions, so the records follow
its seeds from the world alone (``experiments.runner.replication.PickupLog``); the paper's reports both.
Each runs replication 0 of the setting, as ``khepera run`` does, paused every 2 simulated seconds to
replay that turn with physics alone (``run_vs_physics.run_in_turns``), the two in turns, ``--rounds``
times each. Prints each one's cost ratio, loop / physics, and what the loop adds to the physics in ms a
simulated second: the two trajectories differ (the paper's robots stir more seeds, whose contacts make
their physics dearer), so the ratio alone would favour the dearer physics.

    python benchmarks/user_controller.py [--seconds 60] [--rounds 3] [--threads one|two|auto]
"""

from pathlib import Path

from run_vs_physics import THREADS, parse, run_full, run_in_turns, setting, setting_parser


def main():
    parser = setting_parser(__doc__.splitlines()[0], 60.0)
    parser.add_argument("--rounds", type=int, default=3, help="turns of each, one after the other")
    parser.add_argument("--threads", choices=list(THREADS), default="one",
                        help="sense and decide on the physics' thread (default), on a second one, or where faster")
    args = parse(parser)
    threaded = THREADS[args.threads]
    controllers = {"paper's clustering controller": {},
                   "a trivial controller of one's own": {"class": f"{Path(__file__).resolve().parent}/realtime.py:Wander"}}
    experiments = {name: setting(args, duration=args.seconds, controller=table).validated()
                   for name, table in controllers.items()}
    for experiment in experiments.values():
        run_full(experiment.with_overrides(duration=1), threaded)  # compiled code and the file loaded once
    ratios = {name: [] for name in experiments}
    added = {name: [] for name in experiments}
    for _ in range(args.rounds):
        for name, experiment in experiments.items():
            r = run_in_turns(experiment, threaded)
            if not r["same"]:
                raise SystemExit(f"{name}: a replay diverged from the run")
            ratios[name].append(r["full"] / r["physics"])
            added[name].append((r["full"] - r["physics"]) / args.seconds * 1000)
    print(f"{args.robots} robots, {args.seeds} seeds, {args.arena} m, {args.seconds:g} simulated s, threads: "
          f"{args.threads}; {args.rounds} rounds in turns:")
    for name in experiments:
        print(f"  {name:34s} loop / physics {', '.join(f'{v:.2f}' for v in ratios[name])}; the loop adds "
              f"{', '.join(f'{v:.1f}' for v in added[name])} ms a simulated second (median {_median(added[name]):.1f})")
    paper, own = (_median(v) for v in added.values())
    print(f"  what the loop adds, one's own / the paper's: {own / paper:.2f}")


def _median(values: list[float]) -> float:
    return sorted(values)[len(values) // 2]


if __name__ == "__main__":
    main()
