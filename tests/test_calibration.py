"""Micro to macro: the calibration recovers known tables and rates from a synthetic record."""

import json

import numpy as np
import pytest

from experiments.experiment import Experiment
from experiments.records import ENCOUNTER_COLUMNS, OCCUPANCY_COLUMNS, write_csv, write_json
from pfsm import Calibration, Geometry, calibrate

GEOMETRY = Geometry(seed_radius=0.008, robot_radius=0.0275, detection_range=0.024)
SURFACE = 0.64
FOUND = {1: 3600, 2: 2800, 3: 2000, 4: 1400, 5: 800, 6: 500, 7: 6, 8: 3}  # sizes 7 and 8: too few to keep
RATES = (0.07, 0.05)  # encounters per robot-s per relative area, without and with a seed
LONE_RATE = 0.002


def true_construction(n):
    return 1 / (1.8 + 0.4 * (n - 1))


def true_destruction(n):
    return 0.7 if n == 1 else 1 / (2.5 + 0.5 * (n - 1))


def synthetic_record(rng):
    """Encounters drawn from the true tables, and an occupancy whose encounter counts follow the rates."""
    encounters = []
    for carrying, table, outcome in ((True, true_construction, "built"), (False, true_destruction, "took")):
        for size, found in FOUND.items():
            changed = rng.random(found) < table(size)
            encounters += [(carrying, size, outcome if c else "left", 10) for c in changed]
    occupancy, counts = [], {False: 0, True: 0}
    for clusters, floor in ((20, 20), (15, 19), (10, 19), (6, 20), (3, 19)):
        for carrying in (False, True):
            seconds = 4000.0 if not carrying else 2500.0
            occupancy.append((carrying, clusters, floor, seconds))
            counts[carrying] += seconds * RATES[carrying] * float(GEOMETRY.total_area(clusters, floor)) / SURFACE
    # the table encounters above stand for these expected counts: rescale the occupancy to them
    for carrying in (False, True):
        have = sum(FOUND.values())
        scale = have / counts[carrying]
        occupancy = [(c, k, f, s * scale if c == carrying else s) for c, k, f, s in occupancy]
    carrying_seconds = sum(s for c, _, _, s in occupancy if c)
    lone = rng.poisson(LONE_RATE * carrying_seconds)
    encounters += [(True, 0, "built", 5)] * lone
    return encounters, occupancy


def test_the_calibration_recovers_the_tables_and_rates():
    calibration = calibrate(*synthetic_record(np.random.default_rng(1)), GEOMETRY, SURFACE, min_count=10)
    construction, destruction = calibration.construction.values(10), calibration.destruction.values(10)
    inside = 0
    for name, table, truth in (("construction", construction, true_construction),
                               ("destruction", destruction, true_destruction)):
        for size in FOUND:
            row = calibration.counts[name][str(size)]
            assert row["found"] == FOUND[size]
            low, high = row["ci95"]
            inside += low <= truth(size) <= high
            if FOUND[size] >= 10:
                assert row["source"] == "measured" and table[size] == pytest.approx(row["share"])
            else:
                assert row["source"] == "fit"
                assert table[size] == pytest.approx(truth(size), abs=0.03)  # the fit stands in for it
        assert abs(table[10] - truth(10)) < 0.03  # and extrapolates beyond the sizes met
    assert inside >= 14  # of 16 intervals at 95 %
    for measured, true in zip(calibration.encounter_rate, RATES):
        assert measured == pytest.approx(true, rel=1e-9)  # the occupancy was scaled to match exactly
    assert calibration.lone_drop_rate == pytest.approx(LONE_RATE, rel=0.3)
    assert all(low <= r <= high for r, (low, high) in zip(calibration.encounter_rate, calibration.encounter_rate_ci))


