"""Stepping: a tick is the same physics as plain MuJoCo steps, whatever it skips."""

import copy

import mujoco
import numpy as np

from mjsim import WorldConfig, build_world
from mjsim.simulation import Simulation


def test_a_tick_ends_where_plain_steps_end_with_the_same_sensor_readings(rng):
    world = build_world(WorldConfig(arena=0.8, robots=2, seeds=5, seed=3), rng)
    model = copy.deepcopy(world.model)  # as built, before any tick
    sim = Simulation(world, rng)
    sim.robots[0].set_speed(10, -3)
    sim.robots[1].set_speed(5, 5)
    sim.robots[1].set_arm_position(255)
    sim.run(0.5)
    data = copy.deepcopy(world.data)
    for _ in range(10):
        sim.tick()
        mujoco.mj_step(model, data, nstep=sim.steps_per_tick)
        assert np.array_equal(world.data.qpos, data.qpos)
        assert np.array_equal(world.data.qvel, data.qvel)
        assert np.array_equal(world.data.sensordata, data.sensordata)
    assert world.model.opt.disableflags == model.opt.disableflags  # left as it was
