"""``report.md``: the whole reproduction in one page, every number in it computed from the run folders."""

from __future__ import annotations

import math
import os
import platform
from datetime import date
from pathlib import Path


from experiments.records import atomic
from experiments.reproduction.claims import Claim
from experiments.reproduction.verdicts import CONFIDENT, RESAMPLES
from experiments.reproduction.curves import Curve
from experiments.reproduction.plan import CALIBRATED, MODEL_NAMES, MODELS, Plan
from experiments.reproduction.predictions import EXPECTED_REPLICATIONS, SWEEP_REPLICATIONS
from pfsm import PAPER_CONSTRUCTION, PAPER_DESTRUCTION

PAPER_ROBOTS_ERROR, PAPER_PFSM_ERROR = 0.25, 0.20


def pick_times(times: tuple[float, ...], curve: Curve | None) -> list[float]:
    """The figure's fixed times that the curve covers, and its end if the figure's are beyond it."""
    if curve is None:
        return list(times)
    end = float(curve.times[-1])
    kept = [t for t in times if t <= end + 1e-9]
    if not kept or kept[-1] < end - 1e-9 and end < max(times):
        kept.append(end)
    return kept


def table_at(curve: Curve | None, times: list[float]) -> list[str]:
    if curve is None:
        return ["-"] * len(times)
    return [f"{curve.at(t):.2f} ± {curve.at(t, curve.sd):.2f}" for t in times]


def _verdict(claim: Claim, model: str) -> str:
    """The verdict, and the share of resamples behind it."""
    word, share = claim.verdict(model), claim.support.get(model)
    return word if share is None else f"{word} (it holds in {share:.0%} of {RESAMPLES} resamples)"


def _agreement(claim: Claim, model: str) -> str:
    word, expected = claim.verdict(model), claim.expected.get(model)
    if expected is None or word not in ("holds", "fails"):
        return ""
    return ", as the paper found" if (word == "holds") == expected else ", unlike the paper"


