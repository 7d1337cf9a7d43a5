"""The paper's figures re-made: 3D simulation on the left, PFSM on the right (the paper's tables solid, the
PFSM calibrated on the 3D runs dashed), each curve the mean over replications with a band of +- 1 sd.

Each figure also writes the curves it plots as ``<figure>.csv``:
``figure,panel,model,configuration,time_s,mean,sd,replications``.
"""

from __future__ import annotations

from pathlib import Path

from experiments import plotting
from experiments.records import write_csv
from experiments.reproduction.curves import Curve
from experiments.reproduction.plan import Figure, Plan

CSV_COLUMNS = ["figure", "panel", "model", "configuration", "time_s", "mean", "sd", "replications"]
STYLES = {"pfsm": "-", "pfsm-calibrated": "--", "pfsm-interference": "-.", "pfsm-single-seed": ":"}
PFSM_LABELS = {"pfsm": "paper tables", "pfsm-calibrated": "calibrated", "pfsm-interference": "calibrated, interference"}
PANEL_LETTERS = "abcdef"


def panel_curves(plan: Plan, figure: Figure, curves: dict, row: tuple[str, ...]) -> tuple[list, list]:
    """The (model, name, curve) triples of a row's 3D panel and of its PFSM panel."""
    left = [("3d", name, curves.get(("3d", name))) for name in row]
    right = [(model, name, curves.get((model, name))) for name in row for model in PFSM_LABELS]
    right += [("pfsm-single-seed", name, curves.get(("pfsm", name))) for name in figure.pfsm_only]
    return [c for c in left if c[2] is not None], [c for c in right if c[2] is not None]


def draw(plan: Plan, figure: Figure, curves: dict[tuple[str, str], Curve], out: Path) -> list[str]:
    """Write ``<figure>.png`` and ``<figure>.csv`` into ``out``; returns the file names."""
    plt = plotting.pyplot()
    rows = figure.panel_rows
    fig, axes = plt.subplots(len(rows), 2, figsize=(12, 4.3 * len(rows)), squeeze=False)
    csv_rows = []
    per_teammate = figure.quantity == "per_teammate"
    long_pfsm = bool(figure.pfsm_times)
    ylabel = "gain per teammate, (size - 1) / robots" if per_teammate else "mean cluster size (seeds)"
    colour = {name: f"C{i % 10}" for row in rows for i, name in enumerate(row)}  # rows' pairs alike
    for r, row in enumerate(rows):
        left, right = panel_curves(plan, figure, curves, row)
        for c, (panel, title) in enumerate(((left, "3D simulation"), (right, "PFSM"))):
            ax = axes[r][c]
            letter = PANEL_LETTERS[2 * r + c]
            for model, name, curve in panel:
                if per_teammate:
                    curve = curve.per_teammate()
                x, xlabel = plotting.time_axis(curve.times)
                mean, sd = curve.mean, curve.sd
                if long_pfsm and c == 1:  # minutes to days: a log axis, from the first record on
                    x, xlabel, mean, sd = curve.times[1:] / 3600, "time (h, log scale)", mean[1:], sd[1:]
                    ax.set_xscale("log")
                label = plan.label(name, figure)
                if model == "pfsm-single-seed":
                    label = f"{label}, single-seed clusters"
                elif c == 1:
                    label = f"{label}, {PFSM_LABELS[model]}"
                line_colour = "C7" if model == "pfsm-single-seed" else colour[name]
                ax.plot(x, mean, STYLES.get(model, "-"), color=line_colour, lw=1.6, label=label)
                if curve.replications > 1:
                    ax.fill_between(x, mean - sd, mean + sd, color=line_colour, alpha=0.12, lw=0)
                step = max(1, len(curve.times) // 600)  # the CSV keeps at most about 600 points a curve
                full_mean, full_sd = curve.mean, curve.sd
                for i in range(0, len(curve.times), step):
                    csv_rows.append([figure.name, letter, "pfsm" if model == "pfsm-single-seed" else model, name,
                                     float(curve.times[i]), float(full_mean[i]), float(full_sd[i]),
                                     curve.replications])
                ax.set_xlabel(xlabel)
            ax.set_ylabel(ylabel)
            ax.set_title(f"({letter}) {title}", loc="left")
            ax.grid(alpha=0.3)
            if not per_teammate:
                ax.set_ylim(bottom=0)
            if panel:
                ax.legend(fontsize=7, loc="upper left")
            else:
                ax.text(0.5, 0.5, "not run", transform=ax.transAxes, ha="center", color="grey")
    if not per_teammate and not figure.pfsm_times:  # one scale for a row's 3D and PFSM panels
        for r in range(len(rows)):
            top = max(axes[r][0].get_ylim()[1], axes[r][1].get_ylim()[1])
            axes[r][0].set_ylim(0, top)
            axes[r][1].set_ylim(0, top)
    fig.suptitle(f"Figure {figure.name[3:]}: {figure.caption}", fontsize=10)
    fig.tight_layout()
    plotting.save(fig, out / f"{figure.name}.png", dpi=110)
    plt.close(fig)
    write_csv(out / f"{figure.name}.csv", CSV_COLUMNS, csv_rows)
    return [f"{figure.name}.png", f"{figure.name}.csv"]
