"""The paper's claims about its figures (section 3) and its conclusion's (section 4), each checked in every
model by a stated criterion.

A claim about the paper's robots is checked in the 3D simulation, which stands for them, and also in the
PFSM, where the paper says what it found there. Each check returns whether the claim holds (None when the
runs it needs are missing or too short) and the figures behind the verdict.

Criteria, with F(t) a group's mean over replications of the mean cluster size and se its standard error:

- *saturation time* t90: when F first reaches 90 % of its gain at the end (``curves.saturation_time``);
- *within the spread*: two curves differ by no more than twice the standard error of their difference,
  sqrt(se_a^2 + se_b^2), at every one of the figure's fixed times.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from experiments.reproduction.curves import Curve, saturation_time
from experiments.reproduction.plan import Plan

MODELS_CHECKED = ("3d", "pfsm", "pfsm-calibrated", "pfsm-interference")
PFSMS_CHECKED = MODELS_CHECKED[1:]


@dataclass
class Claim:
    figure: str  # the figure whose runs it rests on
    paper: str  # what the paper says
    criterion: str
    results: dict = field(default_factory=dict)  # model -> (holds: bool | None, detail: str)
    expected: dict = field(default_factory=dict)  # model -> what the paper found there (True/False), if it says
    support: dict = field(default_factory=dict)  # model -> share of resamples it holds in (verdicts)
    replications: dict = field(default_factory=dict)  # model -> the fewest replications of the runs it rests on
    section: str = ""  # where the paper says it, when not beside its figure
    also: tuple[str, ...] = ()  # other figures whose runs it rests on

    @property
    def where(self) -> str:
        return self.section or f"Figure {self.figure[3:]}"

    def runs(self, plan) -> list[str]:
        """The experiment files of the figures it rests on."""
        names = []
        for figure in (self.figure, *self.also):
            names += [*plan.figures[figure].runs, *plan.figures[figure].pfsm_only]
        return list(dict.fromkeys(names))

    def verdict(self, model: str) -> str:
        """"holds", "fails", "undecided at N replications" or "not checked" (``verdicts``)."""
        from experiments.reproduction.verdicts import verdict

        return verdict(self.results.get(model, (None, ""))[0], self.support.get(model),
                       self.replications.get(model))


def _se(curve: Curve, t: float) -> float:
    return curve.at(t, curve.sd) / math.sqrt(max(1, curve.replications))


def _in_se(a: Curve, b: Curve, t: float) -> float:
    """a(t) - b(t) over the standard error of their difference."""
    return (a.at(t) - b.at(t)) / max(1e-9, math.hypot(_se(a, t), _se(b, t)))


def _by_robots(plan, curves, model: str, names) -> list[tuple[int, Curve]] | None:
    """(robots, curve) of each of the runs ``names`` in ``model``, or None when one is missing."""
    found = [(plan.experiments[n].robots, curves.get((model, n))) for n in names]
    return None if any(c is None for _, c in found) else found


def _t90_text(items) -> str:
    return ", ".join(f"{label} {t:.0f} s" for label, t in items).replace("1 robots", "1 robot")


def check_all(plan: Plan, curves: dict) -> list[Claim]:
    claims = []
    names = set(plan.figures)
    if "fig9" in names:
        claims += [_groups_saturate_first(plan, curves), *_pfsm_like_robots(plan, curves)]
    if "fig10" in names:
        claims += _ten_seeds(plan, curves)
    if "fig11" in names:
        claims.append(_density(plan, curves))
    if "fig12" in names:
        claims.append(_superlinearity(plan, curves))
    if "fig13" in names:
        claims += _long(plan, curves)
    if {"fig9", "fig10"} <= names:
        claims += _conclusion(plan, curves)
    return claims


def _groups_saturate_first(plan, curves) -> Claim:
    figure = plan.figures["fig9"]
    claim = Claim("fig9", "With the real robots the groups of 4 and 5 saturate more rapidly than the smaller "
                  "groups (interference); in the PFSM they do not.",
                  "t90 of 4 and 5 robots below the t90 of every group of 1 to 3 robots.",
                  expected={"3d": True, "pfsm": False})
    for model in MODELS_CHECKED:
        found = _by_robots(plan, curves, model, figure.runs)
        if found is None:
            claim.results[model] = (None, "runs missing")
            continue
        t90 = {robots: saturation_time(c) for robots, c in found}
        big = [t90[k] for k in (4, 5) if k in t90]
        small = [t90[k] for k in (1, 2, 3) if k in t90]
        holds = bool(big and small and max(big) < min(small))
        claim.results[model] = (holds, "t90: " + _t90_text((f"{k} robots", t) for k, t in sorted(t90.items())))
    return claim


SIMILAR = 0.25  # "quite similar": within this share of the 3D curve
SLIGHTLY = 0.25  # "slightly greater": by no more than this share


def _pfsm_like_robots(plan, curves) -> list[Claim]:
    """Figure 9's main sentence, each PFSM against the 3D simulation (which stands for the real robots)."""
    figure = plan.figures["fig9"]
    similar = Claim("fig9", "The PFSM's plot is quite similar to the real robots'.",
                    f"for every group of 1 to 5 robots and at every fixed time, the PFSM's F within {SIMILAR:.0%} of "
                    "the 3D simulation's.", expected={"pfsm": True})
    greater = Claim("fig9", "The real robots' fitness is slightly greater than the PFSM's, the 3-robot group's "
                    "substantially.",
                    f"at the last fixed time the 3D F above the PFSM's for at least 4 of the 5 groups, by at most "
                    f"{SLIGHTLY:.0%} but for 3 robots, whose excess is the largest.", expected={"pfsm": True})
    robots3d = _by_robots(plan, curves, "3d", figure.runs)
    for model in PFSMS_CHECKED:
        found = _by_robots(plan, curves, model, figure.runs)
        if found is None or robots3d is None:
            similar.results[model] = greater.results[model] = (None, "runs missing")
            continue
        worst, where = 0.0, ""
        excess = {}
        for (robots, real), (_, pfsm) in zip(robots3d, found):
            for t in figure.times:
                gap = abs(pfsm.at(t) / real.at(t) - 1)
                if gap > worst:
                    worst, where = gap, f"{robots} robots at {t:.0f} s"
            excess[robots] = real.at(figure.times[-1]) / pfsm.at(figure.times[-1]) - 1
        similar.results[model] = (worst <= SIMILAR, f"largest difference {worst:.0%} ({where})")
        above = sum(e > 0 for e in excess.values())
        others = [e for k, e in excess.items() if k != 3]
        holds = (above >= 4 and all(e <= SLIGHTLY for e in others if e > 0) and 3 in excess
                 and excess[3] >= max(others, default=-np.inf))
        greater.results[model] = (bool(holds), f"3D against PFSM at {figure.times[-1]:.0f} s: " + ", ".join(
            f"{k} robots {e:+.0%}" for k, e in sorted(excess.items())))
    return [similar, greater]


