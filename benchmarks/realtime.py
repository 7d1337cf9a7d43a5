"""Real-time factors of the simulated world, measured in one run (the machine is shared and noisy).

For 3 robots and 20 seeds in the 80 cm arena and 10 robots and 40 seeds in the 113 cm arena: physics at
the world's timestep, IR at 20 ms, and a trivial controller (drive straight, turn away from what the IR
sees) on every robot, sensing and deciding as ``khepera run`` does where it has a core to spare (on a
second thread where that is faster: ``--threads auto``), or on one thread, or always on two. Beside it, the
physics alone of the very same trajectory, in turns: each turn runs ``TURN`` simulated seconds with IR and
controllers, then replays them with physics alone from a copy of the state the turn started from and the
commands it applied at each tick (``run_vs_physics.Turns``), and checks that the replay ends in the run's
state bit for bit. So the machine's load, which drifts from one second to the next, falls on both alike.
Prints both real-time factors and the ratio of the full cost to the cost of physics alone.

    python benchmarks/realtime.py [--seconds 30] [--threads auto|one|two]
"""

import argparse
import time

import numpy as np

from mjsim import WorldConfig, build_world
from mjsim.simulation import SENSING_PERIOD, Simulation
from run_vs_physics import THREADS, TURN, Turns


class Wander:
    """Straight ahead at 10 units; on the spot away from anything the front sensors see."""

    def step(self, robot, time):
        p = robot.proximity()
        if max(p[:6]) > 300:
            robot.set_speed(-5, 5) if sum(p[3:6]) > sum(p[0:3]) else robot.set_speed(5, -5)
        else:
            robot.set_speed(10, 10)


def measure(robots: int, seeds: int, arena: float, seconds: float, threaded: bool | str) -> dict:
    world = build_world(WorldConfig(arena=arena, robots=robots, seeds=seeds, seed=1))
    sim = Simulation(world, np.random.default_rng(1), [Wander() for _ in range(robots)], threaded=threaded)
    sim.run(1.0)  # let the seeds settle and go to sleep
    ticks = int(round(seconds / SENSING_PERIOD))
    per_turn = int(round(TURN / SENSING_PERIOD))
    turns, full = Turns(), 0.0
    for first in range(0, ticks, per_turn):
        turns.begin(world.data)
        started = time.perf_counter()
        for _ in range(min(per_turn, ticks - first)):
            sim.tick()
            turns.ticked(world.data)
        full += time.perf_counter() - started
        turns.replay(world.model, world.data)
    if not turns.same:
        raise SystemExit(f"{robots} robots: a replay left the trajectory of the run")
    physics = turns.physics
    return {"full": seconds / full, "physics": seconds / physics, "ratio": full / physics,
            "warnings": sim.warnings(), "timestep": world.model.opt.timestep}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=30.0, help="simulated seconds per world")
    parser.add_argument("--threads", choices=list(THREADS), default="auto",
                        help="sense and decide where faster (default), on the physics' thread, or on a second one")
    args = parser.parse_args()
    if not args.seconds > 0:
        parser.error("--seconds must be positive")
    for robots, seeds, arena, target in ((3, 20, 0.8, 100), (10, 40, 1.13, 30)):
        r = measure(robots, seeds, arena, args.seconds, threaded=THREADS[args.threads])
        print(f"{robots:2d} robots, {seeds} seeds, {arena} m arena, {r['timestep'] * 1000:g} ms steps: "
              f"{r['full']:6.1f}x real time with IR and controllers (target {target}x), "
              f"{r['physics']:6.1f}x physics alone on the same trajectory, cost ratio full/physics "
              f"{r['ratio']:.2f}, MuJoCo warnings: {r['warnings'] or 'none'}")


if __name__ == "__main__":
    main()
