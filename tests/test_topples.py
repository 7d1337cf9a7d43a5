"""The topple diagnostic: seeds knocked over, and the robot nearest to them."""

import math

import mujoco
import numpy as np

from controllers.clustering import ClusteringController
from experiments.diagnostics.topples import ToppleWatch, main
from mjsim import WorldConfig, build_world


def test_a_seed_knocked_over_is_reported_once_with_the_nearest_robot():
    world = build_world(WorldConfig(arena=0.8, robots=2, seeds=3, seed=2))
    world.place_robot(0, -0.2, 0.0, 0.0)
    world.place_robot(1, 0.2, 0.0, 0.0)
    for seed, x in enumerate((-0.1, 0.0, 0.15)):
        world.place_seed(seed, x, 0.1)
    controllers = [ClusteringController(np.random.default_rng(i)) for i in range(2)]
    controllers[1].behaviour = "picking up the seed"
    watch = ToppleWatch(world)
    assert watch.update(1.0, controllers) == []
    joint = world.model.body_jntadr[world.seed_body_ids[2]]
    adr = world.model.jnt_qposadr[joint]
    on_its_side = [0.008, math.cos(math.pi / 4), math.sin(math.pi / 4), 0, 0]
    world.data.qpos[adr + 2:adr + 7] = on_its_side
    mujoco.mj_kinematics(world.model, world.data)
    (topple,) = watch.update(2.0, controllers)
    assert (topple.seed, topple.robot, topple.behaviour) == (2, 1, "picking up the seed")
    assert not topple.lost_from_grip
    assert watch.update(3.0, controllers) == []  # still lying: not a new topple


def test_the_diagnostic_refuses_bad_input(capsys):
    assert main(["no_such_experiment.toml"]) == 2
    assert "no experiment file" in capsys.readouterr().err
    assert main(["--replications", "0"]) == 2
    assert capsys.readouterr().err.startswith("khepera: ")
