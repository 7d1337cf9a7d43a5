"""The template controllers do what they say."""

import numpy as np

from controllers.braitenberg import BraitenbergAvoider
from experiments.experiment import Experiment
from experiments.runner.replication import run_replication
from mjsim import Simulation, WorldConfig, build_world


def test_the_braitenberg_avoider_touches_no_wall_in_300_s():
    for seed in (0, 1):
        world = build_world(WorldConfig(arena=0.8, robots=2, seeds=8, seed=seed))
        sim = Simulation(world, np.random.default_rng(seed), [BraitenbergAvoider() for _ in range(2)])
        walls = {g for g, surface in enumerate(world.geom_surface) if surface == "wall"}
        start = world.robot_poses()[:, :2].copy()
        travelled, closest = np.zeros(2), np.inf
        for _ in range(15000):  # 300 s
            before = world.robot_poses()[:, :2]
            sim.tick()
            data = world.data
            for contact in data.contact[:data.ncon]:
                pair = {int(contact.geom1), int(contact.geom2)}
                assert not (pair & walls and any(world.geom_robot[g] >= 0 for g in pair)), (seed, sim.time)
            now = world.robot_poses()[:, :2]
            travelled += np.linalg.norm(now - before, axis=1)
            closest = min(closest, world.half_side - np.abs(now).max() - world.robot_radius)
        assert closest > 0.002, closest  # its body never came within 2 mm of a wall
        assert np.all(travelled > 5.0) and not np.allclose(now, start), travelled  # and it went about
        assert sim.warnings() == {}


def test_the_random_walker_picks_up_seeds_and_drops_them():
    experiment = Experiment(robots=2, seeds=20, arena=0.6, duration=300, seed=2,
                            controller={"class": "random-walk", "carry_time": 10.0}).validated()
    rep = run_replication(experiment, 0)
    final = dict(zip(rep.columns, rep.rows[-1]))
    assert final["pickups"] >= 3 and final["drops"] >= 2, final
    outcomes = [row[5] for row in rep.encounters]
    assert outcomes.count("took") >= 3 and outcomes.count("built") >= 2 and "left" not in outcomes
    assert rep.decisions is None
    assert set(rep.behaviours) <= {"walking", "turning", "picking up", "carrying", "dropping"}
    assert rep.behaviours["carrying"] > 0 and rep.warnings == {}
