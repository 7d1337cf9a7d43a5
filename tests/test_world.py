"""World building: reproducible random layouts that overlap nothing, and clear refusals."""

import itertools
import math

import numpy as np
import pytest

from mjsim import WorldConfig, WorldError, build_world
from mjsim.world import ROBOT_CLEARANCE


def layout(world):
    return np.concatenate([world.robot_poses().ravel(), world.seed_positions().ravel()])


def test_same_seed_same_world_and_another_seed_another():
    a = build_world(WorldConfig(robots=3, seeds=20, seed=7))
    b = build_world(WorldConfig(robots=3, seeds=20, seed=7))
    c = build_world(WorldConfig(robots=3, seeds=20, seed=8))
    assert np.array_equal(layout(a), layout(b))
    assert not np.allclose(layout(a), layout(c))


@pytest.mark.parametrize("robots,seeds,arena", [(3, 20, 0.8), (10, 40, 1.13), (1, 0, 0.3)])
def test_nothing_overlaps_and_everything_keeps_clear_of_the_walls(robots, seeds, arena):
    world = build_world(WorldConfig(arena=arena, robots=robots, seeds=seeds, seed=1))
    half = arena / 2
    robots_xy = world.robot_poses()[:, :2]
    seeds_xy = world.seed_positions()[:, :2]
    assert np.all(np.abs(robots_xy) <= half - ROBOT_CLEARANCE)
    assert np.all(np.abs(seeds_xy) <= half - world.seed_radius)
    for p, q in itertools.combinations(robots_xy, 2):
        assert math.dist(p, q) >= 2 * ROBOT_CLEARANCE
    for p, q in itertools.combinations(seeds_xy, 2):
        assert math.dist(p, q) >= 2 * world.seed_radius
    for p in robots_xy:
        for q in seeds_xy:
            assert math.dist(p, q) >= ROBOT_CLEARANCE + world.seed_radius
    assert np.allclose(world.seed_positions()[:, 2], 0.0)


def test_robots_face_random_headings():
    headings = build_world(WorldConfig(robots=10, seeds=0, arena=1.13, seed=3)).robot_poses()[:, 2]
    assert np.std(headings) > 0.5


@pytest.mark.parametrize("config,words", [
    (WorldConfig(robots=0), "at least one robot"),
    (WorldConfig(robots=-2), "at least one robot"),
    (WorldConfig(seeds=-1), "cannot be negative"),
    (WorldConfig(seeds=2000), "no room"),
    (WorldConfig(robots=40, arena=0.3), "no room"),
    (WorldConfig(arena=0.05), "smaller than a robot"),
    (WorldConfig(robots=2.5), "whole number"),
    (WorldConfig(arena=float("nan")), "number of metres"),
])
def test_impossible_requests_end_with_one_sentence(config, words):
    with pytest.raises(WorldError, match=words) as error:
        build_world(config)
    message = str(error.value)
    assert message.endswith(".") and "\n" not in message


def test_a_seed_knocked_over_stops_rolling():
    """Rolling friction: a lying seed set rolling at 0.15 m/s comes to rest within 15 cm."""
    import mujoco

    world = build_world(WorldConfig(arena=0.8, robots=1, seeds=1, seed=3))
    model, data = world.model, world.data
    world.place_robot(0, 0.3, 0.3, 0.0)
    joint = model.body_jntadr[world.seed_body_ids[0]]
    qpos, qvel = model.jnt_qposadr[joint], model.jnt_dofadr[joint]
    radius = world.seed_radius
    data.qpos[qpos:qpos + 3] = [-0.2, 0.0, radius]
    data.qpos[qpos + 3:qpos + 7] = [math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0]  # axis along y
    # rolling along x without slipping: world angular velocity v / r about y, which is local -z
    data.qvel[qvel:qvel + 6] = [0.15, 0.0, 0.0, 0.0, 0.0, -0.15 / radius]
    mujoco.mj_forward(model, data)
    mujoco.mj_step(model, data, nstep=int(3.0 / model.opt.timestep))
    assert np.linalg.norm(data.qvel[qvel:qvel + 3]) < 1e-3
    assert 0.01 < data.qpos[qpos] + 0.2 < 0.15
