"""The environments' steps per second against ``mjsim.Simulation`` stepping the same world alone, in one run.

For 1 robot (``KheperaEnv``) and 3 and 10 robots (``KheperaParallelEnv``), the avoidance task, one step a
20 ms control period: the environment under fixed actions, and beside it, in turns, a ``Simulation`` of the
same world ticked with the same commands, its robots read as an agent would read them (the IR, the
encoders, the arm, the fingers and the barrier). Prints the steps per second of each and the
environment's cost as a multiple of the simulation's (target: at most 1.3).

    python benchmarks/envs.py [--steps 1000] [--rounds 3]
"""

import argparse
import time

import numpy as np

from mjsim.envs import KheperaParallelEnv
from mjsim.envs.core import EnvConfig
from mjsim.envs.single import KheperaEnv

SETTINGS = ((1, 10, 0.8), (3, 20, 0.8), (10, 40, 1.13))
ACTION = np.array([8.0, 9.0, 0.0, 0.0], dtype=np.float32)


def environment(robots: int, seeds: int, arena: float, steps: int):
    """The environment of the setting, reset with seed 1: the same world every time."""
    config = EnvConfig(robots=robots, seeds=seeds, arena=arena, episode_seconds=steps * 0.02 + 1)
    env = KheperaEnv(config) if robots == 1 else KheperaParallelEnv(config)
    env.reset(seed=1)
    return env


def time_env(robots: int, seeds: int, arena: float, steps: int) -> float:
    env = environment(robots, seeds, arena, steps)
    if robots == 1:
        started = time.perf_counter()
        for _ in range(steps):
            env.step(ACTION)
    else:
        actions = {agent: ACTION for agent in env.possible_agents}
        started = time.perf_counter()
        for _ in range(steps):
            env.step(actions)
    return time.perf_counter() - started


def time_simulation(robots: int, seeds: int, arena: float, steps: int) -> float:
    sim = environment(robots, seeds, arena, steps).episode.sim  # the same world, stepped without the environment
    started = time.perf_counter()
    for _ in range(steps):
        for robot in sim.robots:
            robot.set_speed(8, 9)
        sim.tick()
        for robot in sim.robots:
            robot.proximity(), robot.encoders(), robot.arm_position(), robot.fingers_closed(), robot.object_in_gripper()
    return time.perf_counter() - started


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1000, help="steps timed in each turn")
    parser.add_argument("--rounds", type=int, default=3, help="turns of each, one after the other")
    args = parser.parse_args()
    for robots, seeds, arena in SETTINGS:
        time_env(robots, seeds, arena, 50), time_simulation(robots, seeds, arena, 50)  # compiled code loaded
        env, alone = [], []
        for _ in range(args.rounds):
            env.append(time_env(robots, seeds, arena, args.steps))
            alone.append(time_simulation(robots, seeds, arena, args.steps))
        e, s = float(np.median(env)), float(np.median(alone))
        print(f"{robots:2d} robot(s), {seeds} seeds, {arena} m: environment {args.steps / e:7.0f} steps/s, "
              f"Simulation alone {args.steps / s:7.0f} steps/s; cost ratio {e / s:.2f} "
              f"(each round: {', '.join(f'{a / b:.2f}' for a, b in zip(env, alone))})")


if __name__ == "__main__":
    main()
