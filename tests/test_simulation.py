"""Stepping: a tick is the same physics as plain MuJoCo steps, whatever it skips; robots sense one tick late."""

import copy

import mujoco
import numpy as np
import pytest

from controllers.clustering import ClusteringController
from mjsim import WorldConfig, build_world
from mjsim.khepera import Khepera
from mjsim.simulation import Simulation, ThreadChoice


@pytest.mark.parametrize("threaded", [False, True])
def test_a_tick_ends_where_plain_steps_end_with_the_same_sensor_readings(rng, threaded):
    world = build_world(WorldConfig(arena=0.8, robots=2, seeds=5, seed=3), rng)
    model = copy.deepcopy(world.model)  # as built, before any tick
    sim = Simulation(world, rng, threaded=threaded)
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


def test_a_robot_acts_on_what_it_sensed_one_sensing_period_before(rng):
    world = build_world(WorldConfig(arena=0.8, robots=1, seeds=0, seed=3), rng)
    sim = Simulation(world, rng)
    robot = sim.robots[0]
    live = Khepera(world, 0)  # reads the world's data as it is now
    at_rest = robot.encoders()
    robot.set_speed(10, 10)
    sim.tick()
    assert live.encoders() != at_rest, "the command took effect in the tick after it was given"
    assert robot.encoders() == at_rest, "the robot senses the world as it was at the start of the tick"
    after_first = live.encoders()
    sim.tick()
    assert robot.encoders() == after_first


def test_the_second_thread_changes_nothing_but_the_speed():
    def run(threaded):
        rng = np.random.default_rng(8)
        world = build_world(WorldConfig(arena=0.6, robots=2, seeds=6, seed=8), rng)
        controllers = [ClusteringController(np.random.default_rng(i)) for i in range(2)]
        sim = Simulation(world, rng, controllers, threaded=threaded)
        if threaded == "auto":  # change ways every few ticks
            sim.thread_choice.WINDOW, sim.thread_choice.RECHECK = 3, 5
        ways = set()
        for _ in range(400):
            ways.add(sim.thread_choice.threaded if sim.thread_choice else threaded)
            sim.tick()
        return (world.data.qpos.copy(), [r.proximity() for r in sim.robots],
                [c.behaviour for c in controllers]), ways

    (plain, _), (threaded, _), (chosen, ways) = run(False), run(True), run("auto")
    assert ways == {True, False}
    for other in (threaded, chosen):
        assert np.array_equal(plain[0], other[0])
        assert plain[1:] == other[1:]


@pytest.mark.parametrize("threaded", [False, True])
def test_a_watcher_sees_every_tick_start_frozen_and_the_controllers_before_they_decide(threaded):
    n_ticks = 300
    def controllers():
        return [ClusteringController(np.random.default_rng(i)) for i in range(2)]

    def world():
        return build_world(WorldConfig(arena=0.6, robots=2, seeds=6, seed=8), np.random.default_rng(8))

    plain = Simulation(world(), np.random.default_rng(8), controllers())
    expected = []
    for _ in range(n_ticks):
        expected.append((plain.ticks, plain.data.qpos.copy(), [c.behaviour for c in plain.controllers],
                         [len(c.decisions) for c in plain.controllers]))
        plain.tick()
    watched = Simulation(world(), np.random.default_rng(8), controllers(), threaded=threaded)
    seen = []
    watched.watch(lambda state, ticks: seen.append((ticks, state.qpos.copy(),
                                                    [c.behaviour for c in watched.controllers],
                                                    [len(c.decisions) for c in watched.controllers])))
    for _ in range(n_ticks):
        watched.tick()
    assert [s[0] for s in seen] == list(range(n_ticks))
    for (ticks, qpos, behaviours, decisions), (ticks_seen, qpos_seen, behaviours_seen, decisions_seen) in zip(
            expected, seen):
        assert np.array_equal(qpos, qpos_seen), f"tick {ticks}"
        assert (behaviours, decisions) == (behaviours_seen, decisions_seen)
    assert len({tuple(s[2]) for s in seen}) > 1, "the controllers changed behaviour within the ticks watched"
    watched.watch(None)
    watched.tick()
    assert len(seen) == n_ticks


