"""How sure each verdict on the paper's claims is: the share of other sets of replications, as many, that
would give it.

A claim's check (``claims.check_all``) is a function of the curves, each the mean over a configuration's
replications. Each check is made again ``RESAMPLES`` times on curves standing for other replications of
the same number (``resampled``), and a verdict's support is the share of them in which the claim holds. The
replications drawn for one are spread about their mean by sqrt(n / (n - 1)) (Efron's adjusted bootstrap):
n draws with replacement from n values spread by (n - 1) / n of their variance on average, so the claims
that weigh a difference against the replications' spread would otherwise find the spread a tenth smaller
than it is at 5 replications. They are then moved, all together, by how far the mean of a second such draw
falls from the replications' mean: other replications are not drawn about this mean but about the true
one, which this mean misses by its standard error. Without that shift the share is the plain bootstrap's,
which asks how sure the claim is of these replications (the check's spread is one standard error about
the value found) rather than whether other replications would give it (sqrt 2 standard errors: the errors
of both sets). Measured on 20 December 2026: with the plain bootstrap, re-made from 3D runs whose
trajectories differ (another C library's maths), two of the four verdicts it called sure in 3D became
undecided and two undecided ones sure.

The calibrated PFSMs rest on the calibration setting's 3D runs as well as on their own replications. Given
the calibration's records (``CalibratedRedraw``), each of their resamples is made afresh instead: the
calibration setting's 3D replications drawn with replacement and calibrated on again, then every calibrated
PFSM run again under that calibration with new seeds, as many replications as its figure has. The share then
holds the calibration's uncertainty too. As with the curves, a draw's calibration is taken sqrt(2 n / (n - 1))
times as far from the calibration on all the replications as it lies (``pfsm.calibration.spread_about``:
rates on a log scale, shares on a logit scale), so that it spreads as another set of 3D runs would.

A claim *holds* where that share is at least ``CONFIDENT``, *fails* where it is at most 1 - ``CONFIDENT``,
and is *undecided at N replications* between: more replications would decide it (``khepera reproduce
--undecided-replications N``).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import warnings
from dataclasses import dataclass

import numpy as np

from experiments.reproduction.curves import Curve
from pfsm.calibration import spread_about

RESAMPLES = 400
CONFIDENT = 0.9


def resampled(curve: Curve, rng: np.random.Generator) -> Curve:
    """``curve`` as other replications as many might give it (the module's docstring): its replications
    drawn again with replacement, spread about their mean as much as they are, and moved by how far the mean
    of a second draw falls from theirs (the largest cluster and the number of clusters likewise)."""
    n = curve.replications
    if n < 2:
        return curve
    widen = math.sqrt(n / (n - 1))
    drawn, truth = rng.integers(0, n, size=n), rng.integers(0, n, size=n)
    again = []
    for array in (curve.values, curve.largest.astype(float), curve.clusters.astype(float)):
        with np.errstate(invalid="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # a moment no replication has a value for
            mean = np.nanmean(array, axis=0)
            shift = widen * (np.nanmean(array[truth], axis=0) - mean)
        again.append(mean + shift + widen * (array[drawn] - mean))
    return dataclasses.replace(curve, values=again[0], largest=again[1], clusters=again[2])


def support(plan, curves: dict, claims: list, resamples: int = RESAMPLES, seed: int = 0,
            redraw: CalibratedRedraw | None = None) -> None:
    """Set each claim's ``support`` (model: share of resamples in which it holds, of those it could be
    checked in) and ``replications`` (model: the fewest replications of the 3D or PFSM runs it rests on).

    ``redraw`` (``CalibratedRedraw``) gives the curves it makes afresh for a resample, in place of resampling
    them; where it gives none for a curve it makes, that curve sits the resample out."""
    from experiments.reproduction.claims import check_all

    # the redraws draw from a stream of their own: the other curves' resamples stay those made without them
    rng, redraw_rng = np.random.default_rng(seed), np.random.default_rng([seed, 1])
    held = [{model: [] for model in claim.results} for claim in claims]
    for _ in range(resamples):
        drawn = {key: resampled(curve, rng) for key, curve in curves.items()}
        if redraw:
            fresh = redraw(redraw_rng)
            drawn = {key: fresh.get(key, curve) for key, curve in drawn.items()
                     if key in fresh or key not in redraw.makes}
        again = check_all(plan, drawn)
        for tally, claim in zip(held, again):
            for model, (holds, _) in claim.results.items():
                if holds is not None and model in tally:
                    tally[model].append(bool(holds))
    for claim, tally in zip(claims, held):
        claim.support = {model: float(np.mean(v)) if v else None for model, v in tally.items()}
        for model in claim.results:
            counts = [curves[(model, name)].replications for name in claim.runs(plan) if (model, name) in curves]
            claim.replications[model] = min(counts) if counts else None


@dataclass(frozen=True)
class CalibratedRedraw:
    """For ``support``: the calibrated PFSMs' curves as another calibration and other PFSM replications would
    give them (the module's docstring), from the calibration setting's ``records``
    (``experiments.runner.macro.CalibrationRecords``) and the model sizes."""

    plan: object
    sizes: object
    records: object

    @functools.cached_property
    def estimate(self):
        """The calibration on every replication, which the draws are spread about."""
        return self.records.calibrate()

    @property
    def makes(self) -> frozenset:
        """The curves it gives: (model, name) of every calibrated PFSM of the plan."""
        return frozenset((model, name) for model in ("pfsm-calibrated", "pfsm-interference")
                         for name in self.plan.names(model))

    def __call__(self, rng: np.random.Generator) -> dict:
        """The curves of one draw; none where the draw holds too few encounters to calibrate on."""
        from experiments.reproduction.plan import model_experiment
        from experiments.runner.macro import pfsm_model, simulate_pfsm

        replications = self.records.replications
        n = len(replications)
        try:
            drawn = self.records.calibrate(rng.choice(replications, n).tolist())
        except ValueError:
            return {}
        calibration = spread_about(self.estimate, drawn, math.sqrt(2 * n / (n - 1))) if n > 1 else drawn
        curves = {}
        for model, name in sorted(self.makes):
            if model == "pfsm-interference" and calibration.interference is None:
                continue
            experiment = dataclasses.replace(model_experiment(model, self.plan.experiments[name]),
                                             seed=int(rng.integers(2 ** 31)))
            run = simulate_pfsm(experiment, pfsm_model(experiment, self.sizes, calibration))
            curves[(model, name)] = Curve(times=run.times, values=run.mean_cluster_size, robots=experiment.robots,
                                          seeds=experiment.seeds, largest=run.largest_cluster,
                                          clusters=run.n_clusters)
        return curves


def undecided_runs(plan, claims: list) -> list[str]:
    """The 3D runs behind the claims undecided in 3D: those of their figures."""
    names = []
    for claim in claims:
        if claim.verdict("3d").startswith("undecided"):
            names += [n for n in claim.runs(plan) if n in plan.names("3d")]
    return list(dict.fromkeys(names))


def verdict(holds: bool | None, share: float | None, replications: int | None) -> str:
    """"holds", "fails", "undecided at N replications", or "not checked"."""
    if holds is None or share is None:
        return "not checked"
    if share >= CONFIDENT:
        return "holds"
    if share <= 1 - CONFIDENT:
        return "fails"
    return f"undecided at {replications} replications" if replications else "undecided"
