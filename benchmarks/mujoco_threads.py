"""MuJoCo's own thread pool on one world's step (``mujoco.mju_threadpool``), against no pool, in turns.

A replication of the chosen setting runs 30 simulated seconds with its controllers; then the physics of
the next ``--seconds`` is replayed from that state with the recorded commands, twice per round, once on a
data without a pool and once on a data with a pool of ``--threads`` workers, which spreads a step's
collision and constraint islands over them. Both replays must end in the same state, bit for bit; the
script checks it. Prints the cost of a step each way in every round and the ratio of the medians.

    python benchmarks/mujoco_threads.py [--robots 3 --seeds 20 --arena 0.8] [--seconds 10] [--threads 2]
"""

import argparse
import time

import mujoco
import numpy as np

from experiments.experiment import Experiment
from experiments.runner.three_d import replication_simulation
from mjsim.simulation import SENSING_PERIOD

ROUNDS = 4


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=3)
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--arena", type=float, default=0.8)
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated seconds replayed each time")
    parser.add_argument("--threads", type=int, default=2, help="workers in the pool")
    args = parser.parse_args()
    if not (args.seconds > 0 and args.threads >= 1):
        parser.error("--seconds must be positive and --threads at least 1")
    sim = replication_simulation(Experiment(robots=args.robots, seeds=args.seeds, arena=args.arena), 0)
    sim.run(30.0)
    model = sim.model
    kind = mujoco.mjtState.mjSTATE_FULLPHYSICS
    start = np.empty(mujoco.mj_stateSize(model, kind))
    mujoco.mj_getState(model, sim.data, start, kind)
    commands = []
    for _ in range(int(round(args.seconds / SENSING_PERIOD))):
        sim.tick()
        commands.append(sim.data.ctrl.copy())
    plain, pooled = mujoco.MjData(model), mujoco.MjData(model)
    mujoco.mju_threadpool(pooled, args.threads)
    cost = {"no pool": [], f"pool of {args.threads}": []}
    ends = {}
    for _ in range(ROUNDS):
        for (name, data) in zip(cost, (plain, pooled)):
            mujoco.mj_setState(model, data, start, kind)
            mujoco.mj_forward(model, data)
            began = time.perf_counter()
            for ctrl in commands:
                data.ctrl[:] = ctrl
                mujoco.mj_step(model, data, nstep=sim.steps_per_tick)
            cost[name].append((time.perf_counter() - began) / (len(commands) * sim.steps_per_tick))
            ends[name] = data.qpos.copy()
    same = np.array_equal(*ends.values())
    print(f"{args.robots} robots, {args.seeds} seeds, {args.arena:g} m, {args.seconds:g} s replayed {ROUNDS} times "
          f"each way; the same end state: {same}")
    for name, times in cost.items():
        print(f"  {name:10s} " + ", ".join(f"{t * 1e6:.1f}" for t in times) + " us a step")
    ratio = np.median(cost[f"pool of {args.threads}"]) / np.median(cost["no pool"])
    print(f"pool / no pool (medians): {ratio:.2f}")
    if not same:
        raise SystemExit("the two replays ended in different states")


if __name__ == "__main__":
    main()
