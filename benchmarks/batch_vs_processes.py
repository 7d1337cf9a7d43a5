"""Two replications' physics in one process on ``mujoco.batch`` against one process each, timed in one run.

Records the commands of replications 0 and 1 of the reference setting (the clustering controller, one
thread), then replays both trajectories with physics alone three ways, each from the recorded start states:
one after the other in this process (the cost of the work), in two processes at once (what the runner does
on a 2-core machine), and as one ``mujoco.batch.Batch`` of 2 simulations on 2 threads (MuJoCo's own pool,
the GIL released, each simulation on its own world's model). Prints the wall times and ratios.

Only the physics can run on MuJoCo's pool: each tick's IR, controllers and records are Python, which holds
the GIL, so in one process they would run one world after the other, while two processes run them at once.

    python benchmarks/batch_vs_processes.py [--seconds 60]
"""

import argparse
import multiprocessing
import time

import mujoco
import mujoco.batch
import numpy as np

from experiments.experiment import Experiment
from experiments.runner import replication

INTEGRATION = mujoco.mjtState.mjSTATE_INTEGRATION


def record(index: int, seconds: float):
    """(start state, commands of every tick) of replication ``index``."""
    sim = replication.replication_simulation(Experiment(duration=seconds), index)
    model, data = sim.model, sim.data
    start = np.empty(mujoco.mj_stateSize(model, INTEGRATION))
    mujoco.mj_getState(model, data, start, INTEGRATION)
    commands = []
    for _ in range(int(round(seconds / replication.SENSING_PERIOD))):
        sim.tick()
        commands.append(data.ctrl.copy())
    return start, np.array(commands)


def world_model(index: int) -> mujoco.MjModel:
    return replication.replication_world(Experiment(), index)[0].model


def replay(index: int, start: np.ndarray, commands: np.ndarray) -> float:
    model = world_model(index)
    data = mujoco.MjData(model)
    mujoco.mj_setState(model, data, start, INTEGRATION)
    steps = int(round(replication.SENSING_PERIOD / model.opt.timestep))
    began = time.perf_counter()
    for ctrl in commands:
        data.ctrl[:] = ctrl
        mujoco.mj_step(model, data, nstep=steps)
    return time.perf_counter() - began


def _replay_job(args):
    return replay(*args)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0, help="simulated seconds per replication")
    args = parser.parse_args()
    recorded = [record(i, args.seconds) for i in (0, 1)]

    serial = sum(replay(i, *recorded[i]) for i in (0, 1))

    context = multiprocessing.get_context("spawn")
    with context.Pool(2) as pool:
        pool.map(_replay_job, [(0, recorded[0][0], recorded[0][1][:10])] * 2)  # start both workers
        began = time.perf_counter()
        pool.map(_replay_job, [(i, *recorded[i]) for i in (0, 1)])
        processes = time.perf_counter() - began

    models = [world_model(i) for i in (0, 1)]
    batch = mujoco.batch.Batch(models[0], nsim=2, nthread=2, persistent=True)
    batch.set_models(models)
    batch.state[:] = np.array([recorded[i][0] for i in (0, 1)])
    ctrl = batch.bind("ctrl")
    steps = int(round(replication.SENSING_PERIOD / models[0].opt.timestep))
    began = time.perf_counter()
    for tick in range(len(recorded[0][1])):
        ctrl[0], ctrl[1] = recorded[0][1][tick], recorded[1][1][tick]
        batch.step(nstep=steps)
    batched = time.perf_counter() - began

    simulated = 2 * args.seconds
    print(f"physics of 2 reference replications x {args.seconds:g} s, replayed from their recorded commands:")
    for label, wall in (("one after the other, one process", serial), ("two processes at once", processes),
                        ("mujoco.batch, 2 simulations on 2 threads", batched)):
        print(f"  {label:42s} {wall:6.2f} s ({simulated / wall:6.1f}x real time)")
    print(f"  batch against two processes: {processes / batched:.2f} times as fast")


if __name__ == "__main__":
    main()
