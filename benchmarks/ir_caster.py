"""The IR caster against mj_multiRay on the same states, timed in one run (the machine is shared and noisy).

Runs a setting (by default the reference one) for a while, then, at each of a number of states, casts
every sensor's rays with ``mjsim.raycast`` (one call) and with ``mujoco.mj_multiRay`` (one call per sensor,
as the IR model did before), and prints the time per tick of each and their ratio. Each state is half a simulated second
after the last, so the caster runs on fresh states as it does in a run, not on one it has just cast.

    python benchmarks/ir_caster.py [--states 200] [--robots 3 --seeds 20 --arena 0.8]
"""

import time

import mujoco
import numpy as np

from experiments.runner.replication import replication_simulation
from mjsim.ir import MAX_RANGE, RAY_GROUPS
from run_vs_physics import parse, setting, setting_parser


def main():
    parser = setting_parser(__doc__.splitlines()[0])
    parser.add_argument("--states", type=int, default=200, help="world states to time the casts at")
    args = parse(parser)
    if args.states < 1:
        parser.error("--states must be at least 1")
    sim = replication_simulation(setting(args), 0)
    model, data, ir = sim.model, sim.data, sim.ir
    n_rays = ir.hit_geom.shape[1]
    geomid, dist, normal = np.zeros(n_rays, np.int32), np.zeros(n_rays), np.zeros(3 * n_rays)
    roots = np.repeat(sim.world.robot_body_ids, 8)
    ir.cast()  # the compiled code loaded before timing
    kernel = multiray = 0.0
    for _ in range(args.states):
        sim.run(0.5)
        start = time.perf_counter()
        ir.cast()
        kernel += time.perf_counter() - start
        start = time.perf_counter()
        for s, cam in enumerate(ir._sensor_cams):
            mujoco.mj_multiRay(model, data, data.cam_xpos[cam], ir.hit_direction[s].reshape(-1), RAY_GROUPS, 1,
                               int(roots[s]), geomid, dist, normal, n_rays, MAX_RANGE)
        multiray += time.perf_counter() - start
    print(f"{len(roots)} sensors x {n_rays} rays: compiled caster {kernel / args.states * 1e6:.0f} us a tick, "
          f"mj_multiRay {multiray / args.states * 1e6:.0f} us a tick, ratio {multiray / kernel:.1f}")


if __name__ == "__main__":
    main()
