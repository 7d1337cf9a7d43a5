"""Where a tick of ``khepera run`` goes on two threads, beside the physics alone of the same trajectory, timed
in one run (the machine is shared and noisy).

Runs replication 0 of a setting (by default the reference one) as ``khepera run`` does, always on two
threads, paused every 2 simulated seconds to replay that turn with physics alone as ``run_vs_physics.py``
does, each replayed tick clocked. Every tick is clocked at its start, when it hands the sensing over, when
its physics ends, when the sensing is seen done and at its end; the sensing thread's work at its start and
end. Prints, in microseconds a tick, what the physics' thread spends before the hand-over (the tick's
copies of the world), in the physics beside the sensing against the physics alone, waiting for the sensing
and after it, and between ticks in the runner; and how often the sensing outlasts the physics. The clocks
add about a microsecond a tick.

    python benchmarks/two_threads.py [--seconds 240] [--robots 3 --seeds 20 --arena 0.8]
"""

import time

import numpy as np

from experiments.experiment import Experiment
from mjsim import handoff
from mjsim.simulation import SENSING_PERIOD, Simulation
from run_vs_physics import Turns, parse, run_full, run_in_turns, setting, setting_parser

# the clocks of a tick, in the order they are read
CLOCKS = ("start", "handed", "sensing began", "sensing ended", "physics ended", "seen done", "end")


def clocked_run(experiment: Experiment) -> tuple[dict, np.ndarray, np.ndarray]:
    """The replication on two threads in turns with its physics alone: (``run_in_turns``'s result, the
    clocks of every tick (ticks, ``CLOCKS``) in seconds from the tick's start, the replayed ticks' times)."""
    rows, now, clock = [], {}, time.perf_counter

    def wrap(cls, name, before=None, after=None):
        method = getattr(cls, name)

        def run(self, *args):
            if before:
                now[before] = clock()
            method(self, *args)
            if after:
                now[after] = clock()
        return method, run

    patches = [(handoff.HandOff, "start", None, "handed"),
               (handoff.HandOff, "finish", "physics ended", "seen done"),
               (Simulation, "_sense_and_decide", "sensing began", "sensing ended")]
    originals = []
    for cls, name, before, after in patches:
        method, run = wrap(cls, name, before, after)
        originals.append((cls, name, method))
        setattr(cls, name, run)
    real_tick = Simulation.tick

    def tick(sim):
        now.clear()
        now["start"] = clock()
        real_tick(sim)
        now["end"] = clock()
        rows.append([now[c] for c in CLOCKS])

    Simulation.tick = tick
    alone = []
    try:
        result = run_in_turns(experiment, True, turns=Turns(tick_times=alone))
    finally:
        Simulation.tick = real_tick
        for cls, name, method in originals:
            setattr(cls, name, method)
    clocks = np.array(rows)
    return result, clocks - clocks[:, :1], np.array(alone)


def main():
    args = parse(setting_parser(__doc__.splitlines()[0], 240.0))
    if not handoff.available():
        raise SystemExit("no second thread on this machine (mjsim.handoff.available() is False)")
    run_full(Experiment(robots=1, seeds=1, duration=1), True)  # compiled code loaded once
    result, clocks, alone = clocked_run(setting(args, duration=args.seconds))
    if not result["same"]:
        raise SystemExit("a replay diverged from the run")
    us = clocks * 1e6
    at = {c: us[:, i] for i, c in enumerate(CLOCKS)}
    ticks = len(us)
    loop, physics_alone = result["full"] / ticks * 1e6, alone.mean() * 1e6
    physics = at["physics ended"] - at["handed"]
    waited = at["seen done"] - at["physics ended"]
    outlasted = at["sensing ended"] > at["physics ended"]
    print(f"{args.robots} robots, {args.seeds} seeds, {args.arena} m, {ticks * SENSING_PERIOD:g} simulated s on two "
          f"threads, in turns of 2 s with the physics alone:")
    print(f"  a tick of the loop {loop:.0f} us, of the physics alone {physics_alone:.0f} (means): ratio "
          f"{loop / physics_alone:.2f}")
    print(f"  the physics' thread, means a tick: before the hand-over {at['handed'].mean():.1f} (the tick's copies), "
          f"the physics {physics.mean():.1f}, waiting for the sensing {waited.mean():.1f}, after it "
          f"{(at['end'] - at['seen done']).mean():.1f}; the runner between ticks {loop - at['end'].mean():.1f}")
    print(f"  the physics beside the sensing against alone: median {np.median(physics):.0f} against "
          f"{np.median(alone) * 1e6:.0f}, mean {physics.mean():.0f} against {physics_alone:.0f} "
          f"({physics.mean() / physics_alone:.2f} times)")
    print(f"  the sensing thread: begins {np.median(at['sensing began'] - at['handed']):.0f} us after the hand-over "
          f"and works {np.median(at['sensing ended'] - at['sensing began']):.0f} (medians); it outlasts the physics in "
          f"{outlasted.mean() * 100:.1f} % of ticks, which then wait {waited[outlasted].mean():.0f} us for it "
          f"(mean), {waited[outlasted].sum() / ticks:.1f} us a tick of all")


if __name__ == "__main__":
    main()
