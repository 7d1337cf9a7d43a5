"""The fidelity guard: what a change to the model, the physics or the controller must keep.

Runs the 45 replications of the reference setting the project's figures rest on (``seed = 1`` x 5, then
``seed = 11``, ``21``, ``31``, ``41`` x 10 each) through the runner into ``--out`` (so that a run stopped half
way goes on where it stopped), the discrimination test (200 trials, seed 0) and the IR response fit, and
prints each figure against its bound:

- mean cluster size at 1200 s over the 45 replications: at least 2.35, and at least 36 of 45 at 2.0 or more;
- the discrimination's correct rate: at least 0.95;
- the IR response's RMS against the real Khepera's measured median, 17-37 mm: no more than 20 counts;
- seeds knocked over in the 5 replications of ``seed = 1``: no more than 10. A seed counts as knocked over
  when, on the floor, it goes from standing (axis within 30 degrees of vertical) to lying (beyond 60) from
  one recorded pose to the next (every second; ``python -m experiments.diagnostics.topples`` watches every
  tick and says what the nearest robot was doing).

    python -m experiments.diagnostics.fidelity [--out out/fidelity] [--jobs N]

Writes ``fidelity.json`` into ``--out`` and exits non-zero when a bound is not met.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import mujoco
import numpy as np

from experiments import runner
from experiments.diagnostics.topples import LYING_DEG, STANDING_DEG, topple_step
from experiments.errors import UserError
from experiments.experiment import Experiment
from experiments.records import RunFolder, read_poses, timeseries_arrays
from experiments.reproduction.plan import PAPER
from experiments.runner.replication import replication_world
from experiments.runs import configuration_3d
from mjsim.clusters import held_up, seed_centres, seed_tilts

GROUPS = ((1, 5), (11, 10), (21, 10), (31, 10), (41, 10))  # (seed, replications)
BOUNDS = {"mean_cluster_size": 2.35, "at_least_2": 36, "discrimination": 0.95, "ir_rms": 20.0, "topples": 10}


def knocked_over(folder: RunFolder, experiment: Experiment) -> tuple[int, int]:
    """Seeds knocked over (standing to lying on the floor between recorded poses) and seeds lying at the
    end, over the folder's replications."""
    toppled = lying = 0
    for index in folder.done_replications():
        world, _, _ = replication_world(experiment, index)
        poses = read_poses(folder.replication_dir(index) / "poses.npz").qpos
        standing = None
        for qpos in poses:
            world.data.qpos[:] = qpos
            mujoco.mj_kinematics(world.model, world.data)
            tilt, held = seed_tilts(world), held_up(seed_centres(world))
            if standing is None:
                standing = tilt < STANDING_DEG
            else:
                now, standing = topple_step(standing, tilt, held)
                toppled += int(np.count_nonzero(now))
        lying += int(np.count_nonzero(tilt > LYING_DEG))
    return toppled, lying


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/fidelity"), help="output folder (default out/fidelity)")
    parser.add_argument("--jobs", type=int, default=None, help="replications at once (default: one per core)")
    args = parser.parse_args(argv)
    reference = Experiment.from_toml(PAPER / "reference.toml")
    configurations = [configuration_3d(dataclasses.replace(reference, seed=seed, replications=n),
                                       args.out / f"seed_{seed}", name=f"seed {seed}", pictures=False)
                      for seed, n in GROUPS]  # the pictures of each group are not needed here
    try:
        outcome = runner.run(configurations, jobs=args.jobs)
    except UserError as error:
        print(f"khepera: {error}", file=sys.stderr)
        return 2
    if outcome.failed or outcome.interrupted:
        print("khepera: not every replication finished; run again to go on.", file=sys.stderr)
        return 1
    finals, averages = [], []
    for c in configurations:
        times, columns = timeseries_arrays(c.folder)
        values = columns["mean_cluster_size"]
        finals += values[:, -1].tolist()
        averages += np.nanmean(values[:, (times >= 600) & (times <= 1200)], axis=1).tolist()
    finals = np.array(finals)
    toppled, lying = knocked_over(configurations[0].folder, configurations[0].experiment)
    lying_all = sum(knocked_over(c.folder, c.experiment)[1] for c in configurations)

    from experiments.studies import discrimination
    from mjsim.ir import IRParameters, Lobe, WallResponse

    trials = discrimination.run_trials(200, np.random.default_rng(0), progress=sys.stderr.isatty())
    correct = discrimination.correct_rate(trials)
    world, _, _ = replication_world(reference, 0)
    camera = world.model.camera(world.robot_prefixes[0] + "ir_2").id
    rms = WallResponse.fit(Lobe.from_camera(world.model, camera, IRParameters().lobe_sigma_deg)).rms_error

    results = {
        "replications": len(finals),
        "mean_cluster_size": float(np.nanmean(finals)), "sd": float(np.nanstd(finals, ddof=1)),
        "se": float(np.nanstd(finals, ddof=1) / np.sqrt(len(finals))),
        "at_least_2": int(np.count_nonzero(finals >= 2.0)),
        "average_600_1200": float(np.nanmean(averages)),
        "discrimination": correct, "ir_rms": rms, "topples": toppled,
        "lying_at_end_seed_1": lying, "lying_at_end_all": lying_all, "seeds_all": 20 * len(finals),
    }
    checks = {"mean_cluster_size": results["mean_cluster_size"] >= BOUNDS["mean_cluster_size"],
              "at_least_2": results["at_least_2"] >= BOUNDS["at_least_2"],
              "discrimination": correct >= BOUNDS["discrimination"], "ir_rms": rms <= BOUNDS["ir_rms"],
              "topples": toppled <= BOUNDS["topples"]}
    results["checks"] = checks
    (args.out / "fidelity.json").write_text(json.dumps(results, indent=2))
    mark = {True: "ok", False: "FAILS"}
    print(f"mean cluster size at 1200 s over {len(finals)} replications: {results['mean_cluster_size']:.2f} "
          f"(sd {results['sd']:.2f}, se {results['se']:.2f}; bound 2.35) {mark[checks['mean_cluster_size']]}")
    print(f"  at 2.0 or more: {results['at_least_2']} of {len(finals)} (bound 36) {mark[checks['at_least_2']]}; "
          f"averaged over 600-1200 s {results['average_600_1200']:.2f}")
    print(f"discrimination correct rate: {correct:.3f} (bound 0.95) {mark[checks['discrimination']]}")
    print(f"IR response RMS against the measured median, 17-37 mm: {rms:.1f} counts (bound 20) "
          f"{mark[checks['ir_rms']]}")
    print(f"seeds knocked over in the 5 replications of seed 1: {toppled} (bound 10) {mark[checks['topples']]}; "
          f"lying at the end: {lying} of 100 there, {lying_all} of {results['seeds_all']} in all")
    print(f"wrote {args.out}/fidelity.json")
    return 0 if all(checks.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
