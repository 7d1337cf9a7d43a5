"""Interference between robots (pfsm.interference): measured alone and near, carried to other settings."""

import math

import numpy as np
import pytest

from experiments.errors import UserError
from pfsm import Geometry, PFSM, paper_tables
from pfsm.interference import Interference, Replication, measure, near_another, scaled

GEOMETRY = Geometry(seed_radius=0.008, robot_radius=0.0275, detection_range=0.024)
SURFACE = 0.64


def test_near_another_is_a_centre_within_the_distance_of_any_other_robot():
    positions = np.array([[[0.0, 0.0], [0.1, 0.0], [0.5, 0.5]],
                          [[0.0, 0.0], [0.3, 0.0], [0.5, 0.5]]])
    assert near_another(positions, 0.12).tolist() == [[True, True, False], [False, False, False]]
    assert not near_another(positions[:, :1], 0.12).any()


def _replication(rng, steps=4000):
    """Two robots, near each other in the second half; encounters: alone, every one found changes the
    cluster; near, none does."""
    times = np.arange(steps, dtype=float)
    positions = np.zeros((steps, 2, 2))
    positions[:, 1, 0] = np.where(times < steps // 2, 0.5, 0.05)
    carrying = rng.random((steps, 2)) < 0.5
    encounters = []
    for t in range(0, steps, 10):
        carried = bool(carrying[t, 0])
        near = t >= steps // 2
        outcome = "left" if near else ("built" if carried else "took")
        encounters.append((float(t) + 0.5, 0, carried, 2, outcome))
    encounters.append((10.2, 0, True, 0, "built"))  # a lone drop, alone
    return Replication(times, positions, carrying, np.full(steps, 10), np.full(steps, 20), encounters)


def test_measure_splits_every_quantity_alone_and_near():
    construction, destruction = paper_tables()
    found = measure([_replication(np.random.default_rng(1))], construction, destruction, GEOMETRY, SURFACE, 0.1)
    assert found.share == pytest.approx(0.5)
    assert found.share_at(2, SURFACE) == pytest.approx(0.5)  # the law gives the calibration setting back
    assert found.construction_factor[1] == 0 and found.destruction_factor[1] == 0
    assert found.construction_factor[0] == pytest.approx(1 / construction.values(2)[2])
    assert found.destruction_factor[0] == pytest.approx(1 / destruction.values(2)[2])
    assert found.lone_near == 0 and found.lone_alone > 0
    # encounters every 10 s, robot 0's half of the time: a rate alone and near alike
    assert found.rate_near[0] == pytest.approx(found.rate_alone[0], rel=0.1)
    assert found.counts["alone"]["lone_drops"] == 1
    assert Interference.from_dict(found.to_dict()) == found


def test_measure_refuses_a_single_robot_and_runs_where_no_robot_came_near():
    construction, destruction = paper_tables()
    rep = _replication(np.random.default_rng(2))
    alone = Replication(rep.times, rep.positions[:, :1], rep.carrying[:, :1], rep.clusters, rep.seeds_on_floor,
                        rep.encounters)
    with pytest.raises(ValueError, match="single robot"):
        measure([alone], construction, destruction, GEOMETRY, SURFACE, 0.1)
    with pytest.raises(ValueError, match="no robot came within 10 mm"):
        measure([rep], construction, destruction, GEOMETRY, SURFACE, 0.01)


def test_adjust_mixes_alone_and_near_by_the_settings_share():
    construction, destruction = paper_tables()
    found = Interference(distance=0.12, share=1 - math.exp(-0.06 * 2 / SURFACE), robots=3, surface=SURFACE,
                         rate_alone=(0.2, 0.2), rate_near=(0.1, 0.1), lone_alone=0.001, lone_near=0.01,
                         construction_factor=(1.1, 0.3), destruction_factor=(1.0, 0.5), counts={})
    c1, d1, rates1, lone1 = found.adjust(construction, destruction, 1, SURFACE)
    assert rates1 == (0.2, 0.2) and lone1 == 0.001  # one robot: alone all the time
    assert c1.values(5) == pytest.approx(np.minimum(1, 1.1 * construction.values(5)))
    c9, d9, rates9, lone9 = found.adjust(construction, destruction, 9, SURFACE)
    pi = 1 - math.exp(-0.06 * 8 / SURFACE)
    assert rates9[0] == pytest.approx((1 - pi) * 0.2 + pi * 0.1) and lone9 == pytest.approx((1 - pi) * 0.001 + pi * 0.01)
    weight = pi * 0.1 / (pi * 0.1 + (1 - pi) * 0.2)  # the share of encounters made near another robot
    assert d9.values(5)[2:] == pytest.approx(((1 - weight) * 1.0 + weight * 0.5) * destruction.values(5)[2:])
    twice = found.adjust(construction, destruction, 5, 2 * SURFACE)  # (N - 1) / S as for 3 robots in S
    assert twice[2] == pytest.approx(found.adjust(construction, destruction, 3, SURFACE)[2])
    assert scaled(construction, 0.5).values(12) == pytest.approx(0.5 * construction.values(12))
    model = PFSM(robots=9, seeds=20, arena=0.8, construction=c9, destruction=d9, geometry=GEOMETRY,
                 encounter_rate=rates9, lone_drop_rate=lone9)
    assert model.simulate(300, 3, 0, 10.0).mean_cluster_size.shape == (3, 31)


def test_a_3d_run_folder_gives_its_interference_records(tmp_path):
    from experiments.experiment import Experiment
    from experiments.records import RunFolder
    from experiments.runner.macro import ModelSizes, interference_records
    from experiments.runs import run_3d
    from pfsm.interference import share_near

    experiment = Experiment(robots=5, seeds=10, duration=40, replications=1, seed=3).validated()
    run_3d(experiment, tmp_path / "run", pictures=False, progress=False)
    records = interference_records(RunFolder(tmp_path / "run"), experiment)
    assert len(records) == 1
    rep = records[0]
    assert rep.positions.shape == (41, 5, 2) and rep.carrying.shape == (41, 5)
    assert np.all(np.abs(rep.positions) < 0.4)  # every robot inside the 80 cm arena
    start = rep.positions[0]
    gaps = np.linalg.norm(start[:, None] - start[None], axis=-1) + np.eye(5)
    assert gaps.min() > 2 * 0.0275  # bodies do not overlap: these are the robots' centres
    assert np.all(rep.clusters[:1] == 10) and np.all(rep.seeds_on_floor <= 10)
    assert 0 <= share_near(records, ModelSizes.measure().robot_reach) < 1


def test_the_interference_pfsm_needs_a_calibration_that_measured_it():
    from experiments.experiment import Experiment
    from experiments.runner.macro import ModelSizes, pfsm_model
    from pfsm import Calibration

    construction, destruction = paper_tables()
    calibration = Calibration(construction, destruction, {}, (0.2, 0.2), ((0, 1), (0, 1)), 0.001,
                              {"interference_note": "a single robot: no interference to measure"})
    experiment = Experiment(pfsm={"interference": True})
    with pytest.raises(UserError, match="a single robot"):
        pfsm_model(experiment, ModelSizes.measure(), calibration)
    with pytest.raises(UserError, match="needs a calibration"):
        pfsm_model(experiment, ModelSizes.measure())