def _ten_seeds(plan, curves) -> list[Claim]:
    figure = plan.figures["fig10"]
    first = Claim("fig10", "With ten seeds the real robots' fitness rises fast but saturates after about 300 s.",
                  "t90 of 10 seeds at most 450 s, and below the t90 of 20 and 40 seeds.",
                  expected={"3d": True})
    second = Claim("fig10", "In the PFSM the number of seeds changes the slope only slightly.",
                   "F at the last fixed time of 10 and 40 seeds within 25 % of 20 seeds'.",
                   expected={"pfsm": True})
    forty = Claim("fig10", "With the real robots, 40 seeds lower the slope.",
                  "the mean gain per second, (F - 1) / t at the last fixed time, of 40 seeds below that of 20 seeds.",
                  expected={"3d": True})
    for model in MODELS_CHECKED:
        found = {plan.experiments[n].seeds: curves.get((model, n)) for n in figure.runs}
        if any(c is None for c in found.values()) or not {10, 20, 40} <= set(found):
            first.results[model] = second.results[model] = (None, "runs missing")
            continue
        t90 = {k: saturation_time(c) for k, c in found.items()}
        holds = t90[10] <= 450 and t90[10] < min(t90[20], t90[40])
        first.results[model] = (holds, "t90: " + _t90_text((f"{k} seeds", t) for k, t in sorted(t90.items())))
        end = min(float(c.times[-1]) for c in found.values())
        values = {k: c.at(end) for k, c in found.items()}
        spread = max(abs(values[10] / values[20] - 1), abs(values[40] / values[20] - 1))
        second.results[model] = (spread <= 0.25, f"F({end:.0f} s): " + ", ".join(
            f"{k} seeds {v:.2f}" for k, v in sorted(values.items())) + f"; largest difference {spread:.0%}")
        slope = {k: (values[k] - 1) / end for k in (20, 40)}
        forty.results[model] = (slope[40] < slope[20], f"(F - 1) / t at {end:.0f} s: 20 seeds "
                                f"{slope[20] * 3600:.2f} an hour, 40 seeds {slope[40] * 3600:.2f}")
    return [first, second, forty]


