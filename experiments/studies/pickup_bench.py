"""Picking a seed out of a small cluster: how often it succeeds and how often a seed is knocked over.

One robot with the clustering controller drives at a cluster of three seeds: the one it meets first, within
12 mm of its axis, and two neighbours 17 to 23 mm from it, the first of them on its far half. The trial
ends when the robot has picked something up and turned away, or after 12 simulated seconds. Seeds lying
on their side at the end were knocked over. This isolates the pick-up from the swarm's noise: the
5-replication run alone cannot tell a 0.2 change in mean cluster size from chance. 100 trials take about
half a minute.

    python -m experiments.studies.pickup_bench [EXPERIMENT.toml] [--trials N] [--seed S]
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from controllers.clustering import SEARCHING, ClusteringController, ClusteringParameters
from experiments.loading import DEFAULT_CONTROLLER
from experiments.experiment import Experiment, ExperimentError
from mjsim import WorldConfig, build_world
from mjsim.clusters import held_up, seed_centres, seed_tilts
from mjsim.simulation import SENSING_PERIOD, Simulation

TRIAL_TIME = 12.0  # s
LYING_TILT_DEG = 45.0


@dataclass(frozen=True)
class PickupTrial:
    picked: bool  # a seed is held up at the end
    lying: int  # seeds on the floor lying on their side at the end


def pickup_trial(params: ClusteringParameters, rng: np.random.Generator) -> PickupTrial:
    """One robot, 10 cm from a cluster of three seeds laid out with ``rng``, running ``params``."""
    world = build_world(WorldConfig(arena=0.8, robots=1, seeds=3), rng)
    world.place_robot(0, -0.2, 0.0, 0.0)
    first = np.array([-0.1, rng.uniform(-0.012, 0.012)])
    world.place_seed(0, *first)
    towards = rng.uniform(-math.pi / 2, math.pi / 2)
    for seed, angle in ((1, towards), (2, towards + rng.choice([-1, 1]) * rng.uniform(1.0, 1.6))):
        gap = rng.uniform(0.017, 0.023)
        world.place_seed(seed, *(first + gap * np.array([math.cos(angle), math.sin(angle)])))
    controller = ClusteringController(np.random.default_rng(rng.integers(2**32)), params)
    sim = Simulation(world, rng, [controller], control_period=params.control_period)
    for _ in range(int(round(TRIAL_TIME / SENSING_PERIOD))):
        sim.tick()
        if controller.carrying and controller.behaviour == SEARCHING:
            break
    centres = seed_centres(world)
    on_floor = ~held_up(centres)
    lying = seed_tilts(world) > LYING_TILT_DEG
    return PickupTrial(picked=bool(np.any(~on_floor)), lying=int(np.sum(lying & on_floor)))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("experiment", nargs="?", type=Path, help="experiment file (TOML) for the controller")
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    try:
        experiment = Experiment.from_toml(args.experiment) if args.experiment else Experiment()
        if args.trials < 1:
            raise ExperimentError(f"'--trials' must be at least 1, not {args.trials}.")
    except (ExperimentError, OSError) as error:
        print(f"khepera: {error}", file=sys.stderr)
        return 2
    if experiment.controller_class != DEFAULT_CONTROLLER:
        print("khepera: the pick-up bench runs the paper's clustering controller; name no other class.",
              file=sys.stderr)
        return 2
    params = ClusteringParameters.from_arguments(**experiment.controller_arguments)
    rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(args.seed).spawn(args.trials)]
    trials = [pickup_trial(params, rng) for rng in rngs]
    picked = sum(t.picked for t in trials)
    knocked = sum(t.lying > 0 for t in trials)
    lying = sum(t.lying for t in trials)
    print(f"{args.trials} pick-ups from a cluster of 3: {picked} picked a seed up ({picked / args.trials:.2f}), "
          f"{knocked} left a seed lying ({knocked / args.trials:.2f}), {lying} seeds lying in all")
    return 0


if __name__ == "__main__":
    sys.exit(main())
