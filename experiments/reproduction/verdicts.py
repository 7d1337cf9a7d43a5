"""How sure each verdict on the paper's claims is: the share of bootstrap resamples of the replications in
which it comes out the same.

A claim's check (``claims.check_all``) is a function of the curves, each the mean over a configuration's
replications. Drawing every configuration's replications again with replacement, as many as it has, and
checking again ``RESAMPLES`` times gives the share of resamples in which the claim holds: the chance that
other replications of the same number would give the same verdict. The replications drawn are spread
about their mean by sqrt(n / (n - 1)) (Efron's adjusted bootstrap): n draws with replacement from n values
spread by (n - 1) / n of their variance on average, so the claims that weigh a difference against the
replications' spread would otherwise find the spread a tenth smaller than it is at 5 replications. A claim
*holds* where that share is at least ``CONFIDENT``, *fails* where it is at most 1 - ``CONFIDENT``, and is
*undecided at N replications* between: more replications would decide it (``khepera reproduce
--undecided-replications N``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from experiments.reproduction.curves import Curve

RESAMPLES = 400
CONFIDENT = 0.9


def resampled(curve: Curve, rng: np.random.Generator) -> Curve:
    """``curve`` with its replications drawn again with replacement, as many as it has, their values spread
    about the mean so that their variance is on average the replications' (the module's docstring)."""
    n = curve.replications
    pick = rng.integers(0, n, size=n)
    values = curve.values[pick]
    if n > 1:
        values = curve.mean + math.sqrt(n / (n - 1)) * (values - curve.mean)
    return dataclasses.replace(curve, values=values, largest=curve.largest[pick], clusters=curve.clusters[pick])


def support(plan, curves: dict, claims: list, resamples: int = RESAMPLES, seed: int = 0) -> None:
    """Set each claim's ``support`` (model: share of resamples in which it holds, of those it could be
    checked in) and ``replications`` (model: the fewest replications of the 3D or PFSM runs it rests on)."""
    from experiments.reproduction.claims import check_all

    rng = np.random.default_rng(seed)
    held = [{model: [] for model in claim.results} for claim in claims]
    for _ in range(resamples):
        again = check_all(plan, {key: resampled(curve, rng) for key, curve in curves.items()})
        for tally, claim in zip(held, again):
            for model, (holds, _) in claim.results.items():
                if holds is not None and model in tally:
                    tally[model].append(bool(holds))
    for claim, tally in zip(claims, held):
        claim.support = {model: float(np.mean(v)) if v else None for model, v in tally.items()}
        for model in claim.results:
            counts = [curves[(model, name)].replications for name in claim.runs(plan) if (model, name) in curves]
            claim.replications[model] = min(counts) if counts else None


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
