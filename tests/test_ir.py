"""The IR model against the measured real-Khepera data and the paper's figures."""

import numpy as np
import pytest

from mjsim.ir_bench import IRBench
from mjsim.ir import FIT_RANGE_MM, Lobe, WallResponse, read_wall_table
from mjsim import WorldConfig, build_world
from mjsim.simulation import Simulation

PEAK_HEADING = [70, 43, 7, -15, -45, -76, -170, 166]


@pytest.fixture(scope="module")
def wall():
    return IRBench("wall", np.random.default_rng(0), nominal=True)


def facing(k):
    """The robot heading that puts the target square on sensor k's axis."""
    return -PEAK_HEADING[k]


@pytest.mark.parametrize("k", range(8))
def test_nominal_sensor_follows_the_measured_median_curve(wall, k):
    distance, best, _ = read_wall_table()
    median = np.median(best, axis=1)
    keep = (distance >= FIT_RANGE_MM[0]) & (distance <= FIT_RANGE_MM[1])
    simulated = []
    for d in distance[keep]:
        wall.place(d, facing(k))
        simulated.append(wall.read()[0][k])
    rms = np.sqrt(np.mean((np.array(simulated) - median[keep]) ** 2))
    assert rms < 60


@pytest.mark.parametrize("k", range(8))
def test_saturated_close_and_silent_far(wall, k):
    wall.place(12, facing(k))
    assert wall.read()[0][k] == 1023
    wall.place(50, facing(k))
    assert wall.read()[0][k] < 30


def test_a_seed_20_mm_ahead_is_clearly_detected():
    bench = IRBench("seed", np.random.default_rng(0), nominal=True)
    bench.place(60, 0)
    far = bench.read()[0]
    bench.place(20, 0)
    near = bench.read()[0]
    assert max(near[2], near[3]) >= 50  # three times the largest noise reading (16) of the real sensor
    assert max(far[2], far[3]) == 0
    assert max(near[0], near[5], near[6], near[7]) == 0  # only the front sees it


def test_another_robots_band_at_45_mm_reads_like_a_wall_at_25_mm(wall):
    wall.place(25, 0)
    wall_25 = wall.read()[0][2:4]
    robot = IRBench("robot", np.random.default_rng(0), nominal=True)
    robot.place(45, 0)
    band_45 = robot.read()[0][2:4]
    assert np.all(band_45 >= wall_25)


def test_noise_floor_is_like_the_measured_one():
    bench = IRBench("wall", np.random.default_rng(3))
    bench.place(200, 180)  # nothing in range
    readings = bench.read(500)
    assert 1 <= readings.mean() <= 5
    assert 1.5 <= readings.std() <= 5
    assert 0.3 <= np.mean(readings == 0) <= 0.7
    assert readings.max() <= 40


def test_gains_spread_like_the_measured_sensors():
    bench = IRBench("wall", np.random.default_rng(4))
    gains = np.log(bench.sim.ir.gains)
    assert bench.sim.ir.response.gain_log_sd == pytest.approx(0.27, abs=0.05)
    assert 0.1 < gains.std() < 0.5
    assert abs(gains.mean()) < 0.3


def test_the_response_is_refitted_from_the_table_for_the_lobe_in_the_model(wall):
    lobe = wall.sim.ir.lobes[2]
    response = WallResponse.fit(lobe)
    assert response == wall.sim.ir.response
    assert response.rms_error < 30
    narrow = Lobe(directions=lobe.directions[:1] * 0 + [[0, 0, -1]], weights=np.ones(1))
    assert WallResponse.fit(narrow) != response  # a different lobe gives a different fit


def test_the_robot_never_sees_its_own_gripper(rng):
    world = build_world(WorldConfig(arena=1.0, robots=1, seeds=0), rng)
    world.place_robot(0, 0.0, 0.0, 0.0)
    sim = Simulation(world, rng, nominal_ir=True)
    robot = sim.robots[0]
    for arm in (255, 220, 180):
        robot.set_arm_position(arm)
        for closed in (False, True):
            robot.set_fingers(closed)
            sim.run(1.0)
            assert list(robot.proximity()) == [0] * 8, (arm, closed)


def test_sensing_happens_at_the_20_ms_rate(rng):
    world = build_world(WorldConfig(arena=1.0, robots=1, seeds=0), rng)
    sim = Simulation(world, rng)
    calls = []
    original = sim.ir.read
    sim.ir.read = lambda frame: calls.append(frame.time) or original(frame)
    sim.run(0.2)
    assert np.diff(calls) == pytest.approx(0.02)
    assert sim.steps_per_tick * world.model.opt.timestep == pytest.approx(0.02)
