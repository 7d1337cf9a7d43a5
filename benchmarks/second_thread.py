"""The default run with and without the second thread, timed side by side (the machine is shared and noisy).

Two copies of replication 0 of the reference setting, one sensing and deciding on a second thread while
its physics steps (``Simulation(threaded=True)``), one doing everything on one thread, are stepped in
turns of 5 simulated seconds, so that both see the same load on the machine; their trajectories are the
same, bit for bit, and the script checks it. Prints each one's wall time per simulated second, the part
of it spent in the physics' steps, the ratio, and what that makes for the 1200 s of the default run. On a
machine whose two cores slow each other down, the physics is slower beside the second thread. First it
times what a tick pays for the second thread whatever the work: handing a task that does nothing to the
sensing thread and waiting for it, through a ``ThreadPoolExecutor`` (two thread wake-ups) and through
``mjsim.handoff.HandOff``, which polls instead.

    python benchmarks/second_thread.py [--seconds 120]
"""

import argparse
import time

import numpy as np

from experiments.experiment import Experiment
from experiments.runner.replication import replication_simulation
from mjsim.handoff import GRACE_SECONDS, HandOff

TURN = 5.0  # simulated seconds each copy runs in its turn


def timed(step, totals, key):
    """``step`` that adds its wall time to ``totals[key]``."""
    def run(*args, **kwargs):
        start = time.perf_counter()
        step(*args, **kwargs)
        totals[key] += time.perf_counter() - start
    return run


class _Nothing:
    def task(self):
        pass


def hand_off(trips: int = 2000) -> dict:
    """Median and 90th percentile (s) of handing a task that does nothing to another thread and back, through
    a ``ThreadPoolExecutor`` (its thread sleeps between tasks), then through ``mjsim.handoff.HandOff`` (as
    ``Simulation`` does; its thread polls). One after the other: a thread that polls keeps its core awake,
    which makes the other way's wake-ups faster too."""
    from concurrent.futures import ThreadPoolExecutor

    nothing = _Nothing()
    times = {}
    with ThreadPoolExecutor(1) as pool:
        times["a ThreadPoolExecutor"] = _timed_trips(lambda: pool.submit(nothing.task).result(), trips)
    polled = HandOff(nothing.task)

    def through_hand_off():
        polled.start()
        polled.finish()

    times["mjsim.handoff.HandOff"] = _timed_trips(through_hand_off, trips)
    polled.close()
    return {name: (float(np.median(t)), float(np.percentile(t, 90))) for name, t in times.items()}


def _timed_trips(trip, trips: int) -> list[float]:
    trip()
    times = []
    for _ in range(trips):
        start = time.perf_counter()
        trip()
        times.append(time.perf_counter() - start)
    return times


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=120.0, help="simulated seconds for each copy")
    args = parser.parse_args()
    for way, (median, p90) in hand_off().items():
        print(f"hand-off to the second thread and back, doing nothing, through {way}: median "
              f"{median * 1e6:.0f} us, 90th percentile {p90 * 1e6:.0f} us")
    print(f"  (every tick on two threads pays one; HandOff's includes its grace of {GRACE_SECONDS * 1e6:.0f} us, "
          f"which a tick spends in its physics)")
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
