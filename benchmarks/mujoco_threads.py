"""MuJoCo's own thread pool on one world's step (``mujoco.mju_threadpool``), against no pool, in turns.

Records replication 0 of the chosen setting as ``khepera run`` runs it (``run_vs_physics.run_full``, one
thread), then replays its physics from the start state with the recorded commands (``run_vs_physics.replay``)
``ROUNDS`` times each way: once without a pool and once with a pool of ``--threads`` workers, which spreads
a step's collision and constraint islands over them. Every replay must end in the run's state, bit for
bit; the script checks it. Prints the cost of a step each way in every round and the ratio of the medians.

    python benchmarks/mujoco_threads.py [--robots 3 --seeds 20 --arena 0.8] [--seconds 10] [--threads 2]
"""


import numpy as np

from mjsim.simulation import SENSING_PERIOD
from run_vs_physics import parse, replay, run_full, setting, setting_parser

ROUNDS = 4


def main():
    parser = setting_parser(__doc__.splitlines()[0], 10.0)
    parser.add_argument("--threads", type=int, default=2, help="workers in the pool")
    args = parse(parser)
    if args.threads < 1:
        parser.error("--threads must be at least 1")
    experiment = setting(args, duration=args.seconds)
    _, result, start, recorded = run_full(experiment, threaded=False)
    model = result.world.model
    steps = len(recorded) * round(SENSING_PERIOD / model.opt.timestep)
    ways = {"no pool": 0, f"pool of {args.threads}": args.threads}
    cost = {name: [] for name in ways}
    same = True
    for _ in range(ROUNDS):
        for name, pool in ways.items():
            wall, qpos = replay(model, start, recorded, pool)
            cost[name].append(wall / steps)
            same &= np.array_equal(qpos, result.world.data.qpos)
    print(f"{args.robots} robots, {args.seeds} seeds, {args.arena:g} m, {args.seconds:g} s replayed {ROUNDS} times "
          f"each way; every replay ends in the run's state: {same}")
    for name, times in cost.items():
        print(f"  {name:10s} " + ", ".join(f"{t * 1e6:.1f}" for t in times) + " us a step")
    ratio = np.median(cost[f"pool of {args.threads}"]) / np.median(cost["no pool"])
    print(f"pool / no pool (medians): {ratio:.2f}")
    if not same:
        raise SystemExit("a replay diverged from the run")


if __name__ == "__main__":
    main()
