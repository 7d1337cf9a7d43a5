"""``khepera reproduce``: the plan of the paper's figures, and a tiny reproduction end to end."""

import csv
import json

import pytest

from experiments.errors import UserError
from experiments.reproduction.plan import FIGURES, load_plan


def test_every_figure_names_files_that_exist_and_shared_runs_run_once(tmp_path):
    plan = load_plan(["all"], tmp_path)
    assert list(plan.figures) == list(FIGURES)
    names = plan.names("3d")
    assert len(names) == len(set(names))
    assert names.count("reference") == 1 and "fig13_long" in names and "fig13_long_single_seed" not in names
    assert "fig13_long_single_seed" in plan.names("pfsm")
    for name, experiment in plan.experiments.items():
        assert experiment.replications == (3 if name.startswith("fig13") else 5), name
    assert plan.experiments["fig13_long"].pfsm_options().duration == 7 * 86400


def test_overrides_reach_every_file_in_both_simulators(tmp_path):
    plan = load_plan(["fig13"], tmp_path, replications=2, duration=90)
    for experiment in plan.experiments.values():
        assert experiment.replications == 2 and experiment.duration == 90
        assert experiment.pfsm_options().duration in (None, 90)
    with pytest.raises(UserError, match="Unknown figure"):
        load_plan(["fig8"], tmp_path)


def test_a_tiny_reproduction_writes_its_figures_report_and_resumes(tmp_path):
    from experiments.reproduction.reproduce import reproduce

    out = tmp_path / "reproduce"
    report = reproduce(["fig10"], out, replications=2, duration=20, progress=False).report
    text = report.read_text()
    assert "## Figure 10" in text and "![fig10](fig10.png)" in text
    assert "## The paper's claims, one by one" in text
    for model in ("3d", "pfsm", "pfsm-following"):
        for name in ("fig10_10_seeds", "reference", "fig10_40_seeds"):
            meta = json.loads((out / model / name / "run.json").read_text())
            assert meta["status"] == "finished" and meta["simulator"] == model.split("-")[0], (model, name)
    assert (out / "fig10.png").stat().st_size > 10000
    with open(out / "fig10.csv") as f:
        rows = list(csv.DictReader(f))
    assert {r["model"] for r in rows} >= {"3d", "pfsm"} and {r["panel"] for r in rows} == {"a", "b"}
    assert {r["configuration"] for r in rows} == {"fig10_10_seeds", "reference", "fig10_40_seeds"}
    before = {p: p.stat().st_mtime_ns for p in out.glob("3d/*/timeseries.csv")}
    reproduce(["fig10"], out, replications=2, duration=20, progress=False)  # resumes: nothing to run again
    assert {p: p.stat().st_mtime_ns for p in out.glob("3d/*/timeseries.csv")} == before
    kept = {p: p.stat().st_mtime_ns for p in out.glob("3d/*/replications/*/timeseries.csv")}
    reproduce(["fig10"], out, replications=3, duration=20, progress=False)  # one more each, the two kept
    assert {p: p.stat().st_mtime_ns for p in kept} == kept
    assert len(list(out.glob("3d/*/replications/2/timeseries.csv"))) == 3
    with pytest.raises(UserError, match="another experiment"):
        reproduce(["fig10"], out, replications=3, duration=30, progress=False)


def test_a_calibration_that_moves_makes_its_pfsms_again(tmp_path, monkeypatch):
    """More replications of the calibration setting give another calibration: the calibrated PFSMs' folders,
    the reproduction's own, are made again rather than refused as another model's."""
    import dataclasses

    import numpy as np
    from test_calibration import GEOMETRY, SURFACE, synthetic_record

    from experiments.reproduction.reproduce import reproduce
    from experiments.runner import macro
    from pfsm import calibrate

    encounters, occupancy = synthetic_record(np.random.default_rng(3))
    base = calibrate(encounters, occupancy, GEOMETRY, SURFACE)
    base.details["source"] = {"folder": "3d/reference", "replications": 2}
    rates = iter([(0.07, 0.05), (0.09, 0.06)])
    monkeypatch.setattr(macro, "calibrate_from",
                        lambda *args, **kwargs: dataclasses.replace(base, encounter_rate=next(rates)))
    out = tmp_path / "reproduce"
    reproduce(["fig10"], out, replications=1, duration=20, progress=False)
    first = json.loads((out / "pfsm-calibrated" / "reference" / "run.json").read_text())
    reproduce(["fig10"], out, replications=1, duration=20, progress=False)
    again = json.loads((out / "pfsm-calibrated" / "reference" / "run.json").read_text())
    assert first["model"]["encounter_rate"] == [0.07, 0.05] and again["model"]["encounter_rate"] == [0.09, 0.06]
    assert again["status"] == "finished"
