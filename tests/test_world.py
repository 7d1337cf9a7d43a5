"""World building: reproducible random layouts that overlap nothing, and clear refusals."""

import itertools
import math

import mujoco
import numpy as np
import pytest

from mjsim import WorldConfig, WorldError, assets, build_world
from mjsim.khepera import barrier_reading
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


def test_the_barrier_cast_on_reading_is_what_the_mjcf_rangefinder_reads():
    """The world deletes the gripper's rangefinder; ``barrier_reading`` casts its ray instead, bit for bit."""
    model = mujoco.MjModel.from_xml_path(str(assets.MODELS_DIR / "scene.xml"))
    data = mujoco.MjData(model)
    site, sensor = model.site("gripper_barrier").id, model.sensor("gripper_barrier").id
    seed = model.body("seed_0").pos
    rng = np.random.default_rng(4)
    readings = []
    for _ in range(300):  # the robot about seed_0, its arm near the floor, its fingers anywhere
        x, y, heading = seed[0] - 0.045 + rng.uniform(-0.02, 0.02), seed[1] + rng.uniform(-0.02, 0.02), \
            rng.uniform(-0.6, 0.6)
        data.qpos[:7] = [x, y, 0.0, math.cos(heading / 2), 0.0, 0.0, math.sin(heading / 2)]
        data.qpos[model.joint("arm_lift").qposadr[0]] = rng.uniform(0.0, 0.3)
        for finger in ("left_finger", "right_finger"):
            data.qpos[model.joint(finger).qposadr[0]] = rng.uniform(*model.joint(finger).range)
        mujoco.mj_forward(model, data)
        reading = barrier_reading(model, data, site)
        assert reading == data.sensordata[model.sensor_adr[sensor]]
        readings.append(reading)
    gaps = np.array(readings)
    assert (gaps < 0.008).sum() > 10 and (gaps > 0.02).sum() > 10, "the seed cut the beam in some poses, not all"