def write(path: Path, plan: Plan, curves: dict[tuple[str, str], Curve], claims: list[Claim],
          calibration: dict | None, model_info: dict, sweep: list[tuple[float, list[float]]] | None,
          expected: list[dict], command: str, wall_time_s: float, files: list[str], failures: list[str],
          notes: list[str] = (), shares: list[dict] = (), budgets: list[dict] = ()) -> None:
    lines: list[str] = []
    add = lines.append
    add("# Martinoli and Mondada's clustering experiment, reproduced")
    add("")
    add(f"Written by `{command}` on {date.today().isoformat()}, on {platform.platform()} with "
        f"{os.cpu_count()} cores, in {wall_time_s / 60:.1f} minutes of wall time for what this invocation ran "
        f"(runs already in the folder were kept). Every number below is computed from the run folders beside "
        f"this file; rerun the command to remake it.")
    add("")
    if failures:
        add(f"**{len(failures)} run(s) failed** and are missing below: " + "; ".join(failures))
        add("")
    for note in notes:
        add(f"**{note}**")
        add("")
    add("## The models")
    add("")
    add("- **3D simulation** (`3d/`): the MuJoCo Khepera model with the paper's subsumption controller, "
        "standing in for the paper's robots (`khepera run`).")
    geo = model_info.get("geometry", {})
    if geo:
        add(f"- **PFSM with the paper's tables** (`pfsm/`, `khepera pfsm`): Tables 1 and 2, extended beyond them "
            f"with P(n) = 1 / (a + b (n - 1)) fitted from size 2 up (construction a = {model_info['construction_fit'][0]:.3f}, "
            f"b = {model_info['construction_fit'][1]:.3f}; destruction a = {model_info['destruction_fit'][0]:.3f}, "
            f"b = {model_info['destruction_fit'][1]:.3f}; Table 1's lost size 10 becomes "
            f"{model_info['construction'][10]:.3f}). A robot, a point, finds a cluster of n seeds in a row when "
            f"its centre lands within R = {geo['reach'] * 1000:.1f} mm of one of the seeds: the robot's radius "
            f"{geo['robot_radius'] * 1000:.1f} mm and the seed's {geo['seed_radius'] * 1000:.1f} mm read from "
            f"the MJCF, and {geo['detection_range'] * 1000:.1f} mm, the distance from its body at which the 3D "
            f"model's IR sensors notice a seed at the controller's threshold. The detection area is "
            f"a(n) = pi R^2 + 2 R (n - 1) {geo['seed_spacing'] * 1000:.0f} mm: {model_info['area_1'] * 1e4:.1f} cm^2 "
            f"for a lone seed. An iteration lasts half the time a robot at 80 mm/s takes to cross sqrt(surface / "
            f"clusters), counting the clusters at the start: {model_info['iteration_time_s']:.3f} s in the "
            f"reference setting. Following the clusters as they merge instead (`pfsm-following/`) charges twice "
            f"for fewer finds, which the shrinking detection areas already make rarer: see below.")
    add("- **PFSM calibrated on the 3D runs** (`pfsm-calibrated/`, `khepera pfsm --calibrate-from`): the tables "
        "and encounter rates measured in the 3D runs of the reference setting, used unchanged for every other "
        "setting.")
    add("- **PFSM calibrated on the 3D runs, with interference** (`pfsm-interference/`, `khepera pfsm "
        "--calibrate-from ... --interference`): the same calibration with its rates and tables taken at each "
        "setting's interference between robots, measured in the same 3D runs and carried to the setting by the "
        "number of robots and the surface (see below). Beyond the paper, as its later literature did.")
    add("")
    add("Relative error, as the paper computes it: the standard error of the mean over the replications, "
        "relative to the mean, the largest over all recorded moments from 1 s on.")
    add("")
    for figure in plan.figures.values():
        add(f"## Figure {figure.name[3:]}: {figure.caption}")
        add("")
        add(f"![{figure.name}]({figure.name}.png)")
        add("")
        per_teammate = figure.quantity == "per_teammate"
        what = "Gain per teammate, (mean cluster size - 1) / robots" if per_teammate else "Mean cluster size"
        add(f"Curves: [`{figure.name}.csv`]({figure.name}.csv). {what} (mean ± sd over replications):")
        add("")
        for models, names, times in (("3d",), figure.runs, figure.times), \
                (("pfsm", *CALIBRATED), list(figure.runs) + list(figure.pfsm_only),
                 figure.pfsm_times or figure.times):
            sample = next((curves.get((m, n)) for m in models for n in names if curves.get((m, n)) is not None), None)
            chosen = pick_times(times, sample)
            add("| configuration | model | replications | " + " | ".join(f"{t:g} s" for t in chosen)
                + " | relative error |")
            add("|---|---|---|" + "---|" * len(chosen) + "---|")
            for name in names:
                for model in models:
                    if model in CALIBRATED and name in figure.pfsm_only:
                        continue
                    curve = curves.get((model, name))
                    if curve is None:
                        continue
                    error = curve.relative_error()  # of the mean cluster size, the paper's measure
                    if per_teammate:
                        curve = curve.per_teammate()
                    label = plan.label(name, figure) + (", single-seed clusters" if name in figure.pfsm_only else "")
                    error_text = f"{error:.0%}" if math.isfinite(error) else "-"
                    add(f"| {label} (`{name}`) | {MODEL_NAMES[model]} | {curve.replications} | "
                        + " | ".join(table_at(curve, chosen)) + f" | {error_text} |")
            add("")
    add("## Relative errors against the paper's")
    add("")
    for model, bound, who in (("3d", PAPER_ROBOTS_ERROR, "its robots"), ("pfsm", PAPER_PFSM_ERROR, "its PFSM"),
                              ("pfsm-calibrated", PAPER_PFSM_ERROR, "its PFSM"),
                              ("pfsm-interference", PAPER_PFSM_ERROR, "its PFSM")):
        errors = {n: c.relative_error() for (m, n), c in curves.items() if m == model}
        errors = {n: e for n, e in errors.items() if math.isfinite(e)}
        if errors:
            worst = max(errors, key=errors.get)
            under = sum(e < bound for e in errors.values())
            add(f"- {MODEL_NAMES[model]}: largest {errors[worst]:.0%} (`{worst}`); {under} of {len(errors)} "
                f"configurations under the {bound:.0%} the paper reports for {who}.")
    add("")
    if calibration:
        add("## The PFSM calibrated on the 3D runs")
        add("")
        source = calibration.get("source", {})
        add(f"Estimated by `khepera pfsm --calibrate-from {source.get('folder', '')}` from "
            f"{source.get('replications', '?')} replications: [`calibration.json`](calibration.json). A size with "
            f"fewer than {calibration['min_count']} encounters takes the fitted P(n) (marked *); intervals are "
            f"Wilson 95 %.")
        add("")
        add("| size | found carrying | built | share [95 %] | used | Table 1 | found empty | took | share [95 %] "
            "| used | Table 2 |")
        add("|---|---|---|---|---|---|---|---|---|---|---|")
        tables = calibration["tables"]
        sizes = sorted({int(s) for t in tables.values() for s in t["by_size"]})
        for n in sizes:
            cells = []
            for name, paper in (("construction", PAPER_CONSTRUCTION), ("destruction", PAPER_DESTRUCTION)):
                row = tables[name]["by_size"].get(str(n))
                given = f"{paper[n]:.2f}" if n < len(paper) else "-"
                if row is None:
                    cells += ["0", "0", "-", "-", given]
                else:
                    mark = "" if row["source"] == "measured" else "*"
                    cells += [str(row["found"]), str(row["changed"]),
                              f"{row['share']:.2f} [{row['ci95'][0]:.2f}, {row['ci95'][1]:.2f}]",
                              f"{row['used']:.2f}{mark}", given]
            add(f"| {n} | " + " | ".join(cells) + " |")
        add("")
        for name in ("construction", "destruction"):
            fit = tables[name]["fit"]
            add(f"- {name.capitalize()} fit: a = {fit['a']:.3f}, b = {fit['b']:.3f}.")
        rate = calibration["encounter_rate"]
        exposure = calibration["exposure"]
        paper_rate = 1.0 / model_info["iteration_time_s"] if model_info.get("iteration_time_s") else float("nan")
        add(f"- Encounter rate, per robot-second per unit of relative detection area: "
            f"{rate['without_seed']:.4f} [{rate['ci95_without_seed'][0]:.4f}, {rate['ci95_without_seed'][1]:.4f}] "
            f"without a seed ({exposure['without_seed']['encounters']} encounters in "
            f"{exposure['without_seed']['robot_seconds']:.0f} robot-s), {rate['with_seed']:.4f} "
            f"[{rate['ci95_with_seed'][0]:.4f}, {rate['ci95_with_seed'][1]:.4f}] with one "
            f"({exposure['with_seed']['encounters']} in {exposure['with_seed']['robot_seconds']:.0f} robot-s). "
            f"The paper's rule (a robot lands somewhere new every iteration) amounts to 1 / iteration = "
            f"{paper_rate:.3f}: the 3D robots find clusters {paper_rate / max(1e-12, rate['without_seed']):.0f} "
            f"times less often, because most of their time goes to discriminating, handling seeds, avoiding and "
            f"turning, which the PFSM's iteration leaves out.")
        lone = calibration["lone_drops"]
        add(f"- Lone drops (a seed set down away from every cluster): {lone['count']} in "
            f"{lone['carrying_robot_seconds']:.0f} carrying robot-s, {calibration['lone_drop_rate']:.5f} per s.")
        add("")
        add("Encounter rate against the clusters present (per robot-second), measured and as the detection-area "
            "model has it:")
        add("")
        add("| clusters present | robot-s | encounters | measured | model |")
        add("|---|---|---|---|---|")
        for row in calibration["rate_by_clusters_present"]:
            if row["robot_seconds"] >= 30:
                add(f"| {row['clusters_present']} | {row['robot_seconds']:.0f} | {row['encounters']} | "
                    f"{row['observed_rate']:.4f} | {row['model_rate']:.4f} |")
        add("")
        if calibration.get("encounters_by_size"):
            _encounters_by_size(add, calibration)
        if calibration.get("interference"):
            _interference(add, calibration["interference"], shares)
        if expected:
            add("How well each PFSM predicts the 3D simulation: the largest relative error of its mean against "
                "the 3D mean at every minute from 5 minutes to the end of the 3D runs. "
                f"*Expected*: the PFSM's mean over {EXPECTED_REPLICATIONS} replications, its own spread gone; "
                "*plotted*: over the replications of the figures. Targets: 20 % for the calibrated PFSM in the "
                "reference setting, on which it is calibrated; for the PFSM with interference, 15 % on every "
                "20-minute setting and 25 % on the 2-hour run. The other settings each predicts unchanged.")
            add("")
            add("| configuration | 3D replications | paper's tables, expected | calibrated, expected | "
                "with interference, expected | 3D standard error there | calibrated, plotted |")
            add("|---|---|---|---|---|---|---|")
            for row in expected:
                cells = [str(curves[("3d", row["name"])].replications)]
                for key in ("paper", "calibrated", "interference"):
                    cells.append(f"{row[key][0]:.0%} (at {row[key][1]:.0f} s)" if key in row else "-")
                cells.append(f"{row['noise']:.0%}" if "noise" in row else "-")
                plotted = row.get("plotted")
                cells.append(f"{plotted[0]:.0%} (at {plotted[1]:.0f} s)" if plotted else "-")
                add(f"| `{row['name']}`{' (calibrated on)' if row['calibrated_on'] else ''} | " + " | ".join(cells)
                    + " |")
            add("")
            judged = [(row, curves[("3d", row["name"])].times[-1] > 1200 + 1e-9) for row in expected
                      if "interference" in row]
            if judged:
                short = [row for row, long in judged if not long]
                within = [row for row in short if row["interference"][0] <= 0.15]
                add(f"With interference: {len(within)} of {len(short)} 20-minute settings within 15 %"
                    + "".join(f"; `{row['name']}` {row['interference'][0]:.0%} (target 25 %)"
                              for row, long in judged if long) + ".")
                add("")
        if budgets:
            _time_budgets(add, budgets, {row["name"]: row["pickups"] for row in expected})
    following = [(n, curves.get(("pfsm", n)), curves.get(("pfsm-following", n))) for n in plan.names("pfsm-following")]
    following = [(n, a, b) for n, a, b in following if a is not None and b is not None]
    if following:
        add("## Iterations of a fixed time, or following the clusters")
        add("")
        add("The paper converts iterations into time with the mean distance between clusters, without saying "
            "whether it is the initial one. Fixed (the default) against following the clusters as they merge, "
            "mean cluster size at the end:")
        add("")
        add("| configuration | fixed | following |")
        add("|---|---|---|")
        for name, a, b in following:
            add(f"| `{name}` ({a.times[-1]:g} s) | {a.mean[-1]:.2f} | {b.mean[-1]:.2f} |")
        add("")
    if sweep:
        add("## The single-seed probability")
        add("")
        add("The paper gives no value for the probability of building single-seed clusters; "
            "`fig13_long_single_seed.toml` takes 0.11 (see that file). The 7-day PFSM with other values "
            f"(mean cluster size, mean over {SWEEP_REPLICATIONS} replications):")
        add("")
        add("| single-seed probability | 20 min | 40 min | 2 h | 1 day | 7 days |")
        add("|---|---|---|---|---|---|")
        for value, row in sweep:
            add(f"| {value:g} | " + " | ".join(f"{v:.2f}" for v in row) + " |")
        add("")
    if claims:
        add("## The paper's claims, one by one")
        add("")
        add(f"Each verdict comes with the share of {RESAMPLES} resamples in which the claim holds, each standing for "
            "other replications as many: the replications drawn again with replacement, and moved by how far the "
            "mean of a second draw falls from theirs, as other replications scatter about the true mean. The "
            "calibrated PFSMs are made again in each: calibrated anew on the calibration setting's 3D replications "
            "drawn with replacement, then run anew, so that their shares hold the calibration's uncertainty "
            f"(`experiments/reproduction/verdicts.py`). It *holds* from {CONFIDENT:.0%}, *fails* up to "
            f"{1 - CONFIDENT:.0%}, and is *undecided* between, where more replications would decide it "
            "(`--undecided-replications N`).")
        add("")
        about_robots = [claim for claim in claims if "3d" in claim.expected]
        confident = [c for c in about_robots if c.verdict("3d") in ("holds", "fails")]
        add("Of the paper's findings on its robots, the 3D simulation " + (
            "supports with confidence: " + "; ".join(
                f"{c.where.lower()}, \"{c.paper.rstrip('.')}\" ({c.verdict('3d')}"
                f"{_agreement(c, '3d')})" for c in confident) if confident else "decides none with confidence")
            + f"; {len(about_robots) - len(confident)} of {len(about_robots)} are undecided or not checked.")
        add("")
        for claim in claims:
            add(f"**{claim.where}.** {claim.paper} *Criterion:* {claim.criterion}")
            add("")
            for model, (_, detail) in claim.results.items():
                add(f"- {MODEL_NAMES[model]}: {_verdict(claim, model)}{_agreement(claim, model)}. {detail}.")
            add("")
    add("## Files")
    add("")
    add("Figures and their curves: " + ", ".join(f"`{f}`" for f in files) + ". Run folders: "
        + ", ".join(f"`{m}/`" for m in MODELS) + ".")
    with atomic(path) as tmp:
        tmp.write_text("\n".join(lines) + "\n")


