"""The paper's controller, through the Khepera-units interface only, in full contact dynamics."""

import ast
from pathlib import Path

import numpy as np
import pytest

from conftest import warnings_of
from controllers.clustering import ClusteringController, ClusteringParameters
from mjsim import WorldConfig, build_world
from mjsim.clusters import measure, seed_centres
from mjsim.simulation import Simulation

CONTROLLERS = Path(__file__).resolve().parent.parent / "controllers"


def test_controllers_import_neither_mujoco_nor_mjsim():
    for path in CONTROLLERS.glob("*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            for name in names:
                assert name.split(".")[0] not in ("mujoco", "mjsim"), f"{path.name} imports {name}"


def _pick_up_and_drop(rng, slip: float = 0.0):
    """One robot, a seed in its way and one behind it, which it meets after its turn of 180 degrees.

    ``slip``: once the seed is picked up, it is moved this far (m) down in the fingers, as a seed carried
    for long or pushed against a wall slips. Returns the world and the times it picked up and dropped.
    """
    world = build_world(WorldConfig(arena=0.8, robots=1, seeds=2), rng)
    world.place_robot(0, -0.25, 0.0, 0.0)
    world.place_seed(0, -0.12, 0.0)  # in its way
    world.place_seed(1, -0.33, 0.0)  # behind it
    controller = ClusteringController(np.random.default_rng(3), ClusteringParameters(turn_jitter_deg=0.0))
    sim = Simulation(world, rng, [controller])
    picked = dropped = None
    for _ in range(int(40 / 0.02)):
        sim.tick()
        if picked is None and controller.carrying:
            picked = sim.time
            pad = world.model.geom(f"{world.robot_prefixes[0]}left_finger_pad").id
            towards_tips = -world.data.geom_xmat[pad].reshape(3, 3)[:, 2]
            address = world.model.jnt_qposadr[world.model.body_jntadr[world.seed_body_ids[0]]]
            world.data.qpos[address:address + 3] += slip * towards_tips
        if picked is not None and not controller.carrying and controller.behaviour == "searching":
            dropped = sim.time
            break
    return world, picked, dropped


@pytest.mark.parametrize("slip", [0.0, 0.008])
def test_picks_up_a_seed_in_its_way_and_drops_it_next_to_another(rng, slip):
    # With 8 mm of slip the seed, lowered to be carried on over the floor, dragged on it and stopped the
    # robot, until the robot set it down and took it again before carrying it on.
    world, picked, dropped = _pick_up_and_drop(rng, slip)
    assert picked is not None and picked < 15, "never picked the seed up"
    assert dropped is not None, "never dropped it"
    stats = measure(seed_centres(world))
    assert stats.carried == 0
    assert stats.largest_cluster == 2, "the seeds are not next to each other"
    assert warnings_of(world.data) == {}


def test_a_robot_alone_never_stays_stuck(rng):
    world = build_world(WorldConfig(arena=0.8, robots=1, seeds=0, seed=5), rng)
    controller = ClusteringController(np.random.default_rng(4))
    sim = Simulation(world, rng, [controller])
    positions = []
    for _ in range(int(60 / 0.02)):
        sim.tick()
        positions.append(world.robot_poses()[0][:2].copy())
    positions = np.array(positions)
    window = int(5 / 0.02)
    for start in range(0, len(positions) - window, window // 2):
        chunk = positions[start:start + window]
        assert np.ptp(chunk, axis=0).max() > 0.02, f"stuck around t = {start * 0.02:.0f} s"
    assert np.ptp(positions, axis=0).min() > 0.3  # it explored the arena
    assert warnings_of(world.data) == {}


def test_blocked_behind_it_gives_the_seed_up_instead_of_trying_again_and_again(rng):
    # Its back 15 mm from a wall, a seed 10 mm ahead: it cannot move back to pick the seed up, so it turns
    # away (the controller that went on searching found the same seed and tried again 9 times in 20 s).
    world = build_world(WorldConfig(arena=0.8, robots=1, seeds=1), rng)
    x = 0.4 - world.robot_radius - 0.015
    world.place_robot(0, x, 0.0, np.pi)
    world.place_seed(0, x - world.robot_radius - 0.010 - world.seed_radius, 0.0)
    controller = ClusteringController(np.random.default_rng(3))
    sim = Simulation(world, rng, [controller])
    sim.run(20.0)
    assert controller.decisions.count("seed") <= 2, controller.decisions
    assert warnings_of(world.data) == {}


def test_a_wall_alongside_is_avoided_at_once():
    # Heading 6 degrees towards a wall 30 mm to its left: it notices the wall with its side sensors but
    # never faces it. The controller that called that "nothing" searched on and had to notice it again.
    # How far it has got from the wall after 10 s depends on the IR noise drawn (from 12 to 33 cm over
    # twelve draws), so the claim is checked over six.
    gaps = []
    for draw in range(6):
        rng = np.random.default_rng(12345 + draw)
        world = build_world(WorldConfig(arena=0.8, robots=1, seeds=0), rng)
        world.place_robot(0, -0.2, 0.4 - world.robot_radius - 0.030, 0.1)
        controller = ClusteringController(np.random.default_rng(3))
        sim = Simulation(world, rng, [controller])
        sim.run(10.0)
        assert controller.decisions[:1] == ["obstacle"], (draw, controller.decisions)
        assert warnings_of(world.data) == {}
        gaps.append(0.4 - world.robot_poses()[0][1] - world.robot_radius)
    assert np.median(gaps) > 0.1 and min(gaps) > 0.06, f"it stayed by the wall: {np.round(gaps, 3)}"


@pytest.mark.parametrize("bearing_deg", [55, 70])
def test_a_seed_close_beside_it_is_faced_and_told_from_an_obstacle(rng, bearing_deg):
    # 6 mm from the body, seen by a side sensor: creeping towards it wedged the robot against it, and
    # a wobble off to one side called it an obstacle.
    world = build_world(WorldConfig(arena=0.8, robots=1, seeds=1, seed=2), rng)
    world.place_robot(0, 0.0, 0.0, 0.0)
    distance = world.robot_radius + 0.006 + world.seed_radius
    bearing = np.radians(bearing_deg)
    world.place_seed(0, distance * np.cos(bearing), distance * np.sin(bearing))
    controller = ClusteringController(np.random.default_rng(0))
    sim = Simulation(world, rng, [controller])
    sim.run(6.0)
    assert controller.decisions[:1] == ["seed"], controller.decisions


class _Wheels:
    """A stand-in robot with nothing in sight whose encoders follow the speed commands ``lag`` steps late,
    or never (``lag=None``: wheels blocked, jittering ``jitter`` pulses to and fro)."""

    def __init__(self, lag, jitter=0):
        self.lag, self.jitter, self.commands, self.counts = lag, jitter, [], [0, 0]

    def step(self):
        if self.lag is None:
            self.jitter = -self.jitter
            self.counts = [c + self.jitter for c in self.counts]
        elif len(self.commands) > self.lag:
            left, right = self.commands[-1 - self.lag]
            self.counts = [self.counts[0] + 2 * left, self.counts[1] + 2 * right]  # pulses per 20 ms

    def proximity(self): return [0] * 8
    def encoders(self): return tuple(self.counts)
    def arm_position(self): return 180
    def fingers_closed(self): return False
    def object_in_gripper(self): return False
    def set_speed(self, left, right): self.commands.append((left, right))
    def set_arm_position(self, position): pass
    def set_fingers(self, closed): pass


def _behaviours(robot, seconds):
    controller = ClusteringController(np.random.default_rng(0))
    names = []
    for _ in range(int(seconds / 0.02)):
        controller.step(robot, 0.0)
        robot.step()
        names.append(controller.behaviour)
    return names


def test_blocked_wheels_call_layer_0_within_about_a_second():
    for jitter in (0, 10):  # 10 pulses to and fro each step: half the travel commanded at 10 units
        names = _behaviours(_Wheels(lag=None, jitter=jitter), 3.0)
        assert "avoiding deadlock" in names[:int(1.3 / 0.02)], jitter


def test_the_first_steps_after_a_standstill_are_not_a_deadlock():
    controller = ClusteringController(np.random.default_rng(0))
    robot = _Wheels(lag=2)  # the encoders show a command two control steps after it was given
    for command in [(0, 0)] * 60 + [(-5, 5)] * 60:  # standing still (the arm lifting a seed), then turning
        assert not controller._deadlocked(robot)
        controller._drive(robot, *command)
        robot.step()