def _density(plan, curves) -> Claim:
    figure = plan.figures["fig11"]
    claim = Claim("fig11", "Doubling the robots, the seeds and the surface gives the same fitness: the differences "
                  "are negligible given the repeatability, in the robots and in the PFSM.",
                  "each pair (1 and 2, 3 and 6, 5 and 10 robots) within the spread at every fixed time.",
                  expected={"3d": True, "pfsm": True})
    small, large = figure.panel_rows
    for model in MODELS_CHECKED:
        pairs = [(curves.get((model, a)), curves.get((model, b))) for a, b in zip(small, large)]
        if any(a is None or b is None for a, b in pairs):
            claim.results[model] = (None, "runs missing")
            continue
        details, agree = [], 0
        for (a, b), name in zip(pairs, small):
            times = [t for t in figure.times if t <= min(a.times[-1], b.times[-1]) + 1e-9]
            worst = max((abs(_in_se(a, b, t)) for t in times), default=float("nan"))
            agree += worst <= 2
            details.append(f"{a.robots} vs {b.robots} robots: largest difference {worst:.1f} se")
        claim.results[model] = (agree == len(pairs), f"{agree} of {len(pairs)} pairs within the spread ("
                                + "; ".join(details) + ")")
    return claim


def _superlinearity(plan, curves) -> Claim:
    figure = plan.figures["fig12"]
    claim = Claim("fig12", "No superlinearity: a robot in a group never does better than the robot alone "
                  "(in the robots, 4 and 5 are sublinear).",
                  "no group's gain per teammate above the single robot's by more than twice the standard error "
                  "of their difference, at any fixed time.", expected={"3d": True, "pfsm": True})
    for model in MODELS_CHECKED:
        found = _by_robots(plan, curves, model, figure.runs)
        if found is None:
            claim.results[model] = (None, "runs missing")
            continue
        one = next((c.per_teammate() for k, c in found if k == 1), None)
        if one is None:
            claim.results[model] = (None, "no single robot")
            continue
        worst, where = -np.inf, ""
        for k, c in found:
            if k == 1:
                continue
            team = c.per_teammate()
            for t in figure.times:
                if t > team.times[-1] + 1e-9:
                    continue
                excess = _in_se(team, one, t)
                if excess > worst:
                    worst, where = excess, f"{k} robots at {t:.0f} s"
        ratios = ", ".join(f"{k} robots {c.per_teammate().at(figure.times[-1]) / max(1e-9, one.at(figure.times[-1])):.2f}"
                           for k, c in found if k != 1)
        claim.results[model] = (worst <= 2, f"gain per teammate against the single robot's at "
                                            f"{figure.times[-1]:.0f} s: {ratios}; largest excess {worst:.1f} se "
                                            f"({where})")
    return claim


def _long(plan, curves) -> list[Claim]:
    figure = plan.figures["fig13"]
    name = figure.runs[0]
    saturate = Claim("fig13", "In the long experiment the real robots' fitness saturates after about 3000 s.",
                     "t90 at most 4500 s in the 2-hour runs.", expected={"3d": True})
    curve = curves.get(("3d", name))
    if curve is None or curve.times[-1] < 3000:
        saturate.results["3d"] = (None, "the 3D runs are missing or shorter than 3000 s")
    else:
        t90 = saturation_time(curve)
        saturate.results["3d"] = (t90 <= 4500, f"t90 {t90:.0f} s; F at 3000 s {curve.at(3000):.2f}, at the end "
                                               f"{curve.mean[-1]:.2f}")
    one = Claim("fig13", "In 7 days the PFSM gathers the seeds towards a single cluster.",
                "at the end, on average at most 1.5 clusters, and the largest holds 90 % of the seeds or more.",
                expected={"pfsm": True})
    days = Claim("fig13", "The PFSM needs days (about 7 in the paper's figure 13b) to gather the seeds into one "
                 "cluster.",
                 "the first recorded moment with on average at most 1.5 clusters comes after 1 day and within 7.",
                 expected={"pfsm": True})
    for model in PFSMS_CHECKED:
        c = curves.get((model, name))
        if c is None:
            one.results[model] = days.results[model] = (None, "runs missing")
            continue
        clusters, largest = float(np.mean(c.clusters[:, -1])), float(np.mean(c.largest[:, -1]))
        holds = clusters <= 1.5 and largest >= 0.9 * c.seeds
        one.results[model] = (holds, f"after {c.times[-1] / 86400:.1f} days: {clusters:.2f} clusters, the largest "
                                     f"{largest:.1f} of {c.seeds} seeds, mean size {c.mean[-1]:.2f}")
        reached = np.flatnonzero(np.mean(c.clusters, axis=0) <= 1.5)
        if not len(reached):
            days.results[model] = (False, f"not within {c.times[-1] / 86400:.1f} days")
            continue
        t = float(c.times[reached[0]])
        days.results[model] = (86400 < t <= 7 * 86400, f"at {t / 3600:.1f} h ({t / 86400:.2f} days)")
    stays = Claim("fig13", "With single-seed clusters the PFSM's fitness stops growing after about 40 minutes and "
                  "the mean cluster size stays about 3.",
                  "from 40 minutes to the end the mean stays between 2 and 4 and ends within 1 of its value at "
                  "40 minutes.", expected={"pfsm": True})
    if figure.pfsm_only:
        c = curves.get(("pfsm", figure.pfsm_only[0]))
        if c is None or c.times[-1] < 2400:
            stays.results["pfsm"] = (None, "the single-seed run is missing or shorter than 40 minutes")
        else:
            late = c.mean[c.times >= 2400]
            holds = bool(np.all((late >= 2) & (late <= 4)) and abs(late[-1] - late[0]) <= 1)
            stays.results["pfsm"] = (holds, f"F at 40 minutes {late[0]:.2f}, lowest {late.min():.2f} and highest "
                                            f"{late.max():.2f} after it, {late[-1]:.2f} at the end")
    return [saturate, one, days, stays]


