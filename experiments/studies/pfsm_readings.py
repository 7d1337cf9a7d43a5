"""The PFSM's open readings tested: the paper-table PFSM under each defensible reading of what the paper
leaves open, and which of the paper's claims hold under each.

The paper gives the PFSM's tables but not the law of a cluster's detection area nor the time an iteration
stands for. The readings:

- **row, initial** (the project's default): a cluster is a row of touching seeds, its area grows with its
  size (``pfsm.geometry``); an iteration is half the time a robot at 80 mm/s crosses the mean distance
  between the clusters at the start;
- **row, following**: the iteration recounted as the clusters merge (``time_step = "following"``);
- **disc, initial**: one fixed area per cluster whatever its size (``area_law = "disc"``);
- **sweep, initial**: a cluster met on the path a robot drives in an iteration (``area_law = "sweep"``): its
  area grows with the row's length seen side-on, and the path's;
- **row, robot as a point**: the default with the robot's body left out of the reach (``robot_radius = 0``),
  as the paper's section 2.2 has it ("The robot is represented by a point");
- **row, fitted time scale**: the default with the iteration stretched by the one factor k (the speed
  divided by k) that brings the PFSM's reference curve nearest the 3D reference run's (least squares over
  its recorded moments, k on a logarithmic grid from 1 to 100).

Each reading runs every PFSM setting of a reproduction (``khepera reproduce all``, whose folder holds the 3D
runs), and the claims of ``experiments.reproduction.claims`` are checked with its curves in place of the
paper-table PFSM's, with their verdicts::

    python -m experiments.studies.pfsm_readings out/reproduce [--replications 200]

Writes ``pfsm_readings.md`` and ``pfsm_readings.json`` into the folder (a few minutes: the 7-day runs).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

READINGS = (("row, initial", {}), ("row, following", {"time_step": "following"}),
            ("disc, initial", {"area_law": "disc"}), ("sweep, initial", {"area_law": "sweep"}),
            ("row, robot as a point", {"robot_radius": 0.0}))
SCALES = np.geomspace(1.0, 100.0, 41)


def pfsm_curve(experiment, sizes, options: dict, replications: int | None = None):
    """The paper-table PFSM's curve of ``experiment`` under the reading ``options`` (PFSM options)."""
    from experiments.reproduction.curves import Curve
    from experiments.runner.macro import pfsm_model, simulate_pfsm

    pfsm = {**experiment.pfsm, **options}
    if replications is not None:
        pfsm["replications"] = replications
    experiment = dataclasses.replace(experiment, pfsm=pfsm)
    records = simulate_pfsm(experiment, pfsm_model(experiment, sizes))
    return Curve(records.times, records.mean_cluster_size, experiment.robots, experiment.seeds,
                 records.largest_cluster, records.n_clusters)


def fitted_scale(reference_3d, experiment, sizes, replications: int) -> tuple[float, float]:
    """The factor k, and the RMS of the PFSM's reference mean against the 3D one with it."""
    best = (np.inf, 1.0)
    speed = experiment.pfsm_options().speed
    for k in SCALES:
        curve = pfsm_curve(dataclasses.replace(experiment, pfsm={**experiment.pfsm, "duration": None,
                                                                  "record_every": None}),
                           sizes, {"speed": speed / k}, replications)
        predicted = np.interp(reference_3d.times, curve.times, curve.mean)
        rms = float(np.sqrt(np.nanmean((predicted - reference_3d.mean) ** 2)))
        best = min(best, (rms, float(k)))
    return best[1], best[0]


