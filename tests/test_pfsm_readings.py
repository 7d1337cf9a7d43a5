"""The PFSM's open readings: the detection-area laws, and the study that checks the claims under each."""

import math

import pytest

from experiments.experiment import Experiment, ExperimentError
from pfsm.geometry import Geometry


def test_a_disc_gives_every_cluster_the_same_area_and_a_row_grows_with_its_seeds():
    row = Geometry(seed_radius=0.008, robot_radius=0.0275, detection_range=0.024)
    disc = Geometry(seed_radius=0.008, robot_radius=0.0275, detection_range=0.024, area_law="disc")
    assert disc.detection_area([1, 5]).tolist() == pytest.approx([math.pi * disc.reach ** 2] * 2)
    assert row.detection_area(5) > row.detection_area(1) == pytest.approx(disc.detection_area(1))
    assert disc.total_area(3, 12) == pytest.approx(3 * math.pi * disc.reach ** 2)
    assert row.total_area(3, 12) == pytest.approx(sum(row.detection_area(n) for n in (2, 4, 6)))
    with pytest.raises(ExperimentError, match="area_law"):
        Experiment(pfsm={"area_law": "square"}).validated()


def test_the_sweep_law_is_the_share_of_random_paths_that_pass_near_a_seed_of_the_row():
    import numpy as np

    seeds, reach, spacing, path = 3, 0.06, 0.016, 0.09
    sweep = Geometry(seed_radius=0.008, robot_radius=0.0275, detection_range=reach - 0.0355, area_law="sweep",
                     sweep=path)
    assert sweep.reach == pytest.approx(reach)
    rng = np.random.default_rng(0)
    count, half = 400_000, 0.25  # paths starting anywhere in a 50 cm square round the row, in any direction
    start = rng.uniform(-half, half, (count, 2))
    heading = rng.uniform(0, 2 * math.pi, count)
    step = path * np.column_stack([np.cos(heading), np.sin(heading)])
    centres = np.column_stack([(np.arange(seeds) - 1) * spacing, np.zeros(seeds)])
    met = np.zeros(count, bool)
    for centre in centres:  # the path's nearest approach to each seed's centre
        along = np.clip(np.sum((centre - start) * step, axis=1) / path ** 2, 0, 1)
        met |= np.linalg.norm(start + along[:, None] * step - centre, axis=1) <= reach
    assert float(sweep.detection_area(seeds)) == pytest.approx(met.mean() * (2 * half) ** 2, rel=0.02)
    row = Geometry(seed_radius=0.008, robot_radius=0.0275, detection_range=reach - 0.0355)
    assert sweep.detection_area(seeds) > row.detection_area(seeds)
    assert sweep.total_area(3, 12) == pytest.approx(sum(sweep.detection_area(n) for n in (2, 4, 6)))


def test_a_robot_taken_as_a_point_reaches_less_far_and_a_sweep_needs_the_initial_iteration():
    from experiments.runner.macro import ModelSizes, pfsm_model

    sizes = ModelSizes(robot_radius=0.0275, seed_radius=0.008, detection_range=0.024, robot_reach=0.125)
    point = pfsm_model(Experiment(pfsm={"robot_radius": 0.0}).validated(), sizes)
    assert point.geometry.reach == pytest.approx(0.008 + 0.024)
    swept = pfsm_model(Experiment(pfsm={"area_law": "sweep"}).validated(), sizes)
    assert swept.geometry.sweep == pytest.approx(swept.iteration_time() * swept.speed)
    with pytest.raises(ExperimentError, match="time_step"):
        Experiment(pfsm={"area_law": "sweep", "time_step": "following"}).validated()
    with pytest.raises(ExperimentError, match="robot_radius"):
        Experiment(pfsm={"robot_radius": -0.01}).validated()
    with pytest.raises(ValueError, match="sweep"):
        Geometry(seed_radius=0.008, robot_radius=0.0275, detection_range=0.024, sweep=0.1)


def test_the_readings_study_checks_the_claims_under_each_reading(tmp_path):
    from experiments.reproduction.reproduce import reproduce
    from experiments.studies import pfsm_readings

    out = tmp_path / "reproduce"
    reproduce(["fig10"], out, replications=2, duration=60, progress=False)
    result = pfsm_readings.study(out, replications=20)
    assert 1.0 <= result["fitted_scale"] <= 100.0
    labels = [r["reading"] for r in result["readings"]]
    assert labels[:5] == ["row, initial", "row, following", "disc, initial", "sweep, initial",
                          "row, robot as a point"] and "fitted" in labels[5]
    for reading in result["readings"]:
        verdicts = {c["verdict"].split(" at ")[0] for c in reading["claims"]}
        assert verdicts <= {"holds", "fails", "undecided", "not checked"}
    text = pfsm_readings.write(out, result).read_text()
    assert "| claim | row, initial | row, following | disc, initial | sweep, initial | row, robot as a point |" in text