def _encounters_by_size(add, calibration: dict) -> None:
    """How often the calibration runs' robots found a cluster of each size, against the detection-area law."""
    rows = [r for r in calibration["encounters_by_size"]
            if r["without_seed"]["encounters"] + r["with_seed"]["encounters"] >= 5]
    add("Encounters by the size of the cluster found, from the poses of the calibration runs (every second): "
        "the encounters with a cluster of n seeds per second of a robot and such a cluster on the floor, over a "
        "lone seed's, against the detection-area law's a(n) / a(1), by which the PFSM draws the cluster a robot "
        "finds:")
    add("")
    add("| size | law | without a seed: encounters | measured | with a seed: encounters | measured |")
    add("|---|---|---|---|---|---|")
    for row in rows:
        cells = [f"{row['law']:.2f}"]
        for state in ("without_seed", "with_seed"):
            found = row[state]
            cells += [str(found["encounters"]), "-" if found["relative"] is None else f"{found['relative']:.2f}"]
        add(f"| {row['size']} | " + " | ".join(cells) + " |")
    add("")
    ratios = [row[s]["relative"] / row["law"] for row in rows if row["size"] > 1
              for s in ("without_seed", "with_seed") if row[s]["relative"] is not None]
    if ratios:
        add(f"Clusters of {rows[1]['size']} to {rows[-1]['size']} seeds are found {min(ratios):.1f} to "
            f"{max(ratios):.1f} times as often, against a lone seed, as the law has it (sizes with 5 encounters or "
            "more). The calibrated PFSM takes the law's shape.")
        add("")
    budget = calibration.get("time_budget")
    if budget:
        per = budget["seconds_per_encounter"]
        add(f"Where the calibration runs' robots spent their time: {budget['searching']:.0%} searching, "
            f"{budget['with_clusters']:.0%} with clusters (from leaving the search for an encounter to taking it "
            f"up again: {per[0]:.1f} s an encounter without a seed, {per[1]:.1f} s with one), "
            f"{budget['otherwise']:.0%} otherwise (walls, other robots, deadlocks).")
        add("")


