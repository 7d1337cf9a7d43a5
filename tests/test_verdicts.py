"""Verdicts with their uncertainty: the share of other sets of replications, as many, that a claim holds in."""

import math

import numpy as np
import pytest

from experiments.reproduction import claims, verdicts
from experiments.reproduction.curves import Curve
from experiments.reproduction.plan import load_plan

TIMES = np.arange(0.0, 1201.0, 10.0)


def curve(seeds: int, taus: list[float], gain: float = 1.5) -> Curve:
    """Replications rising as 1 + gain (1 - exp(-t / tau)), one tau each."""
    values = np.array([1 + gain * (1 - np.exp(-TIMES / tau)) for tau in taus])
    flat = np.ones_like(values)
    return Curve(TIMES, values, robots=3, seeds=seeds, largest=flat, clusters=flat)


def fig10(ten_seed_taus: list[float], tmp_path):
    plan = load_plan(["fig10"], tmp_path)
    names = {plan.experiments[n].seeds: n for n in plan.figures["fig10"].runs}
    curves = {("3d", names[10]): curve(10, ten_seed_taus), ("3d", names[20]): curve(20, [700.0] * 5),
              ("3d", names[40]): curve(40, [900.0] * 5, gain=1.2)}
    checked = claims.check_all(plan, curves)
    verdicts.support(plan, curves, checked)
    return plan, {c.paper[:30]: c for c in checked}


def test_a_clear_difference_holds_in_every_resample(tmp_path):
    _, found = fig10([80.0, 90.0, 100.0, 110.0, 120.0], tmp_path)
    early = found["With ten seeds the real robots"]
    assert early.support["3d"] == 1.0 and early.verdict("3d") == "holds"
    assert early.replications["3d"] == 5
    assert found["With the real robots, 40 seeds"].verdict("3d") == "holds"  # its slope is lower
    assert found["In the PFSM the number of seed"].verdict("pfsm") == "not checked"  # no PFSM curves


def test_replications_that_disagree_leave_the_verdict_undecided(tmp_path):
    plan, found = fig10([60.0, 70.0, 80.0, 3000.0, 3000.0], tmp_path)  # two replications never level off
    early = found["With ten seeds the real robots"]
    assert 0.1 < early.support["3d"] < 0.9, early.support
    assert early.verdict("3d") == "undecided at 5 replications"
    assert set(verdicts.undecided_runs(plan, list(found.values()))) == set(plan.figures["fig10"].runs)


def test_the_verdict_words():
    assert verdicts.verdict(True, 0.95, 5) == "holds"
    assert verdicts.verdict(False, 0.02, 5) == "fails"
    assert verdicts.verdict(True, 0.6, 5) == "undecided at 5 replications"
    assert verdicts.verdict(None, None, 5) == "not checked"


def test_the_conclusions_claims_rest_on_figures_9_and_10(tmp_path):
    plan = load_plan(["fig9", "fig10"], tmp_path)
    noise = [0.0, 0.02, -0.02, 0.01, -0.01]

    def group(name: str, tau: float) -> Curve:
        e = plan.experiments[name]
        values = np.array([1 + (1.5 + n) * (1 - np.exp(-TIMES / tau)) for n in noise])
        flat = np.ones_like(values)
        return Curve(TIMES, values, robots=e.robots, seeds=e.seeds, largest=flat, clusters=flat)

    names = list(dict.fromkeys(plan.figures["fig9"].runs + plan.figures["fig10"].runs))
    alike = {("3d", n): group(n, 500.0) for n in names}
    differ = {("3d", n): group(n, 200.0 * (1 + i)) for i, n in enumerate(names)}
    for curves, holds in ((alike, False), (differ, True)):
        found = {c.paper[:20]: c for c in claims.check_all(plan, curves) if c.section == "Conclusion"}
        crucial, five = found["The number of robots"], found["Five replications of"]
        assert crucial.results["3d"][0] is holds, crucial.results["3d"]
        assert five.results["3d"][0] is True  # spreads of a few per cent
        assert set(crucial.runs(plan)) == set(names)


def test_resampled_replications_keep_the_spread_of_the_replications():
    values = np.array([[1.0], [2.0], [2.5], [3.0], [4.5]])
    flat = np.ones_like(values)
    original = Curve(np.array([0.0]), values, robots=3, seeds=20, largest=flat, clusters=flat)
    rng = np.random.default_rng(0)
    again = [verdicts.resampled(original, rng) for _ in range(4000)]
    assert np.mean([c.sd[0] ** 2 for c in again]) == pytest.approx(original.sd[0] ** 2, rel=0.03)  # plain: 0.8
    # other replications' mean misses this one's by the errors of both: sqrt(2) standard errors (plain: 0.9)
    error = original.sd[0] / math.sqrt(5)
    assert np.std([c.mean[0] for c in again]) == pytest.approx(math.sqrt(2) * error, rel=0.05)
    assert np.mean([c.mean[0] for c in again]) == pytest.approx(original.mean[0], abs=0.05 * error)


