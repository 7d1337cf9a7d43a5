"""Matplotlib without a display, loaded only when a figure is made; the run folder's own figure."""

from __future__ import annotations

from pathlib import Path

import numpy as np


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


def mean_cluster_size(path: Path, times: np.ndarray, values: np.ndarray, title: str, label: str) -> None:
    """Each replication's mean cluster size (rows of ``values``), their mean and +- 1 sd."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    x, xlabel = time_axis(times)
    for row in values:
        ax.plot(x, row, color="C0", alpha=0.25, lw=0.8)
    with np.errstate(invalid="ignore"):
        mean = np.nanmean(values, axis=0)
    ax.plot(x, mean, color="C0", lw=2, label=f"mean of {len(values)} replication(s), {label}")
    if len(values) > 1:
        sd = np.nanstd(values, axis=0, ddof=1)
        ax.fill_between(x, mean - sd, mean + sd, color="C0", alpha=0.2, label="± 1 sd")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("mean cluster size (seeds)")
    ax.set_title(title)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run_figure(folder) -> None:
    """``mean_cluster_size.png`` of a run folder, 3D or PFSM."""
    from experiments.records import timeseries_arrays

    meta = folder.metadata()
    e = meta["experiment"]
    times, columns = timeseries_arrays(folder)
    simulator = "3D simulation" if meta["simulator"] == "3d" else "PFSM"
    title = f"{e['robots']} robots, {e['seeds']} seeds, {e['arena'] * 100:.0f} x {e['arena'] * 100:.0f} cm arena"
    mean_cluster_size(folder.path / "mean_cluster_size.png", times, columns["mean_cluster_size"], title, simulator)
