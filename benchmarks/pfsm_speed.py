"""The PFSM's speed: 1000 replications of 7 simulated days of the reference setting, recorded every hour.

The compiled kernel is loaded (and, the first time, compiled and cached) by a small run first; the timed
runs are then repeated and the best and median wall times printed, with the events simulated per second
(pick-ups and drops). Target: within 1 s on a 2-core machine (the paper: one 7-day run took about
5 minutes on a SPARCstation 20).

    python benchmarks/pfsm_speed.py [--replications 1000] [--days 7] [--repeat 5]
"""

import argparse
import time

import numpy as np

from experiments.experiment import Experiment
from experiments.runner.macro import ModelSizes, pfsm_model


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--replications", type=int, default=1000)
    parser.add_argument("--days", type=float, default=7.0)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    model = pfsm_model(Experiment(), ModelSizes.measure())
    model.simulate(60.0, 2)  # load the compiled kernel
    duration = args.days * 86400
    walls = []
    for i in range(args.repeat):
        started = time.perf_counter()
        records = model.simulate(duration, args.replications, seed=i, record_every=3600.0)
        walls.append(time.perf_counter() - started)
    events = float(np.sum(records.pickups[:, -1] + records.drops[:, -1]))
    best, median = min(walls), float(np.median(walls))
    print(f"{args.replications} replications x {args.days:g} days, recorded every hour: best {best:.3f} s, "
          f"median {median:.3f} s of wall time over {args.repeat} runs ({events / median / 1e6:.1f} million "
          f"events a second); target 1 s")
    print(f"  mean cluster size at the end {np.nanmean(records.mean_cluster_size[:, -1]):.2f}, "
          f"{events / args.replications:.0f} pick-ups and drops a replication")


if __name__ == "__main__":
    main()