def study(folder: Path, replications: int | None = None) -> dict:
    """Every reading's verdicts on the claims, with the 3D curves of the reproduction in ``folder``."""
    from experiments.records import RunFolder
    from experiments.reproduction import claims, verdicts
    from experiments.reproduction.curves import load_curve
    from experiments.reproduction.plan import load_plan
    from experiments.runner.macro import ModelSizes

    plan = load_plan(["all"], folder)
    sizes = ModelSizes.measure()
    curves_3d = {}
    for name in plan.names("3d"):
        run = RunFolder(plan.folder("3d", name))
        if run.exists() and run.metadata().get("status") == "finished":
            curves_3d[("3d", name)] = load_curve(run)
    if ("3d", plan.calibrate_on) not in curves_3d:
        raise SystemExit(f"khepera: {folder} holds no finished 3D runs of {plan.calibrate_on}; run khepera "
                         f"reproduce all --out {folder} first")
    reference = plan.experiments[plan.calibrate_on]
    scale, rms = fitted_scale(curves_3d[("3d", plan.calibrate_on)], reference, sizes, replications or 200)
    speed = reference.pfsm_options().speed
    readings = [*READINGS, (f"row, fitted time scale (k = {scale:.3g})", {"speed": speed / scale})]
    table = []
    for label, options in readings:
        curves = dict(curves_3d)
        for name in plan.names("pfsm"):
            curves[("pfsm", name)] = pfsm_curve(plan.experiments[name], sizes, options, replications)
        checked = claims.check_all(plan, curves)
        verdicts.support(plan, curves, checked)
        table.append({"reading": label, "options": options,
                      "claims": [{"figure": c.figure, "where": c.where, "paper": c.paper, "verdict": c.verdict("pfsm"),
                                  "support": c.support.get("pfsm"), "expected": c.expected.get("pfsm"),
                                  "detail": c.results.get("pfsm", (None, ""))[1]}
                                 for c in checked if "pfsm" in c.results]})
        print(f"  {label}: done", file=sys.stderr)
    return {"fitted_scale": scale, "fitted_rms": rms, "readings": table}


def agreements(reading: dict) -> int:
    """How many of the paper's findings on its PFSM the reading reproduces with confidence."""
    return sum(c["expected"] is not None and c["verdict"] == ("holds" if c["expected"] else "fails")
               for c in reading["claims"])


def write(folder: Path, result: dict) -> Path:
    from experiments.records import atomic, write_json

    write_json(folder / "pfsm_readings.json", result)
    readings = result["readings"]
    lines = ["# The PFSM's open readings, tested", "",
             "Written by `python -m experiments.studies.pfsm_readings` from the 3D runs of this reproduction. "
             "Each column is the paper-table PFSM under one reading of what the paper leaves open "
             "(the module's docstring); each cell the verdict on the claim with the share of "
             "resamples in which it holds (`experiments/reproduction/verdicts.py`). A claim the paper makes of "
             "its PFSM is marked *(paper: holds)*.",
             "", f"The fitted time scale: k = {result['fitted_scale']:.3g} (RMS {result['fitted_rms']:.3f} "
             "against the 3D reference mean over 0 to 1200 s).", "",
             "| claim | " + " | ".join(r["reading"] for r in readings) + " |",
             "|---|" + "---|" * len(readings)]
    for i, claim in enumerate(readings[0]["claims"]):
        paper = "" if claim["expected"] is None else f" *(paper: {'holds' if claim['expected'] else 'fails'})*"
        cells = []
        for reading in readings:
            c = reading["claims"][i]
            share = "" if c["support"] is None else f" ({c['support']:.0%})"
            cells.append(c["verdict"] + share)
        lines.append(f"| {claim['where']}: {claim['paper']}{paper} | " + " | ".join(cells) + " |")
    best = max(readings, key=agreements)
    lines += ["", "Findings on the PFSM reproduced with confidence: " + ", ".join(
        f"{r['reading']} {agreements(r)}" for r in readings) + f". Best: {best['reading']}.", ""]
    path = folder / "pfsm_readings.md"
    with atomic(path) as tmp:
        tmp.write_text("\n".join(lines) + "\n")
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("folder", type=Path, help="a reproduction folder (khepera reproduce all --out DIR)")
    parser.add_argument("--replications", type=int, default=None,
                        help="PFSM replications of every setting (default: each file's)")
    args = parser.parse_args(argv)
    path = write(args.folder, study(args.folder, args.replications))
    print(path.read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