def test_the_thread_choice_keeps_the_faster_way():
    def choose(choice, seconds_threaded, seconds_plain, ticks):
        for _ in range(ticks):
            choice.ticked(seconds_threaded if choice.threaded else seconds_plain)
        return choice.threaded

    check = 2 * ThreadChoice.PAIRS * ThreadChoice.WINDOW  # ticks a check takes
    first = ThreadChoice.WARM_UP + check  # ticks till the first choice
    assert choose(ThreadChoice(), 1.0, 0.8, first - 1) is True  # not chosen yet: two threads
    assert choose(ThreadChoice(), 0.8, 1.0, first) is True  # two threads faster: two
    assert choose(ThreadChoice(), 1.0, 0.97, first) is True  # one not 5 % faster: two
    choice = ThreadChoice()
    assert choose(choice, 1.0, 0.8, first) is False
    assert choose(choice, 1.0, 0.8, ThreadChoice.RECHECK - 1) is False  # settled: nothing timed till the recheck
    assert choose(choice, 0.5, 1.0, 1 + check) is True  # the machine changed: checked again, two


def test_the_thread_choice_is_not_swayed_by_one_slow_window():
    choice = ThreadChoice()
    for _ in range(ThreadChoice.WARM_UP):
        choice.ticked(1.0)
    for tick in range(2 * ThreadChoice.PAIRS * ThreadChoice.WINDOW):  # one check
        # two threads faster, but the machine stalls through their first window
        stalled = tick // ThreadChoice.WINDOW == 1
        choice.ticked((3.0 if stalled else 0.9) if choice.threaded else 1.0)
    assert choice.threaded is True


def test_a_check_ends_at_the_first_pair_the_other_way_was_not_faster_in():
    choice = ThreadChoice()
    plain = 0
    for _ in range(ThreadChoice.WARM_UP + 2 * ThreadChoice.PAIRS * ThreadChoice.WINDOW):
        plain += not choice.threaded
        choice.ticked(0.9 if choice.threaded else 1.0)
    assert choice.threaded is True
    assert plain == ThreadChoice.WINDOW  # one window on one thread: two threads won the first pair


def test_the_thread_choice_keeps_to_one_thread_till_a_core_is_spare():
    spare = [False]
    asked = []

    def spare_core():
        asked.append(True)
        return spare[0]

    choice = ThreadChoice(spare_core=spare_core)
    check = 2 * ThreadChoice.PAIRS * ThreadChoice.WINDOW
    for _ in range(3 * ThreadChoice.ASK_EVERY + ThreadChoice.RECHECK):  # past where it would check
        assert choice.threaded is False
        choice.ticked(1.0)
    assert len(asked) == 1 + (3 * ThreadChoice.ASK_EVERY + ThreadChoice.RECHECK) // ThreadChoice.ASK_EVERY
    spare[0] = True
    for _ in range(ThreadChoice.ASK_EVERY):  # asked again: on two threads from there, as a new choice
        choice.ticked(1.0)
    assert choice.threaded is True
    for _ in range(ThreadChoice.WARM_UP + check):  # and checked as a new choice is
        choice.ticked(0.9 if choice.threaded else 1.0)
    assert choice.threaded is True
    spare[0] = False  # another process took the core back: one thread from the next recheck
    for _ in range(ThreadChoice.RECHECK):
        choice.ticked(0.5 if choice.threaded else 1.0)
    assert choice.threaded is False


def test_a_simulation_takes_a_thread_choice_of_ones_own(rng):
    world = build_world(WorldConfig(arena=0.6, robots=1, seeds=2, seed=8), rng)
    choice = ThreadChoice(spare_core=lambda: False)
    sim = Simulation(world, rng, threaded=choice)
    assert sim.thread_choice is choice and choice.threaded is False
    sim.run(0.2)
    with pytest.raises(ValueError, match="ThreadChoice"):
        Simulation(world, rng, threaded="always")