def _time_budgets(add, budgets: list[dict], pickups: dict) -> None:
    """Where each 3D setting's robots spent their time: what the PFSM's constant rates leave out; beside it
    the pick-ups per robot by the end, in 3D and as the PFSM with interference expects them."""
    add("Where the 3D robots' time went, setting by setting (the shares of robot-time, from the poses every "
        "second, as for the calibration runs above). The calibrated PFSM's encounter rates are per robot-second, "
        "whatever share of it goes to clusters or to walls and other robots: it takes every setting's robots to "
        "share their time as the calibration runs' did. Beside it, the pick-ups per robot by the end of the 3D "
        "runs, in 3D and as the PFSM with interference expects them (its mean over "
        f"{EXPECTED_REPLICATIONS} replications):")
    add("")
    add("| configuration | robots | seeds | surface (m^2) | searching | with clusters | otherwise | "
        "s per encounter, without / with a seed | pick-ups per robot, 3D / PFSM |")
    add("|---|---|---|---|---|---|---|---|---|")
    for row in budgets:
        per = row["seconds_per_encounter"]
        made = pickups.get(row["name"], {})
        taken = (f"{made['3d']:.1f} / {made['interference']:.1f}" if "interference" in made else "-")
        add(f"| `{row['name']}`{' (calibrated on)' if row['calibrated_on'] else ''} | {row['robots']} | "
            f"{row['seeds']} | {row['surface']:.2f} | {row['searching']:.0%} | {row['with_clusters']:.0%} | "
            f"{row['otherwise']:.0%} | " + " / ".join("-" if v is None else f"{v:.1f}" for v in per)
            + f" | {taken} |")
    add("")