def test_the_five_replications_claim_weighs_five_whatever_the_number_run(tmp_path):
    plan = load_plan(["all"], tmp_path)
    values = np.tile(np.array([[2 - 1.27], [2 + 1.27]] * 5), (1, len(TIMES)))  # 10 replications, sd 1.34
    flat = np.ones_like(values)
    names = list(dict.fromkeys(n for f in plan.figures.values() for n in f.runs))
    curves = {("3d", n): Curve(TIMES, values, robots=3, seeds=20, largest=flat, clusters=flat) for n in names}
    wide = curves[("3d", "reference")]
    assert wide.relative_error() < 0.25 < wide.relative_error(replications=5)  # 21 % with 10, 30 % with 5
    five = next(c for c in claims.check_all(plan, curves) if c.paper.startswith("Five replications"))
    assert five.results["3d"][0] is False, five.results
    assert "fig13_long" not in five.runs(plan)  # the paper's long experiment had three


class GivenRedraw:
    """A stand-in for ``verdicts.CalibratedRedraw`` that gives the same curves in every resample."""

    def __init__(self, makes, curves):
        self.makes, self.curves = frozenset(makes), curves

    def __call__(self, rng):
        return self.curves


def test_curves_made_afresh_replace_their_resamples_and_leave_the_others_alone(tmp_path):
    plan = load_plan(["fig10"], tmp_path)
    names = {plan.experiments[n].seeds: n for n in plan.figures["fig10"].runs}

    def figure(model, ten_seed_taus):
        return {(model, names[10]): curve(10, ten_seed_taus), (model, names[20]): curve(20, [700.0] * 5),
                (model, names[40]): curve(40, [900.0] * 5, gain=1.2)}

    disagreeing = [60.0, 70.0, 80.0, 3000.0, 3000.0]
    curves = {**figure("3d", disagreeing), **figure("pfsm-calibrated", disagreeing)}
    clear = figure("pfsm-calibrated", [80.0, 90.0, 100.0, 110.0, 120.0])

    def early(redraw):
        checked = claims.check_all(plan, curves)
        verdicts.support(plan, curves, checked, resamples=100, redraw=redraw)
        return next(c for c in checked if c.paper.startswith("With ten seeds the real robots"))

    alone, afresh, missing = early(None), early(GivenRedraw(clear, clear)), early(GivenRedraw(clear, {}))
    assert 0.1 < alone.support["pfsm-calibrated"] < 0.9
    assert afresh.support["pfsm-calibrated"] == 1.0
    assert missing.support["pfsm-calibrated"] is None  # a draw that could not calibrate sits out
    assert alone.support["3d"] == afresh.support["3d"] == missing.support["3d"]


def test_a_calibrated_redraw_calibrates_on_a_draw_and_runs_every_calibrated_pfsm_afresh(tmp_path):
    from test_calibration import GEOMETRY, synthetic_record

    from experiments.runner.macro import CalibrationRecords, ModelSizes

    plan = load_plan(["fig10"], tmp_path, replications=2, duration=120)
    drawn = [synthetic_record(np.random.default_rng(10 + r)) for r in (0, 1)]  # two replications

    def table(which, keys):
        rows = [(r, *row) for r, record in enumerate(drawn) for row in record[which]]
        return {key: np.array(column) for key, column in zip(("replication", *keys), zip(*rows))}

    tables = {"encounters": table(0, ("carrying", "cluster_size", "outcome", "clusters_present")),
              "occupancy": table(1, ("carrying", "n_clusters", "seeds_on_floor", "robot_seconds"))}
    records = CalibrationRecords(experiment=plan.experiments["reference"], geometry=GEOMETRY, reach=0.12,
                                 min_count=10, encounters=tables["encounters"], occupancy=tables["occupancy"],
                                 poses=None, note="no poses")
    doubled = records.calibrate([0, 0])
    once = records.calibrate([0])
    exposure = [c.details["exposure"]["with_seed"]["encounters"] for c in (doubled, once)]
    assert exposure[0] == 2 * exposure[1]  # a replication drawn twice counts twice
    assert doubled.encounter_rate == pytest.approx(once.encounter_rate)
    redraw = verdicts.CalibratedRedraw(plan, ModelSizes.measure(), records)
    first, second = redraw(np.random.default_rng(0)), redraw(np.random.default_rng(1))
    assert set(first) == {("pfsm-calibrated", n) for n in plan.names("pfsm-calibrated")}  # no interference: no poses
    for key, made in first.items():
        assert made.replications == 2 and made.times[-1] == 120
        assert not np.array_equal(made.values, second[key].values)
