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


def test_the_readings_study_checks_the_claims_under_each_reading(tmp_path):
    from experiments.reproduction.reproduce import reproduce
    from experiments.studies import pfsm_readings

    out = tmp_path / "reproduce"
    reproduce(["fig10"], out, replications=2, duration=60, progress=False)
    result = pfsm_readings.study(out, replications=20)
    assert 1.0 <= result["fitted_scale"] <= 100.0
    labels = [r["reading"] for r in result["readings"]]
    assert labels[:3] == ["row, initial", "row, following", "disc, initial"] and "fitted" in labels[3]
    for reading in result["readings"]:
        verdicts = {c["verdict"].split(" at ")[0] for c in reading["claims"]}
        assert verdicts <= {"holds", "fails", "undecided", "not checked"}
    text = pfsm_readings.write(out, result).read_text()
    assert "| claim | row, initial | row, following | disc, initial |" in text
