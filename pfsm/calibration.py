"""Micro to macro: the PFSM's tables and encounter rates estimated from what a 3D run recorded.

From the encounters (every discrimination that ended at a cluster of seeds: whether the robot carried a
seed, the cluster's size, and whether it built on it, took a seed from it or left it) and the robots'
occupancy (robot-seconds spent carrying or not, with how many clusters and seeds on the floor):

- **tables**: for each size n, the share of the clusters of n seeds found by a carrying robot that it built
  on (construction), and by a robot without a seed that it took a seed from (destruction), with a Wilson
  95 % interval. A size with fewer than ``min_count`` encounters falls back to P(n) = 1 / (a + b (n - 1)),
  fitted by least squares on P over every size from 2 up with at least one encounter, each weighted by its
  number of encounters (``pfsm.tables``); size 1 keeps its share whenever it has an encounter at all;
- **encounter rates**: for each carrying state, encounters per robot-second per unit of relative detection
  area, k = (encounters) / sum over the occupancy of robot-seconds x (total detection area / surface): the
  PFSM's first random process in rate form, ``PFSM(encounter_rate=...)``. The rate binned by the number of
  clusters present shows how well the detection-area model follows the 3D robots;
- **lone drops**: seeds a carrying robot set down away from every cluster (recorded as built on a cluster of
  size 0, the empty floor), per second of carrying robot time: ``PFSM(lone_drop_rate=...)``.

Encounters with a cluster called an obstacle count as found and left, as in the paper's tables.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from pfsm.geometry import Geometry
from pfsm.interference import Interference
from pfsm.tables import FIT_FROM_SIZE, InverseLinear, Table

OUTCOMES = ("built", "took", "left")
Z95 = 1.959963984540054


@dataclass(frozen=True)
class Calibration:
    """Estimated tables and rates, with the counts they rest on."""

    construction: Table
    destruction: Table
    counts: dict  # "construction" / "destruction": per size {found, changed, share, ci, used, source}
    encounter_rate: tuple[float, float]  # (without a seed, with a seed), per robot-s per relative area
    encounter_rate_ci: tuple[tuple[float, float], tuple[float, float]]
    lone_drop_rate: float
    details: dict  # exposures, rate by clusters present, lone drops, min_count, geometry
    interference: Interference | None = None  # measured beside the rest where the runs had 2 robots or more

    def to_dict(self) -> dict:
        return {
            "tables": {name: {"by_size": self.counts[name],
                              "fit": {"a": table.fit.a, "b": table.fit.b,
                                      "form": "P(n) = 1 / (a + b (n - 1))"}}
                       for name, table in (("construction", self.construction),
                                           ("destruction", self.destruction))},
            "encounter_rate": {"without_seed": self.encounter_rate[0], "with_seed": self.encounter_rate[1],
                               "ci95_without_seed": list(self.encounter_rate_ci[0]),
                               "ci95_with_seed": list(self.encounter_rate_ci[1]),
                               "unit": "encounters per robot-second per unit of detection area / surface"},
            "lone_drop_rate": self.lone_drop_rate,
            **self.details,
            **({"interference": self.interference.to_dict()} if self.interference else {}),
        }

    @classmethod
    def from_dict(cls, content: dict) -> "Calibration":
        """The calibration ``to_dict`` wrote (the ``calibration.json`` of ``khepera pfsm --calibrate-from``).

        Raises:
          ValueError: for content that is not such a calibration.
        """
        try:
            tables = []
            for name in ("construction", "destruction"):
                entry = content["tables"][name]
                by_size = entry["by_size"]
                size_max = max(int(s) for s in by_size)
                given = [math.nan] * (size_max + 1)
                for size, row in by_size.items():
                    if str(int(size)) != str(size) or int(size) < 0:
                        raise ValueError(f"the {name} table has a size {size!r}, not a whole number")
                    if row["source"] == "measured":
                        given[int(size)] = _share(row["used"], f"the {name} share of size {size}")
                given[0] = 0.0
                a, b = (_finite(entry["fit"][k], f"the {name} fit's {k}") for k in ("a", "b"))
                tables.append(Table(name=name, given=tuple(given), fit=InverseLinear(a, b)))
            rate = content["encounter_rate"]
            rates = [_finite(rate[k], f"the encounter rate {k}") for k in ("without_seed", "with_seed")]
            lone = _finite(content["lone_drop_rate"], "the lone-drop rate")
            if min(rates + [lone]) < 0:
                raise ValueError("a rate is negative")
            return cls(construction=tables[0], destruction=tables[1],
                       counts={n: content["tables"][n]["by_size"] for n in ("construction", "destruction")},
                       encounter_rate=(rates[0], rates[1]),
                       encounter_rate_ci=(tuple(rate["ci95_without_seed"]), tuple(rate["ci95_with_seed"])),
                       lone_drop_rate=lone,
                       details={k: v for k, v in content.items()
                                if k not in ("tables", "encounter_rate", "lone_drop_rate", "interference")},
                       interference=Interference.from_dict(content["interference"]) if "interference" in content
                       else None)
        except (KeyError, TypeError, ValueError) as error:
            raise ValueError(f"not a PFSM calibration ({type(error).__name__}: {error})") from None


def _finite(value, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{what} is {value!r}, not a finite number")
    return float(value)


def _share(value, what: str) -> float:
    value = _finite(value, what)
    if not 0.0 <= value <= 1.0:
        raise ValueError(f"{what} is {value:g}, not a share from 0 to 1")
    return value


def wilson_interval(successes: int, trials: int) -> tuple[float, float]:
    """The Wilson score 95 % interval of a binomial share."""
    if trials == 0:
        return (0.0, 1.0)
    p = successes / trials
    denominator = 1 + Z95 ** 2 / trials
    centre = (p + Z95 ** 2 / (2 * trials)) / denominator
    half = Z95 * math.sqrt(p * (1 - p) / trials + Z95 ** 2 / (4 * trials ** 2)) / denominator
    return (max(0.0, centre - half), min(1.0, centre + half))


def rate_interval(events: int, exposure: float) -> tuple[float, float]:
    """An approximate 95 % interval of a Poisson rate (log-normal, with a floor of half an event)."""
    if exposure <= 0:
        return (0.0, math.inf)
    rate = max(events, 0.5) / exposure
    spread = Z95 / math.sqrt(max(events, 0.5))
    return (0.0 if events == 0 else rate * math.exp(-spread), rate * math.exp(spread))


def calibrate(encounters, occupancy, geometry: Geometry, surface: float, min_count: int = 10) -> Calibration:
    """Estimate the tables and rates.

    Args:
      encounters: rows (carrying: bool, cluster_size: int, outcome: str, clusters_present: int); size 0
        with outcome "built" is a lone drop.
      occupancy: rows (carrying: bool, n_clusters: int, seeds_on_floor: int, robot_seconds: float).
      geometry: the sizes for the detection areas; surface: the arena's, m^2.
      min_count: sizes with fewer encounters take the fitted value.

    Raises:
      ValueError: when there are too few encounters to estimate a table.
    """
    encounters = [(bool(c), int(n), str(o), int(k)) for c, n, o, k in encounters]
    occupancy = [(bool(c), int(k), int(f), float(s)) for c, k, f, s in occupancy]
    unknown = {o for _, _, o, _ in encounters} - set(OUTCOMES)
    if unknown:
        raise ValueError(f"unknown encounter outcome {sorted(unknown)[0]!r}; known: {', '.join(OUTCOMES)}")
    tables, counts = [], {}
    for name, carrying, outcome in (("construction", True, "built"), ("destruction", False, "took")):
        sizes = sorted({n for c, n, _, _ in encounters if c == carrying and n >= 1})
        if 1 not in sizes or len([n for n in sizes if n >= FIT_FROM_SIZE]) < 2:
            raise ValueError(f"too few encounters for the {name} table: it needs lone seeds and clusters of at "
                             f"least two sizes from {FIT_FROM_SIZE} seeds up found by robots "
                             f"{'with' if carrying else 'without'} a seed; run longer or more replications")
        found = {n: sum(1 for c, m, _, _ in encounters if c == carrying and m == n) for n in sizes}
        changed = {n: sum(1 for c, m, o, _ in encounters if c == carrying and m == n and o == outcome)
                   for n in sizes}
        fit_sizes = [n for n in sizes if n >= FIT_FROM_SIZE]
        fit = InverseLinear.fit(fit_sizes, [changed[n] / found[n] for n in fit_sizes], [found[n] for n in fit_sizes])
        given = [math.nan] * (max(sizes) + 1)
        given[0] = 0.0
        rows = {}
        for n in sizes:
            share = changed[n] / found[n]
            measured = found[n] >= min_count or n == 1
            if measured:
                given[n] = share
            low, high = wilson_interval(changed[n], found[n])
            rows[str(n)] = {"found": found[n], "changed": changed[n], "share": share, "ci95": [low, high],
                            "used": share if measured else float(fit(n)),
                            "source": "measured" if measured else "fit"}
        tables.append(Table(name=name, given=tuple(given), fit=fit))
        counts[name] = rows

    rates, intervals, exposures = [], [], {}
    for carrying in (False, True):
        events = sum(1 for c, n, _, _ in encounters if c == carrying and n >= 1)
        exposure = sum(s * float(geometry.total_area(k, f)) / surface for c, k, f, s in occupancy if c == carrying)
        robot_seconds = sum(s for c, _, _, s in occupancy if c == carrying)
        if exposure <= 0:
            raise ValueError(f"no robot-time {'with' if carrying else 'without'} a seed among clusters is recorded")
        rates.append(events / exposure)
        intervals.append(rate_interval(events, exposure))
        exposures["with_seed" if carrying else "without_seed"] = {
            "encounters": events, "robot_seconds": robot_seconds, "area_weighted_robot_seconds": exposure}

    by_clusters = []
    for k in sorted({k for _, k, _, _ in occupancy}):
        seconds = sum(s for _, kk, _, s in occupancy if kk == k)
        model = sum(s * rates[int(c)] * float(geometry.total_area(kk, f)) / surface
                    for c, kk, f, s in occupancy if kk == k)
        events = sum(1 for _, n, _, kk in encounters if n >= 1 and kk == k)
        by_clusters.append({"clusters_present": k, "robot_seconds": seconds, "encounters": events,
                            "observed_rate": events / seconds if seconds else None,
                            "model_rate": model / seconds if seconds else None})

    lone = sum(1 for c, n, o, _ in encounters if c and n == 0 and o == "built")
    carrying_seconds = exposures["with_seed"]["robot_seconds"]
    lone_rate = lone / carrying_seconds if carrying_seconds > 0 else 0.0
    details = {"exposure": exposures, "rate_by_clusters_present": by_clusters,
               "lone_drops": {"count": lone, "carrying_robot_seconds": carrying_seconds,
                              "ci95": list(rate_interval(lone, carrying_seconds))},
               "min_count": min_count, "geometry": geometry.to_dict(), "surface": surface}
    return Calibration(construction=tables[0], destruction=tables[1], counts=counts,
                       encounter_rate=(rates[0], rates[1]), encounter_rate_ci=(intervals[0], intervals[1]),
                       lone_drop_rate=lone_rate, details=details)


def handling_episodes(searching, times, encounters) -> tuple[list[float], np.ndarray]:
    """How long each encounter kept its robot from searching: the length in seconds of the run of records
    in which the robot was not searching that holds the encounter's time (0 for one that fell while it
    searched), and the mask of those robot-records.

    Args:
      searching: (T, N) booleans, robot i searching at ``times`` (T,), evenly spaced.
      encounters: rows (time_s, robot).
    """
    searching = np.asarray(searching, bool)
    step = float(times[1] - times[0]) if len(times) > 1 else 1.0
    handled = np.zeros(searching.shape, bool)
    lengths = []
    for time_s, robot in encounters:
        column = searching[:, int(robot)]
        j = max(0, int(np.searchsorted(times, time_s, side="right")) - 1)
        first = j + 1 if column[j] else j
        while first > 0 and not column[first - 1]:
            first -= 1
        end = j + 1
        while end < len(column) and not column[end]:
            end += 1
        lengths.append(step * max(0, end - first))
        handled[first:end, int(robot)] = True
    return lengths, handled


def encounters_by_size(found, cluster_seconds, geometry: Geometry) -> list[dict]:
    """The encounter rate per cluster of each size, measured, against the detection-area law's.

    Args:
      found: (2, S) encounters with a cluster of each size n < S, by robots without and with a seed.
      cluster_seconds: (2, S) for each size, the robot-seconds of robots without and with a seed times the
        clusters of that size there were meanwhile.
    Returns one row per size with cluster-seconds: its ``size``, per state (``without_seed``,
    ``with_seed``) the cluster-seconds, the encounters, the rate per cluster-second and that rate over the
    lone seed's, and ``law``: the detection area's over the lone seed's, a(n) / a(1).
    """
    found, cluster_seconds = np.asarray(found, float), np.asarray(cluster_seconds, float)
    areas = geometry.detection_area(np.arange(found.shape[1]))
    single = [found[c, 1] / cluster_seconds[c, 1] if cluster_seconds[c, 1] > 0 else 0.0 for c in (0, 1)]
    rows = []
    for n in range(1, found.shape[1]):
        if not cluster_seconds[:, n].any():
            continue
        row = {"size": n, "law": float(areas[n] / areas[1])}
        for c, state in enumerate(("without_seed", "with_seed")):
            rate = found[c, n] / cluster_seconds[c, n] if cluster_seconds[c, n] > 0 else None
            row[state] = {"cluster_seconds": float(cluster_seconds[c, n]), "encounters": int(found[c, n]),
                          "rate": rate, "relative": rate / single[c] if rate is not None and single[c] > 0 else None}
        rows.append(row)
    return rows


def spread_about(estimate: Calibration, drawn: Calibration, factor: float) -> Calibration:
    """``drawn`` taken ``factor`` times as far from ``estimate`` as it lies: every rate and factor on a log
    scale, every share on a logit scale, the fits' constants as they are (kept at 0 or more). A quantity that
    is 0 (or a share that is 1) in either, or the same in both, stays the drawn one, and so does a size only
    ``drawn`` has.

    With factor sqrt(2 n / (n - 1)), a calibration drawn from n replications with replacement stands for one
    of another n replications: its spread about ``estimate`` is then that of two independent sets'
    difference (``experiments.reproduction.verdicts``)."""
    def rate(e, d):
        if e <= 0 or d <= 0 or d == e:
            return d
        return float(math.exp(math.log(e) + factor * (math.log(d) - math.log(e))))

    def share(e, d):
        if not (0 < e < 1 and 0 < d < 1) or d == e:
            return d
        logit = lambda p: math.log(p / (1 - p))  # noqa: E731
        return float(1 / (1 + math.exp(-(logit(e) + factor * (logit(d) - logit(e))))))

    def pair(e, d, each):
        return tuple(each(a, b) for a, b in zip(e, d))

    def table(e: Table, d: Table) -> Table:
        given = tuple(share(e.given[n], p) if n < len(e.given) and math.isfinite(e.given[n]) and math.isfinite(p)
                      else p for n, p in enumerate(d.given))
        fit = InverseLinear(max(0.0, e.fit.a + factor * (d.fit.a - e.fit.a)),
                            max(0.0, e.fit.b + factor * (d.fit.b - e.fit.b)))
        return Table(name=d.name, given=given, fit=fit)

    interference = drawn.interference
    if interference is not None and estimate.interference is not None:
        e = estimate.interference
        interference = dataclasses.replace(
            interference, share=share(e.share, interference.share),
            rate_alone=pair(e.rate_alone, interference.rate_alone, rate),
            rate_near=pair(e.rate_near, interference.rate_near, rate),
            lone_alone=rate(e.lone_alone, interference.lone_alone),
            lone_near=rate(e.lone_near, interference.lone_near),
            construction_factor=pair(e.construction_factor, interference.construction_factor, rate),
            destruction_factor=pair(e.destruction_factor, interference.destruction_factor, rate))
    return dataclasses.replace(drawn, construction=table(estimate.construction, drawn.construction),
                               destruction=table(estimate.destruction, drawn.destruction),
                               encounter_rate=pair(estimate.encounter_rate, drawn.encounter_rate, rate),
                               lone_drop_rate=rate(estimate.lone_drop_rate, drawn.lone_drop_rate),
                               interference=interference)
