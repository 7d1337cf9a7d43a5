"""The curves a reproduction compares: each configuration's mean over replications, read from its run folder."""

from __future__ import annotations

import bisect
import functools
from dataclasses import dataclass

import numpy as np

from experiments.records import RunFolder, timeseries_arrays


@dataclass(frozen=True)
class Curve:
    """One configuration in one model: ``values`` (replications, times) of a quantity at ``times``
    (ascending). Its arrays are not to be changed once it is made: its mean and spread are computed once, on
    first use (a verdict reads them at many moments, in hundreds of resamples)."""

    times: np.ndarray
    values: np.ndarray
    robots: int
    seeds: int
    largest: np.ndarray  # largest cluster, (replications, times)
    clusters: np.ndarray  # number of clusters, (replications, times)

    @property
    def replications(self) -> int:
        return self.values.shape[0]

    @functools.cached_property
    def mean(self) -> np.ndarray:
        with np.errstate(invalid="ignore"):
            return np.nanmean(self.values, axis=0)

    @functools.cached_property
    def sd(self) -> np.ndarray:
        if self.replications < 2:
            return np.zeros(len(self.times))
        with np.errstate(invalid="ignore"):
            return np.nanstd(self.values, axis=0, ddof=1)

    def at(self, t: float, of: np.ndarray | None = None) -> float:
        """``of`` (default: the mean) at the recorded moment nearest ``t`` (the earlier of two as near)."""
        moments = self._moments
        i = bisect.bisect_left(moments, t)
        if i == len(moments) or (i > 0 and t - moments[i - 1] <= moments[i] - t):
            i -= 1
        return float((self.mean if of is None else of)[i])

    @functools.cached_property
    def _moments(self) -> list[float]:
        return self.times.tolist()

    def relative_error(self, start: float = 1.0, replications: int | None = None) -> float:
        """The paper's relative error: the standard error of the mean over replications relative to the mean,
        the largest over the recorded moments from ``start`` on (NaN with one replication). With
        ``replications``, that of a mean over so many, the spread estimated from all the curve has."""
        if self.replications < 2:
            return float("nan")
        keep = self.times >= start
        with np.errstate(invalid="ignore", divide="ignore"):
            error = self.sd[keep] / np.sqrt(replications or self.replications) / self.mean[keep]
        return float(np.nanmax(error)) if np.any(np.isfinite(error)) else float("nan")

    def per_teammate(self) -> "Curve":
        """(mean cluster size - 1) / robots: what each robot added to the scattered start."""
        return Curve(self.times, (self.values - 1.0) / self.robots, self.robots, self.seeds, self.largest,
                     self.clusters)


def load_curve(folder: RunFolder) -> Curve | None:
    """The folder's mean cluster size curve, or None when it holds no finished run."""
    if not (folder.path / "timeseries.csv").exists() or not folder.exists():
        return None
    meta = folder.metadata()
    times, columns = timeseries_arrays(folder)
    e = meta["experiment"]
    return Curve(times=times, values=columns["mean_cluster_size"], robots=e["robots"], seeds=e["seeds"],
                 largest=columns["largest_cluster"], clusters=columns["n_clusters"])


def saturation_time(curve: Curve, share: float = 0.9) -> float:
    """When the mean curve first reaches ``share`` of its gain at the end (1 + share (F_end - 1)), F_end being
    its mean over the last 5 % of the time: how soon a group levels off."""
    mean = curve.mean
    tail = curve.times >= curve.times[-1] * 0.95
    end = float(np.nanmean(mean[tail]))
    if not np.isfinite(end) or end <= 1.0:
        return float("nan")
    reached = np.flatnonzero(mean >= 1.0 + share * (end - 1.0))
    return float(curve.times[reached[0]]) if len(reached) else float(curve.times[-1])
