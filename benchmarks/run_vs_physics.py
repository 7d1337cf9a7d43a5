"""The default ``khepera run`` against the physics of the same trajectory, timed in one run (the machine is
shared and noisy).

Runs replication 0 of an experiment (default: the reference setting) as ``khepera run`` does, IR, the
clustering controller, the encounter log and the records included, on one thread, on two, or as
``khepera run`` does on this machine (``--threads auto``: a second thread where it is faster), and records
the commands applied at every tick. Then replays that trajectory with physics alone
(``mj_step`` from a copy of the start state, with the recorded commands) and checks that it ends in the
same state, bit for bit. It times them in the order full, physics, physics, full, so that a drift in the
machine's speed falls on both alike. Prints the wall time of each, their ratio, the real-time factors,
and what they make for the default run's 1200 s.

    python benchmarks/run_vs_physics.py [--seconds 120] [--robots 3 --seeds 20 --arena 0.8] [--threads one|two|auto]
"""

import argparse
import copy
import time

import mujoco
import numpy as np

from experiments.experiment import Experiment
from experiments.runner import three_d


THREADS = {"one": False, "two": True, "auto": "auto"}  # mjsim.Simulation's ``threaded``


def run_full(experiment: Experiment, threaded: bool | str):
    """The replication as ``khepera run`` runs it: (wall time, result, start state, commands of each tick)."""
    recorded, starts = [], []
    real_tick = three_d.Simulation.tick

    def tick(sim):
        if not starts:
            starts.append(copy.copy(sim.data))
        real_tick(sim)
        recorded.append(sim.data.ctrl.copy())

    three_d.Simulation.tick = tick
    try:
        started = time.perf_counter()
        result = three_d.run_replication(experiment, 0, keep_world=True, threaded=threaded)
        wall = time.perf_counter() - started
    finally:
        three_d.Simulation.tick = real_tick
    return wall, result, starts[0], recorded


def replay(model, start, recorded, pool: int = 0) -> tuple[float, np.ndarray]:
    """Physics alone from a copy of ``start`` with the recorded commands, on MuJoCo's own thread pool of
    ``pool`` workers if any (``mujoco.mju_threadpool``): (wall time, final qpos)."""
    data = copy.copy(start)
    if pool:
        mujoco.mju_threadpool(data, pool)
    steps = int(round(three_d.SENSING_PERIOD / model.opt.timestep))
    flags = model.opt.disableflags
    started = time.perf_counter()
    for ctrl in recorded:  # as mjsim.Simulation steps a tick: MuJoCo's sensors on its last step only
        data.ctrl[:] = ctrl
        model.opt.disableflags = flags | int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
        mujoco.mj_step(model, data, nstep=steps - 1)
        model.opt.disableflags = flags
        mujoco.mj_step(model, data)
    return time.perf_counter() - started, data.qpos.copy()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=120.0, help="simulated seconds timed")
    parser.add_argument("--robots", type=int, default=3)
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--arena", type=float, default=0.8)
    parser.add_argument("--threads", choices=list(THREADS), default="one",
                        help="sense and decide on the physics' thread, on a second one, or where faster (default one)")
    args = parser.parse_args()
    threaded = THREADS[args.threads]
    experiment = Experiment(robots=args.robots, seeds=args.seeds, arena=args.arena, duration=args.seconds)
    run_full(Experiment(robots=1, seeds=1, duration=1), threaded)  # compiled code loaded once
    # full, physics, physics, full: a drift in the machine's speed falls on both alike
    full_a, result, start, recorded = run_full(experiment, threaded)
    model = result.world.model
    physics_a, qpos = replay(model, start, recorded)
    physics_b, _ = replay(model, start, recorded)
    full_b, _, _, _ = run_full(experiment, threaded)
    full, physics = (full_a + full_b) / 2, (physics_a + physics_b) / 2
    same = np.array_equal(qpos, result.world.data.qpos)
    scale = 1200.0 / args.seconds
    print(f"{args.robots} robots, {args.seeds} seeds, {args.arena} m, {args.seconds:g} simulated s, "
          f"threads: {args.threads}:")
    print(f"  khepera run's loop {full:6.2f} s ({full_a:.2f}, {full_b:.2f}): {args.seconds / full:6.1f}x real time, "
          f"{full * scale:5.1f} s for 1200 s")
    print(f"  physics alone      {physics:6.2f} s ({physics_a:.2f}, {physics_b:.2f}): "
          f"{args.seconds / physics:6.1f}x real time, {physics * scale:5.1f} s for 1200 s")
    print(f"  cost ratio full/physics {full / physics:.2f}; same trajectory: {same}")
    if not same:
        raise SystemExit("the replay diverged from the run")


if __name__ == "__main__":
    main()
