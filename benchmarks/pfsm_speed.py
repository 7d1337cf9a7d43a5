"""The PFSM's speed: 1000 replications of 7 days of the reference setting, recorded every hour, the kernel
alone and as the whole ``khepera pfsm`` command.

The compiled kernel is loaded (and, the first time, compiled and cached) by a small run first; the timed
runs are then repeated and the best and median wall times printed, with the events simulated per second
(pick-ups and drops). Then, in the same run, the whole command (``python -m experiments.cli pfsm``, a fresh
process each time, as a user types it) is run as many times into a temporary folder: its wall time from
start to exit, and the wall time its ``run.json`` records. Targets on a 2-core machine: the kernel and
``run.json`` within 1 s, the whole command within 3 s (the paper: one 7-day run took about 5 minutes on a
SPARCstation 20).

    python benchmarks/pfsm_speed.py [--replications 1000] [--days 7] [--repeat 5]
"""

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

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
    print(f"kernel: {args.replications} replications x {args.days:g} days, recorded every hour: best {best:.3f} s, "
          f"median {median:.3f} s of wall time over {args.repeat} runs ({events / median / 1e6:.1f} million "
          f"events a second); target 1 s")
    print(f"  mean cluster size at the end {np.nanmean(records.mean_cluster_size[:, -1]):.2f}, "
          f"{events / args.replications:.0f} pick-ups and drops a replication")
    whole, recorded = command_times(args.replications, duration, args.repeat)
    print(f"command: whole {min(whole):.2f} to {max(whole):.2f} s (target 3 s), run.json {min(recorded):.2f} to "
          f"{max(recorded):.2f} s (target 1 s), over {args.repeat} runs")


def command_times(replications: int, duration: float, repeat: int) -> tuple[list[float], list[float]]:
    """The whole command's wall times, and those its ``run.json`` records, over ``repeat`` fresh runs."""
    whole, recorded = [], []
    with tempfile.TemporaryDirectory() as folder:
        for i in range(repeat):
            out = Path(folder) / f"run{i}"
            started = time.perf_counter()
            subprocess.run([sys.executable, "-m", "experiments.cli", "pfsm", "--replications", str(replications),
                            "--duration", f"{duration:g}", "--record-every", "3600", "--out", str(out)],
                           check=True, stdout=subprocess.DEVNULL)
            whole.append(time.perf_counter() - started)
            recorded.append(json.loads((out / "run.json").read_text())["wall_time_s"])
    return whole, recorded


if __name__ == "__main__":
    main()
