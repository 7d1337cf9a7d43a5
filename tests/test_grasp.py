"""A seed picked up, carried and put down by the fingers, in contact dynamics only."""

import math

import numpy as np
import pytest

from conftest import warnings_of
from experiments.studies.grip_creep import creep, grip_a_seed, main, seed_in_grip
from mjsim.clusters import seed_tilts


@pytest.mark.parametrize("heading", [0.0, 1.2])
def test_pick_up_carry_and_put_down_a_seed(rng, heading):
    x0, y0 = -0.3, -0.1
    world, sim = grip_a_seed(rng, x0, y0, heading)
    assert world.model.neq == 0  # nothing but contact can hold the seed
    robot = sim.robots[0]
    seed_body = world.seed_body_ids[0]
    assert world.data.xpos[seed_body][2] > 0.010  # lifted at least 10 mm off the floor

    start = world.robot_poses()[0]
    lowest = math.inf
    path = 0.0
    last = start[:2]
    for left, right, duration in ((10, 10, 1.0), (10, 6, 1.0), (10, 10, 1.0)):
        robot.set_speed(left, right)
        for _ in range(int(duration / 0.02)):
            sim.tick()
            lowest = min(lowest, world.data.xpos[seed_body][2])
            here = world.robot_poses()[0][:2]
            path += np.linalg.norm(here - last)
            last = here
    assert path >= 0.20
    assert lowest > 0.010  # carried all the way
    assert abs(world.robot_poses()[0][2] - start[2]) > math.radians(20)  # it turned

    robot.set_speed(0, 0)
    sim.run(0.3)
    robot.set_arm_position(255)
    sim.run(1.0)
    robot.set_fingers(False)
    sim.run(0.5)
    put_down = world.data.xpos[seed_body][:2].copy()
    robot.set_speed(-5, -5)
    sim.run(1.0)
    robot.set_speed(0, 0)
    robot.set_arm_position(180)
    sim.run(1.0)
    assert world.data.xpos[seed_body][2] == pytest.approx(0.0, abs=0.001)  # on the floor
    assert seed_tilts(world)[0] < 5  # upright
    assert np.linalg.norm(world.data.xpos[seed_body][:2] - put_down) < 0.01  # where it was put
    robot_xy = world.robot_poses()[0][:2]
    assert np.linalg.norm(robot_xy - np.array([x0, y0])) > 0.1
    assert warnings_of(world.data) == {}


def test_a_held_seed_does_not_creep_out_of_the_fingers(rng):
    """Soft contacts let a gripped object creep under a steady load; the grip must stop that."""
    world, sim = grip_a_seed(rng, 0.0, 0.0, 0.0, lift_time=1.5)
    held = world.data.xpos[world.seed_body_ids[0]][2]
    assert held > 0.03
    sim.run(30.0)
    assert held - world.data.xpos[world.seed_body_ids[0]][2] < 0.0005  # under 0.5 mm in 30 s (2 mm at impratio 10)


@pytest.mark.xfail(strict=True, reason="known defect: while the robot turns, a carried seed creeps out of the "
                   "pads, away from the turning centre, at a rate that grows with the square of the turn rate; "
                   "the pads' contact damping slows it (2.4 mm here), friction, impratio and noslip do not "
                   "(see models/README.md)")
def test_a_carried_seed_stays_put_in_the_fingers_while_the_robot_wobbles(rng):
    """Discrimination's wobble while carrying: 60 half-turns at 4 units, every other one then 0.5 s at 10."""
    world, sim = grip_a_seed(rng, 0.0, 0.0, 0.0, lift_time=1.5, centre_mm=5.0)
    start = seed_in_grip(world)
    robot = sim.robots[0]
    for i in range(60):
        robot.set_speed(*((4, -4) if i % 2 else (-4, 4)))
        sim.run(0.5)
        if i % 2:
            robot.set_speed(10, 10)
            sim.run(0.5)
    assert np.linalg.norm(seed_in_grip(world) - start) < 0.002  # under 2 mm in 45 s


def test_the_creep_gauge_finds_the_turning_creep_and_its_damping():
    still = np.linalg.norm(creep("still", seconds=3.0))
    turning = creep("turning at 8", seconds=3.0)
    assert still < 0.0002
    assert np.linalg.norm(turning) > 5 * still
    assert turning[0] > 0 and turning[2] < 0  # forward and down, away from the turning centre
    less_damped = creep("turning at 8", seconds=3.0, pad_damping=200.0)
    assert np.linalg.norm(less_damped) > 1.5 * np.linalg.norm(turning)


def test_the_creep_gauge_refuses_bad_input(capsys):
    assert main(["--seconds", "0"]) == 2
    assert "positive" in capsys.readouterr().err
    with pytest.raises(ValueError, match="unknown motion"):
        creep("flying")
