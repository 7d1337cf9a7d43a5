"""Matplotlib without a display, loaded only when a figure is made; the run folder's own figure."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np


MOST_LINES = 50  # replications drawn each as a line; beyond, the spread between them as a band


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def time_axis(times: np.ndarray) -> tuple[np.ndarray, str]:
    """Times in the unit that reads best: seconds, hours or days."""
    span = float(times[-1]) if len(times) else 0.0
    if span > 3 * 86400:
        return times / 86400, "time (days)"
    if span > 3 * 3600:
        return times / 3600, "time (h)"
    return times, "time (s)"


def mean_cluster_size(path: Path, times: np.ndarray, values: np.ndarray, title: str, label: str,
                      more: dict[str, np.ndarray] | None = None) -> None:
    """Each replication's mean cluster size (rows of ``values``), their mean and +- 1 sd; below it, a panel
    like it for each of ``more`` (a measure's own columns, by name)."""
    plt = pyplot()
    more = more or {}
    fig, axes = plt.subplots(1 + len(more), 1, figsize=(7, 4.5 + 2.6 * len(more)), sharex=True, squeeze=False)
    x, xlabel = time_axis(times)
    panels = [("mean cluster size (seeds)", values, True)] + [(name, v, False) for name, v in more.items()]
    for ax, (ylabel, rows, first) in zip(axes[:, 0], panels):
        with np.errstate(invalid="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # a moment no replication has a value for
            mean = np.nanmean(rows, axis=0)
            sd = np.nanstd(rows, axis=0, ddof=1) if len(rows) > 1 else None
            if len(rows) > MOST_LINES:
                low, high = np.nanpercentile(rows, [5, 95], axis=0)
        if len(rows) > MOST_LINES:  # a band: a thousand lines would hide each other, and take seconds to draw
            ax.fill_between(x, low, high, color="C0", alpha=0.12, lw=0, label="5 to 95 % of the replications")
        else:
            for row in rows:
                ax.plot(x, row, color="C0", alpha=0.25, lw=0.8)
        ax.plot(x, mean, color="C0", lw=2, label=f"mean of {len(rows)} replication(s), {label}")
        if sd is not None:
            ax.fill_between(x, mean - sd, mean + sd, color="C0", alpha=0.2, label="± 1 sd")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        if first:
            ax.set_title(title)
            ax.set_ylim(bottom=0)
            ax.legend(loc="upper left")
    axes[-1, 0].set_xlabel(xlabel)
    fig.tight_layout()
    save(fig, path, dpi=120)
    plt.close(fig)


def save(fig, path: Path, **options) -> None:
    """``fig.savefig`` to a PNG, whole or not at all (under ``name.partial.png`` until it is whole)."""
    from experiments.records import atomic

    with atomic(Path(path)) as tmp:
        fig.savefig(tmp, format="png", **options)


def run_figure(folder, experiment=None, series=None, simulator: str | None = None) -> None:
    """``mean_cluster_size.png`` of a run folder, 3D or PFSM: the mean cluster size, and the experiment's own
    measures where it has any. ``series``: the folder's time series as ``records.timeseries_arrays`` reads
    it, where the caller has it in memory; ``simulator``: "3d" or "pfsm", by default what ``run.json`` says."""
    from experiments.records import TIMESERIES_COLUMNS, timeseries_arrays

    meta = folder.metadata() if experiment is None or simulator is None else {}
    e = meta["experiment"] if experiment is None else experiment.to_dict()
    times, columns = timeseries_arrays(folder) if series is None else series
    simulator = "3D simulation" if (simulator or meta["simulator"]) == "3d" else "PFSM"
    title = f"{e['robots']} robots, {e['seeds']} seeds, {e['arena'] * 100:.0f} x {e['arena'] * 100:.0f} cm arena"
    more = {name: values for name, values in columns.items() if name not in TIMESERIES_COLUMNS}
    mean_cluster_size(folder.path / "mean_cluster_size.png", times, columns["mean_cluster_size"], title, simulator,
                      more)
