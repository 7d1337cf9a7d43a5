"""The IR model fitted to a robot's own readings: readings made with known parameters give them back."""

import dataclasses
import json

import numpy as np
import pytest

from experiments.errors import UserError
from experiments.studies import calibrate_ir
from mjsim.ir import IRModel, IRParameters, WallResponse

TRUE = IRModel(dataclasses.replace(IRParameters(), lobe_sigma_deg=18.0, noise_sd=4.0),
               WallResponse(scale=500000.0, threshold=0.0012, offset_mm=2.5, gain_log_sd=0.3, rms_error=0.0))


@pytest.fixture(scope="module")
def readings(tmp_path_factory):
    """A wall met at 21 distances and 9 headings by a robot with the sensors of ``TRUE``, 20 samples each."""
    out = tmp_path_factory.mktemp("ir")
    distances, headings = np.arange(5, 46, 2.0), np.arange(-60, 61, 15.0)
    result, bench = calibrate_ir.measure("wall", distances, headings, 20, np.random.default_rng(7), progress=False,
                                         ir=TRUE)
    calibrate_ir.write_csv(out / "mine.csv", "wall", distances, headings, result)
    return out, bench.sim.ir.gains[0]


def test_the_fit_recovers_the_parameters_within_5_percent(readings):
    out, gains = readings
    summary = calibrate_ir.fit(out / "mine.csv", out / "fit")
    model = summary["model"]
    true, got = TRUE.response, model.response
    assert model.parameters.lobe_sigma_deg == pytest.approx(18.0, rel=0.05)
    assert got.offset_mm == pytest.approx(true.offset_mm, rel=0.05)
    assert got.threshold * got.scale == pytest.approx(true.threshold * true.scale, rel=0.05)
    fitted = summary["sensors_fitted"]
    assert fitted == [0, 1, 2, 3, 4, 5]  # the back sensors never see a wall ahead
    products = got.scale * np.array(summary["gains"])[fitted]  # scale and gains come together
    assert products == pytest.approx(true.scale * gains[fitted], rel=0.05)
    assert got.gain_log_sd == pytest.approx(np.std(np.log(gains[fitted])), rel=0.05)
    assert model.parameters.noise_sd == pytest.approx(4.0, rel=0.05)
    assert summary["rms_error"] < 5.0
    written = json.loads((out / "fit" / "ir_model.json").read_text())
    assert IRModel.from_dict(written) == model
    lines = (out / "fit" / "ir_fit_residuals.csv").read_text().splitlines()
    assert lines[0] == "target,distance_mm,heading_deg,sensor,reading,fitted,residual" and len(lines) == 1 + 21 * 9 * 8
    assert (out / "fit" / "ir_fit.png").stat().st_size > 10000


def test_a_fitted_model_is_what_an_experiment_runs_with(readings, tmp_path):
    from experiments.experiment import Experiment
    from experiments.runner.replication import replication_simulation

    out, _ = readings
    calibrate_ir.fit(out / "mine.csv", tmp_path)
    (tmp_path / "exp.toml").write_text('robots = 1\nseeds = 0\nduration = 1\nir = "ir_model.json"\n')
    experiment = Experiment.from_toml(tmp_path / "exp.toml")
    sim = replication_simulation(experiment, 0)
    assert sim.ir.params.lobe_sigma_deg == pytest.approx(18.0, rel=0.05)
    assert sim.ir.response == IRModel.from_dict(json.loads((tmp_path / "ir_model.json").read_text())).response


@pytest.mark.parametrize("text, says", [
    ("target,distance_mm\nwall,3\n", "no column 'heading_deg'"),
    ("target,distance_mm,heading_deg,sensor,reading\n", "holds no readings"),
    ("target,distance_mm,heading_deg,sensor,reading\ntree,5,0,0,100\n", "target 'tree'"),
    ("target,distance_mm,heading_deg,sensor,reading\nwall,5,0,9,100\n", "sensor 9"),
    ("target,distance_mm,heading_deg,sensor,reading\nwall,5,0,0,nan\n", "reading nan"),
    ("target,distance_mm,heading_deg,sensor,reading\nwall,5,0,0,0\nwall,6,0,0,1023\n", "No sensor has two"),
])
def test_bad_tables_get_one_sentence(tmp_path, text, says):
    (tmp_path / "bad.csv").write_text(text)
    with pytest.raises(UserError, match=says):
        calibrate_ir.fit(tmp_path / "bad.csv", tmp_path / "out")