def test_a_calibration_survives_its_json():
    calibration = calibrate(*synthetic_record(np.random.default_rng(2)), GEOMETRY, SURFACE)
    again = Calibration.from_dict(json.loads(json.dumps(calibration.to_dict())))
    assert np.allclose(again.construction.values(30), calibration.construction.values(30))
    assert np.allclose(again.destruction.values(30), calibration.destruction.values(30))
    assert again.encounter_rate == calibration.encounter_rate
    with pytest.raises(ValueError):
        Calibration.from_dict({"tables": {}})


def test_too_few_encounters_is_said_plainly():
    with pytest.raises(ValueError, match="too few encounters"):
        calibrate([(True, 1, "built", 3), (False, 1, "took", 3)], [(False, 3, 3, 10.0), (True, 3, 3, 10.0)],
                  GEOMETRY, SURFACE)


def test_khepera_pfsm_calibrates_from_a_recorded_run_folder(tmp_path):
    from experiments.cli import main

    encounters, occupancy = synthetic_record(np.random.default_rng(3))
    run = tmp_path / "run"
    run.mkdir()
    write_json(run / "run.json", {"simulator": "3d", "experiment": Experiment(replications=5).to_dict(),
                                  "status": "finished", "replications_done": 5})
    write_csv(run / "encounters.csv", ENCOUNTER_COLUMNS, [[0, 1.0, 0, c, n, o, k] for c, n, o, k in encounters])
    write_csv(run / "occupancy.csv", OCCUPANCY_COLUMNS, [[0, c, k, f, s] for c, k, f, s in occupancy])
    out = tmp_path / "pfsm"
    main(["pfsm", "--calibrate-from", str(run), "--out", str(out), "--duration", "300", "--replications", "4"])
    written = json.loads((out / "calibration.json").read_text())
    assert written["tables"]["construction"]["by_size"]["3"]["found"] == FOUND[3]
    assert written["encounter_rate"]["without_seed"] == pytest.approx(RATES[0])
    meta = json.loads((out / "run.json").read_text())
    assert meta["simulator"] == "pfsm" and meta["status"] == "finished"
    assert meta["model"]["encounter_rate"] == pytest.approx(list(RATES))
    lines = (out / "timeseries.csv").read_text().splitlines()
    assert len(lines) == 1 + 4 * 301


def test_an_encounter_keeps_its_robot_from_searching_for_its_run_of_records_out_of_search():
    from pfsm.calibration import handling_episodes

    searching = np.ones((12, 2), bool)
    searching[3:7, 0] = False  # robot 0 out of search from 3 s to 7 s
    searching[9:11, 1] = False  # robot 1 from 9 s to 11 s
    times = np.arange(12.0)
    lengths, handled = handling_episodes(searching, times, [(4.5, 0), (8.2, 1), (1.0, 1), (11.0, 0)])
    # in the middle of a run; on the searching record just before one; while searching with no run next
    assert lengths == [4.0, 2.0, 0.0, 0.0]
    assert handled[:, 0].tolist() == [False] * 3 + [True] * 4 + [False] * 5
    assert handled[:, 1].tolist() == [False] * 9 + [True] * 2 + [False]


def test_encounters_by_size_compares_each_size_with_a_lone_seed_and_with_the_law():
    from pfsm.calibration import encounters_by_size

    found = np.array([[0, 10, 8, 0], [0, 5, 0, 3]])
    cluster_seconds = np.array([[0, 1000.0, 400.0, 0.0], [0, 500.0, 200.0, 100.0]])
    rows = encounters_by_size(found, cluster_seconds, GEOMETRY)
    assert [r["size"] for r in rows] == [1, 2, 3]
    areas = GEOMETRY.detection_area(np.arange(4))
    assert rows[1]["law"] == pytest.approx(areas[2] / areas[1])
    assert rows[1]["without_seed"]["relative"] == pytest.approx((8 / 400) / (10 / 1000))
    assert rows[1]["with_seed"]["relative"] == 0.0
    assert rows[2]["without_seed"]["rate"] is None and rows[2]["with_seed"]["relative"] == pytest.approx(3.0)