def _interference(add, found: dict, shares: list[dict]) -> None:
    """The interference measured in the calibration runs, and its law against every 3D setting."""
    counts = found["counts"]
    add(f"**Interference** (`pfsm.interference`). A robot is *near* another while their centres are within "
        f"{found['distance_m'] * 1000:.1f} mm, where the 3D model's IR sensors notice another robot at the "
        f"controller's threshold. In the calibration runs ({found['robots']} robots in "
        f"{found['surface_m2']:.2f} m^2) a robot spent {found['share_near']:.1%} of its time near another, which "
        f"gives kappa = {found['kappa_m2'] * 1e4:.0f} cm^2 in the law pi = 1 - exp(-kappa (N - 1) / S). Alone and "
        f"near, the quantities of the calibrated PFSM:")
    add("")
    add("| | alone | near another robot |")
    add("|---|---|---|")
    add(f"| robot-s without / with a seed | {counts['alone']['robot_seconds'][0]:.0f} / "
        f"{counts['alone']['robot_seconds'][1]:.0f} | {counts['near']['robot_seconds'][0]:.0f} / "
        f"{counts['near']['robot_seconds'][1]:.0f} |")
    for k, what in ((0, "without a seed"), (1, "with a seed")):
        add(f"| encounter rate {what} | {found['encounter_rate_alone'][k]:.4f} "
            f"({counts['alone']['encounters'][k]}) | {found['encounter_rate_near'][k]:.4f} "
            f"({counts['near']['encounters'][k]}) |")
    for key, k, what in (("construction_factor", 1, "builds"), ("destruction_factor", 0, "takes")):
        add(f"| {what}, observed / by the calibrated table | {found[key][0]:.2f} ({counts['alone']['changes'][k]} / "
            f"{counts['alone']['changes_by_table'][k]:.1f}) | {found[key][1]:.2f} ({counts['near']['changes'][k]} / "
            f"{counts['near']['changes_by_table'][k]:.1f}) |")
    add(f"| lone drops per carrying robot-s | {found['lone_drop_rate_alone']:.5f} ({counts['alone']['lone_drops']}) "
        f"| {found['lone_drop_rate_near']:.5f} ({counts['near']['lone_drops']}) |")
    add("")
    if shares:
        add("The law against the share measured in every setting's 3D runs (it is fitted on the calibration setting "
            "alone):")
        add("")
        add("| configuration | robots | surface (m^2) | measured | law |")
        add("|---|---|---|---|---|")
        for row in shares:
            add(f"| `{row['name']}`{' (calibrated on)' if row['calibrated_on'] else ''} | {row['robots']} | "
                f"{row['surface']:.2f} | {row['measured']:.3f} | {row['law']:.3f} |")
        add("")
