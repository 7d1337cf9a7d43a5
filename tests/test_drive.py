"""Driving through the Khepera-units interface: speed, turning rate and odometry."""

import math

import numpy as np
import pytest

from conftest import warnings_of
from mjsim import WorldConfig, build_world
from mjsim.simulation import Simulation


@pytest.fixture
def lone_robot(rng):
    world = build_world(WorldConfig(arena=1.2, robots=1, seeds=0), rng)
    world.place_robot(0, -0.4, 0.0, 0.0)
    return world, Simulation(world, rng)


def test_ten_units_drive_straight_at_80_mm_per_s(lone_robot):
    world, sim = lone_robot
    robot = sim.robots[0]
    robot.set_speed(10, 10)
    sim.run(1.0)  # get up to speed
    start = world.robot_poses()[0]
    sim.run(4.0)
    end = world.robot_poses()[0]
    speed = math.hypot(*(end[:2] - start[:2])) / 4.0
    assert speed * 1000 == pytest.approx(80, abs=4)
    assert abs(end[1] - start[1]) < 0.002  # straight
    assert abs(end[2] - start[2]) < math.radians(1)
    assert warnings_of(world.data) == {}


def test_opposite_wheels_turn_in_place_at_the_predicted_rate(lone_robot):
    world, sim = lone_robot
    robot = sim.robots[0]
    robot.set_speed(5, -5)
    sim.run(1.0)
    start = world.robot_poses()[0]
    headings = []
    for _ in range(150):
        sim.tick()
        headings.append(world.robot_poses()[0][2])
    turned = np.unwrap(np.array([start[2], *headings]))
    rate = (turned[0] - turned[-1]) / 3.0  # clockwise
    wheel_speed = 5 * 100 / 12 / 1000  # m/s
    separation = 0.053
    assert rate == pytest.approx(2 * wheel_speed / separation, rel=0.05)
    assert math.hypot(*(world.robot_poses()[0][:2] - start[:2])) < 0.003  # in place


def test_encoders_count_the_distance_travelled(lone_robot):
    world, sim = lone_robot
    robot = sim.robots[0]
    start_pose, start_counts = world.robot_poses()[0], np.array(robot.encoders())
    robot.set_speed(12, 12)
    sim.run(3.0)
    robot.set_speed(0, 0)
    sim.run(0.5)
    travelled = math.hypot(*(world.robot_poses()[0][:2] - start_pose[:2]))
    counted = (np.array(robot.encoders()) - start_counts) / 12 / 1000  # 12 pulses per mm
    assert counted == pytest.approx([travelled, travelled], rel=0.02)
