"""A short clustering run end to end: records, reproducibility, seeds kept in the arena."""

import json

import numpy as np
import pytest

from experiments.experiment import Experiment
from experiments.runs import run_3d
from experiments.records import TIMESERIES_COLUMNS as COLUMNS
from experiments.runner.replication import run_replication


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    experiment = Experiment(robots=3, seeds=10, duration=300, seed=21)
    out_a = tmp_path_factory.mktemp("a")
    meta = run_3d(experiment, out_a, jobs=1, progress=False).metadata
    return experiment, out_a, meta


def test_every_seed_stays_in_the_arena_above_the_floor(short_run):
    experiment, _, _ = short_run
    rep = run_replication(experiment, 0, keep_world=True)
    world = rep.world
    half = experiment.arena / 2
    for qpos in rep.poses:
        world.data.qpos[:] = qpos
        import mujoco

        mujoco.mj_kinematics(world.model, world.data)
        centres = world.data.geom_xpos[world.seed_geom_ids]
        assert np.all(np.abs(centres[:, :2]) < half), "a seed left the arena"
        assert np.all(centres[:, 2] > 0.0), "a seed went through the floor"
    assert rep.warnings == {}


def test_the_records_are_complete(short_run):
    experiment, out, _ = short_run
    lines = (out / "timeseries.csv").read_text().splitlines()
    assert lines[0].split(",") == COLUMNS
    assert len(lines) == 1 + 301
    first = dict(zip(COLUMNS, lines[1].split(",")))
    assert float(first["mean_cluster_size"]) == 1.0 and int(first["n_clusters"]) == 10
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"] == "finished"
    assert meta["sim_time_s"] == 300
    assert meta["wall_time_s"] > 0
    assert meta["versions"]["mujoco"]
    from mjsim.numerics import maths_variant

    assert meta["numerics"]["maths_variant"] == maths_variant()  # what the same files depend on
    assert meta["experiment"]["robots"] == 3
    for name in ("mean_cluster_size.png", "start.png", "end.png", "start_photo.png", "end_photo.png",
                 "replications/0/poses.npz"):
        assert (out / name).stat().st_size > 1000, name
    with np.load(out / "replications/0/poses.npz") as poses:
        assert poses["behaviour"].shape == (301, 3) and poses["carrying"].shape == (301, 3)
        names = list(poses["behaviour_names"])
        assert names[poses["behaviour"][0, 0]] == "searching"
        assert poses["carrying"].any(), "no robot carried a seed in 5 minutes"
    last = [float(v) for v in lines[-1].split(",")]
    assert last[6] >= 1, "no seed was picked up in 5 minutes"


def test_the_same_seed_gives_an_identical_timeseries(short_run, tmp_path):
    experiment, out, _ = short_run
    run_3d(experiment, tmp_path, jobs=1, progress=False)
    assert (tmp_path / "timeseries.csv").read_bytes() == (out / "timeseries.csv").read_bytes()


def test_replications_differ_and_parallel_runs_match_serial_ones(tmp_path):
    experiment = Experiment(robots=2, seeds=6, duration=20, replications=2, seed=4)
    from experiments.records import RunFolder, read_poses

    run_3d(experiment, tmp_path / "serial", jobs=1, progress=False)
    run_3d(experiment, tmp_path / "parallel", jobs=2, progress=False)
    for name in ("timeseries.csv", "encounters.csv", "occupancy.csv"):
        assert (tmp_path / "serial" / name).read_bytes() == (tmp_path / "parallel" / name).read_bytes(), name
    folder = RunFolder(tmp_path / "serial")
    assert not np.array_equal(*(read_poses(folder.replication_dir(i) / "poses.npz").qpos[-1] for i in (0, 1)))


def test_the_cluster_budget_accounts_for_every_change_in_the_number_of_clusters():
    from experiments.diagnostics.cluster_budget import cluster_budget
    from experiments.runner.replication import replication_world
    from mjsim.clusters import measure, seed_centres

    experiment = Experiment(robots=2, seeds=8, arena=0.4, duration=60, seed=3)
    changes = cluster_budget(experiment, 0)
    assert changes, "nothing changed in 60 s with 2 robots among 8 seeds"
    start = measure(seed_centres(replication_world(experiment, 0)[0])).n_clusters
    end = run_replication(experiment, 0).rows[-1][3]
    assert start + sum(d * n for (_, d), n in changes.items()) == end


def test_the_cluster_budget_refuses_a_missing_file(capsys):
    from experiments.diagnostics.cluster_budget import main

    assert main(["no_such_experiment.toml"]) == 2
    assert "no experiment file" in capsys.readouterr().err


def test_the_time_budget_counts_every_robot_tick_and_follows_the_seeds_found():
    from experiments.diagnostics.time_budget import time_budget

    experiment = Experiment(robots=2, seeds=8, arena=0.4, duration=60, seed=3)
    time_in, decisions, outcomes = time_budget(experiment, 0)
    assert sum(time_in.values()) == 2 * 3000
    assert set(time_in) <= {"searching", "discriminating", "obstacle avoidance", "moving back",
                            "picking up the seed", "dropping the seed", "avoiding deadlock"}
    pickups = run_replication(experiment, 0).rows[-1][6]
    assert 1 <= outcomes["picked up"] <= pickups
    assert all(o in ("picked up", "dropped") or o.startswith("gave up while ") for o in outcomes)
    assert set(decisions) <= {"seed", "obstacle", "nothing", "timeout"}
    assert decisions["seed"] >= sum(outcomes.values())


def test_the_time_budget_refuses_a_missing_file(capsys):
    from experiments.diagnostics.time_budget import main

    assert main(["no_such_experiment.toml"]) == 2
    assert "no experiment file" in capsys.readouterr().err


def test_the_encounters_and_the_occupancy_account_for_the_run(short_run):
    from experiments.records import RunFolder

    experiment, out, meta = short_run
    folder = RunFolder(out)
    encounters, occupancy = folder.table("encounters.csv"), folder.table("occupancy.csv")
    assert len(encounters["outcome"]) >= 3, "fewer than 3 encounters in 5 minutes"
    assert set(encounters["outcome"]) <= {"built", "took", "left"}
    carrying = encounters["carrying"] == 1
    took = np.count_nonzero((encounters["outcome"] == "took") & ~carrying)
    built = np.count_nonzero((encounters["outcome"] == "built") & carrying)
    assert 1 <= took <= meta["pickups"][0] and built <= meta["drops"][0]
    assert not np.any((encounters["outcome"] == "took") & carrying)
    assert not np.any((encounters["outcome"] == "built") & ~carrying)
    lone = encounters["cluster_size"] == 0
    assert np.all(encounters["outcome"][lone] == "built") and np.all(carrying[lone])
    assert np.all(encounters["clusters_present"] >= 1)
    assert occupancy["robot_seconds"].sum() == experiment.robots * experiment.duration
    assert np.all(occupancy["seeds_on_floor"] <= experiment.seeds)
    assert np.all(occupancy["n_clusters"] <= occupancy["seeds_on_floor"])