PAPER_ERROR_BOUND = 0.25  # "whose upper limit was set in these experiments to 25%"
PAPER_REPLICATIONS = 5  # of each 20-minute experiment


def _conclusion(plan, curves) -> list[Claim]:
    """Section 4's statements that the runs can check."""
    crucial = Claim("fig9", "The number of robots and the number of seeds play a crucial role in the evolution of "
                    "the team fitness.",
                    "among figure 9's groups (1 to 5 robots) and among figure 10's (10, 20, 40 seeds), some two "
                    "differ by more than twice the standard error of their difference at some fixed time.",
                    expected={"3d": True, "pfsm": True}, section="Conclusion", also=("fig10",))
    # the 20-minute experiments, which the paper replicated five times (its long one, three times)
    five = Claim("fig9", "Five replications of each experiment keep the relative error under its upper limit of "
                 "25 %.", f"every 20-minute configuration's relative error with {PAPER_REPLICATIONS} replications "
                 f"(the standard error of a mean over {PAPER_REPLICATIONS} over the mean, the largest from 1 s on; "
                 f"the spread from all its replications) at most {PAPER_ERROR_BOUND:.0%}.",
                 expected={"3d": True}, section="Conclusion", also=tuple(f for f in plan.figures
                                                                         if f not in ("fig9", "fig13")))
    for model in MODELS_CHECKED:
        families = [[curves.get((model, n)) for n in plan.figures[f].runs] for f in ("fig9", "fig10")]
        if any(c is None for family in families for c in family):
            crucial.results[model] = (None, "runs missing")
        else:
            details, found = [], 0
            for family, what in zip(families, ("robots", "seeds")):
                times = [t for t in plan.figures["fig9"].times if t <= min(c.times[-1] for c in family) + 1e-9]
                worst, where = 0.0, ""
                for i, a in enumerate(family):
                    for b in family[i + 1:]:
                        for t in times:
                            gap = abs(_in_se(a, b, t))
                            if gap > worst:
                                label = (f"{a.robots} and {b.robots} robots" if what == "robots"
                                         else f"{a.seeds} and {b.seeds} seeds")
                                worst, where = gap, f"{label} at {t:.0f} s"
                found += worst > 2
                details.append(f"{what}: largest difference {worst:.1f} se ({where})")
            crucial.results[model] = (found == 2, "; ".join(details))
    runs = [(name, curves[("3d", name)]) for name in five.runs(plan)
            if ("3d", name) in curves and curves[("3d", name)].replications >= PAPER_REPLICATIONS]
    if runs:
        errors = {name: c.relative_error(replications=PAPER_REPLICATIONS) for name, c in runs}
        worst = max(errors, key=errors.get)
        five.results["3d"] = (errors[worst] <= PAPER_ERROR_BOUND, f"largest {errors[worst]:.0%} ({worst}), over "
                              f"{len(errors)} configurations")
    else:
        five.results["3d"] = (None, "no 3D configuration with 5 replications or more")
    return [crucial, five]

