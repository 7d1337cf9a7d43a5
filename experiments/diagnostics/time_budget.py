"""Where the robots' time goes, and what becomes of each seed they find: a diagnostic for the controller.

Runs replications of an experiment like ``khepera run`` and counts, every sensing tick and for every robot,
the behaviour it is in. It also follows each "seed" decision of the discriminating behaviour until the
robot searches again, and notes whether it picked the seed up, dropped the one it carried, or gave up,
and in which behaviour it gave up ("moving back": something was behind it). Prints the share of time
in each behaviour, what the discriminations concluded, and the outcome counts.

    python -m experiments.diagnostics.time_budget [EXPERIMENT.toml] [--replications N] [--duration S]
"""

from __future__ import annotations

import collections
import sys

from controllers.clustering import SEARCHING
from experiments.diagnostics.common import parse_experiment
from experiments.experiment import Experiment
from experiments.runner.backends import second_thread
from experiments.runner.replication import replication_simulation
from mjsim.simulation import SENSING_PERIOD


def time_budget(experiment: Experiment, index: int
                ) -> tuple[collections.Counter, collections.Counter, collections.Counter]:
    """Robot-ticks per behaviour, discriminations by conclusion, and outcomes of the "seed" ones.

    A conclusion is "seed", "obstacle", "nothing" (never centred on anything) or "timeout" (layer 0 took
    over). An outcome is "picked up", "dropped" or "gave up while <behaviour>"; a seed decision still
    being played out at the end is not counted.
    """
    sim = replication_simulation(experiment, index, threaded=second_thread())
    time_in = collections.Counter()
    outcomes = collections.Counter()
    n = len(sim.controllers)
    decided = [0] * n
    carrying_at_decision: list[bool | None] = [None] * n
    doing = [""] * n  # the last behaviour other than searching
    for _ in range(int(round(experiment.duration / SENSING_PERIOD))):
        sim.tick()
        for i, controller in enumerate(sim.controllers):
            name = controller.behaviour
            time_in[name] += 1
            if carrying_at_decision[i] is not None and (name == SEARCHING or
                                                        len(controller.decisions) > decided[i]):
                was = carrying_at_decision[i]
                if controller.carrying != was:
                    outcomes["dropped" if was else "picked up"] += 1
                else:
                    outcomes[f"gave up while {doing[i]}"] += 1
                carrying_at_decision[i] = None
            if len(controller.decisions) > decided[i]:
                decided[i] = len(controller.decisions)
                if controller.decisions[-1] == "seed":
                    carrying_at_decision[i] = controller.carrying
            if name != SEARCHING:
                doing[i] = name
    decisions = collections.Counter(d for controller in sim.controllers for d in controller.decisions)
    return time_in, decisions, outcomes


def main(argv: list[str] | None = None) -> int:
    experiment = parse_experiment(__doc__.splitlines()[0], argv, 600.0)
    if experiment is None:
        return 2
    time_in, decisions, outcomes = collections.Counter(), collections.Counter(), collections.Counter()
    for index in range(experiment.replications):
        for total, counts in zip((time_in, decisions, outcomes), time_budget(experiment, index)):
            total.update(counts)
    total = sum(time_in.values())
    print(f"{'behaviour':24s} {'share of time':>13s}")
    for name, ticks in time_in.most_common():
        print(f"{name:24s} {ticks / total:13.1%}")
    print(f"\n{sum(decisions.values())} discriminations: "
          + ", ".join(f"{count} {what}" for what, count in decisions.most_common()))
    print(f"\n{sum(outcomes.values())} seeds found:")
    for outcome, count in outcomes.most_common():
        print(f"  {outcome:36s} {count:5d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
