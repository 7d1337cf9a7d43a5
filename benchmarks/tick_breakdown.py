"""Where a tick of ``khepera run`` goes: the physics, the IR read, the controllers, the runner's measuring, the
tick's copies and the runner's loop, timed around each part in one run on one thread (the machine is shared
and noisy).

Runs replication 0 of a setting (by default the reference one) as ``khepera run`` does, on the physics'
thread, with a clock around each part of every tick. Then runs a few simulated seconds more under a
counter of Python function calls (``sys.setprofile``; the built-in ones that the interpreter calls from
Python count too) to give the calls a tick and a robot-step. Prints microseconds a tick for each part,
their shares, and the counts. The clocks add about a microsecond a tick; the counter is not timed.

    python benchmarks/tick_breakdown.py [--seconds 60] [--robots 3 --seeds 20 --arena 0.8]
"""

import collections
import copy
import sys
import time

import mujoco
import numpy as np

from experiments.experiment import Experiment
from experiments.runner import replication
from mjsim.clusters import held_up, seed_centres
from mjsim.simulation import SENSING_PERIOD, Simulation
from run_vs_physics import parse, run_ticking, setting, setting_parser

PARTS = {"physics": "_step_physics", "IR read": "_hand_out_ir"}  # Simulation's methods clocked


def timed_run(experiment: Experiment) -> tuple[float, dict]:
    """Wall time of the replication after its set-up (from its first tick on), and the seconds spent in each
    part: the ``PARTS``, the controllers, the runner's watcher (``Simulation.watch``) and the whole ticks."""
    spent = collections.Counter()
    first_tick = None

    def clocked(name, method):
        def run(*args):
            started = time.perf_counter()
            method(*args)
            spent[name] += time.perf_counter() - started
        return run

    def tick(sim, real_tick):
        nonlocal first_tick
        if first_tick is None:
            first_tick = time.perf_counter()
            for controller in sim.controllers:
                controller.step = clocked("controllers", controller.step)
        clocked("tick", real_tick)(sim)

    def watch(sim, watcher):
        real_watch(sim, None if watcher is None else clocked("measuring", watcher))

    real_watch = Simulation.watch
    originals = {name: getattr(Simulation, method) for name, method in PARTS.items()}
    for name, method in originals.items():
        setattr(Simulation, PARTS[name], clocked(name, method))
    Simulation.watch = watch
    try:
        started, wall, _ = run_ticking(experiment, False, tick)
    finally:
        for name, method in originals.items():
            setattr(Simulation, PARTS[name], method)
        Simulation.watch = real_watch
    return wall - (first_tick - started), spent


def python_calls(experiment: Experiment) -> int:
    """Python function calls (and built-in calls from Python) in the whole replication, set-up excluded."""
    sim = replication.replication_simulation(experiment, 0)
    calls = 0

    def count(frame, event, arg):
        nonlocal calls
        if event in ("call", "c_call"):
            calls += 1

    real_simulation = replication.replication_simulation
    replication.replication_simulation = lambda *args, **kwargs: sim
    sys.setprofile(count)
    try:
        replication.run_replication(experiment, 0)
    finally:
        sys.setprofile(None)
        replication.replication_simulation = real_simulation
    return calls


def after_physics(experiment: Experiment, repeats: int = 2000) -> dict:
    """Median microseconds of the IR read and of the runner's per-tick reading of the seeds, back to back
    and each right after a tick's physics steps: {part: (back to back, after the physics)}."""
    sim = replication.replication_simulation(experiment, 0)
    sim.run(5.0)
    other = copy.copy(sim.data)  # stepped between the reads, so that what is read stays the same
    carried = held_up(seed_centres(sim.world))

    def read_seeds():
        bool((held_up(seed_centres(sim.world)) != carried).any())

    parts = {"IR read": lambda: sim.ir.read(sim.sensed), "the runner's reading of the seeds": read_seeds}
    medians = {}
    for name, part in parts.items():
        times = np.zeros((repeats, 2))
        for i in range(repeats):  # in turns, so that the machine's drift falls on both ways alike
            part()
            started = time.perf_counter()
            part()
            times[i, 0] = time.perf_counter() - started
            mujoco.mj_step(sim.model, other, nstep=sim.steps_per_tick)
            started = time.perf_counter()
            part()
            times[i, 1] = time.perf_counter() - started
        medians[name] = tuple(np.median(times, axis=0) * 1e6)
    return medians


def main():
    args = parse(setting_parser(__doc__.splitlines()[0], 60.0))
    replication.run_replication(Experiment(robots=1, seeds=1, duration=1), 0)  # compiled code loaded once
    wall, spent = timed_run(setting(args, duration=args.seconds))
    ticks = int(round(args.seconds / SENSING_PERIOD))
    sense = spent["IR read"] + spent["controllers"] + spent["measuring"]
    parts = {"physics (mj_step)": spent["physics"], "IR read": spent["IR read"], "controllers": spent["controllers"],
             "the runner's measuring and records": spent["measuring"],
             "the tick's copies": spent["tick"] - spent["physics"] - sense,
             "the runner's loop": wall - spent["tick"]}
    print(f"{args.robots} robots, {args.seeds} seeds, {args.arena:g} m, {args.seconds:g} simulated s on one thread: "
          f"{wall / ticks * 1e6:.0f} us a tick ({args.seconds / wall:.1f}x real time), the loop "
          f"{wall / spent['physics']:.2f} times its physics")
    for name, seconds in parts.items():
        print(f"  {name:36s} {seconds / ticks * 1e6:7.1f} us a tick  {seconds / wall * 100:5.1f} %")
    count_seconds = min(args.seconds, 10.0)
    calls = python_calls(setting(args, duration=count_seconds))
    count_ticks = int(round(count_seconds / SENSING_PERIOD))
    print(f"  Python calls: {calls / count_ticks:.0f} a tick, {calls / count_ticks / args.robots:.0f} a robot and "
          f"tick (counted over {count_seconds:g} s); GIL hand-offs: none on one thread (each mj_step call "
          f"releases and takes back the GIL uncontended)")
    for name, (alone, after) in after_physics(setting(args, duration=10.0)).items():
        print(f"  {name}: {alone:.1f} us back to back, {after:.1f} us right after a tick's physics "
              f"({after / alone:.1f} times)")


if __name__ == "__main__":
    main()