def test_a_3d_run_folder_tells_its_time_budget_and_its_encounters_by_size(tmp_path):
    from experiments.experiment import Experiment
    from experiments.records import RunFolder
    from experiments.runner.macro import ModelSizes, encounter_budget
    from experiments.runs import run_3d

    experiment = Experiment(robots=3, seeds=10, duration=60, replications=1, seed=2).validated()
    run_3d(experiment, tmp_path / "run", pictures=False, progress=False)
    folder = RunFolder(tmp_path / "run")
    geometry = ModelSizes.measure().geometry(experiment.pfsm_options(), experiment.arena, experiment.seeds)
    budget = encounter_budget(folder, experiment, geometry)
    time_budget = budget["time_budget"]
    assert time_budget["searching"] + time_budget["with_clusters"] + time_budget["otherwise"] == pytest.approx(1.0)
    assert 0 < time_budget["searching"] < 1
    encounters = folder.table("encounters.csv")
    assert sum(time_budget["encounters"]) == int(np.count_nonzero(encounters["cluster_size"] >= 1))
    # every second, each robot and each seed on the floor: the seeds on the floor of the time series
    series = folder.table("timeseries.csv")
    seed_seconds = sum(row[s]["cluster_seconds"] * row["size"] for row in budget["encounters_by_size"]
                       for s in ("without_seed", "with_seed"))
    assert seed_seconds == pytest.approx(experiment.robots * float(np.sum(experiment.seeds - series["carried"])))


def test_seed_centres_from_recorded_qpos_are_mujocos_geom_centres():
    import mujoco

    from experiments.runner.replication import replication_world
    from mjsim.clusters import recorded_seed_centres

    world, _, _ = replication_world(Experiment(robots=1, seeds=4).validated(), 0)
    model, data = world.model, world.data
    columns = [model.jnt_qposadr[model.body_jntadr[b]] for b in world.seed_body_ids]
    rng = np.random.default_rng(5)
    for c in columns:  # any orientation, lying seeds included
        q = rng.normal(size=4)
        data.qpos[c + 3:c + 7] = q / np.linalg.norm(q)
    mujoco.mj_forward(model, data)
    centres = recorded_seed_centres(data.qpos[None], columns, model.geom_pos[world.seed_geom_ids])
    assert np.allclose(centres[0], data.geom_xpos[world.seed_geom_ids], atol=1e-12)


def test_a_drawn_calibration_is_spread_about_the_estimate_on_log_and_logit_scales():
    import dataclasses
    import math

    from pfsm.calibration import spread_about

    estimate = calibrate(*synthetic_record(np.random.default_rng(1)), GEOMETRY, SURFACE)
    drawn = dataclasses.replace(estimate, encounter_rate=(estimate.encounter_rate[0] * 1.2, 0.0),
                                lone_drop_rate=estimate.lone_drop_rate / 2)
    given = list(drawn.construction.given)
    given[2] = 0.6
    drawn = dataclasses.replace(drawn, construction=dataclasses.replace(drawn.construction, given=tuple(given)))
    spread = spread_about(estimate, drawn, 2.0)
    assert spread.encounter_rate[0] == pytest.approx(estimate.encounter_rate[0] * 1.44)
    assert spread.encounter_rate[1] == 0.0  # a rate at 0 stays the drawn one
    assert spread.lone_drop_rate == pytest.approx(estimate.lone_drop_rate / 4)
    logit = lambda p: math.log(p / (1 - p))  # noqa: E731
    e = estimate.construction.given[2]
    assert logit(spread.construction.given[2]) == pytest.approx(logit(e) + 2 * (logit(0.6) - logit(e)))
    same = spread.destruction  # nothing drawn away from it
    assert np.array_equal(same.given, estimate.destruction.given, equal_nan=True)
    assert same.fit == estimate.destruction.fit
    assert spread_about(estimate, drawn, 1.0).encounter_rate == drawn.encounter_rate
