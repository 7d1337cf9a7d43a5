"""The default run with and without the second thread, timed side by side (the machine is shared and noisy).

Two copies of replication 0 of the reference setting, one sensing and deciding on a second thread while
its physics steps (``Simulation(threaded=True)``), one doing everything on one thread, are stepped in
turns of 5 simulated seconds, so that both see the same load on the machine; their trajectories are the
same, bit for bit, and the script checks it. Prints each one's wall time per simulated second, the part
of it spent in the physics' steps, the ratio, and what that makes for the 1200 s of the default run. On a
machine whose two cores slow each other down, the physics is slower beside the second thread. First it
times what a tick pays for the second thread whatever the work: handing a task that does nothing to the
sensing thread and waiting for it (two thread wake-ups).

    python benchmarks/second_thread.py [--seconds 120]
"""

import argparse
import time

import numpy as np

from experiments.experiment import Experiment
from experiments.runner.three_d import replication_simulation

TURN = 5.0  # simulated seconds each copy runs in its turn


def timed(step, totals, key):
    """``step`` that adds its wall time to ``totals[key]``."""
    def run():
        start = time.perf_counter()
        step()
        totals[key] += time.perf_counter() - start
    return run


def hand_off(trips: int = 2000) -> tuple[float, float]:
    """Median and 90th percentile (s) of handing a task that does nothing to another thread and back."""
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(1) as other:
        other.submit(int).result()
        times = []
        for _ in range(trips):
            start = time.perf_counter()
            other.submit(int).result()
            times.append(time.perf_counter() - start)
    return float(np.median(times)), float(np.percentile(times, 90))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=120.0, help="simulated seconds for each copy")
    args = parser.parse_args()
    median, p90 = hand_off()
    print(f"hand-off to the second thread and back, doing nothing: median {median * 1e6:.0f} us, "
          f"90th percentile {p90 * 1e6:.0f} us (every tick pays one: two thread wake-ups)")
    experiment = Experiment()
    sims = {threaded: replication_simulation(experiment, 0, threaded=threaded) for threaded in (False, True)}
    wall = {threaded: 0.0 for threaded in sims}
    physics = {threaded: 0.0 for threaded in sims}
    for threaded, sim in sims.items():
        sim._step_physics = timed(sim._step_physics, physics, threaded)
    for _ in range(max(1, int(round(args.seconds / TURN)))):
        for threaded, sim in sims.items():
            start = time.perf_counter()
            sim.run(TURN)
            wall[threaded] += time.perf_counter() - start
    same = np.array_equal(sims[False].data.qpos, sims[True].data.qpos)
    simulated = sims[True].time
    for threaded, label in ((False, "one thread "), (True, "two threads")):
        per_s = wall[threaded] / simulated
        print(f"{label}: {per_s * 1000:6.1f} ms of wall time per simulated s "
              f"({physics[threaded] / simulated * 1000:.1f} ms of it in the physics' steps), "
              f"{per_s * experiment.duration:5.1f} s for the default {experiment.duration:g} s")
    print(f"speed-up {wall[False] / wall[True]:.2f}; same trajectory: {same}")
    if not same:
        raise SystemExit("the two copies diverged")


if __name__ == "__main__":
    main()
