"""Interference: what another robot nearby does to a robot's finds, beyond the paper's PFSM.

The paper's PFSM treats robots as points that never meet; the paper explains every difference between its
robots and its PFSM by the time they lose to each other. Here that is measured in the 3D runs of one setting
and carried to any other as a function of the number of robots and the arena's surface:

- **near**: a robot is *near* another while their centres are within ``distance`` (by default the distance
  at which a robot's front sensors notice another robot's body, measured with the 3D model's IR sensors).
  Its share of the robot-seconds, pi, is the one quantity that changes with the setting. If the other
  robots were spread at random, the chance that none of the N - 1 lies within reach would be
  exp(-kappa (N - 1) / S) for an arena of surface S, so

      pi(N, S) = 1 - exp(-kappa (N - 1) / S),

  with kappa (m^2) from the calibration setting's measured pi. The report checks this law against every
  3D setting's measured pi.
- **what changes near another robot**: each of the calibrated PFSM's quantities is measured twice in the
  calibration runs, over the robot-seconds (or encounters) alone and near: the encounter rates (per
  robot-second per unit of relative detection area, without and with a seed), the lone-drop rate (per
  carrying robot-second), and how often an encounter ends in a change, as a factor on the construction
  and destruction tables (the changes observed over those the calibrated table predicts, for the
  encounters alone and the encounters near; one factor each, since near encounters are too few to be
  split by size).
- **the PFSM with interference** mixes them by pi(N, S) of the setting it predicts: a rate is
  (1 - pi) rate_alone + pi rate_near, and a table is the calibrated one times the two factors weighted by
  the share of encounters made near. This is the mean-field form of a PFSM with an "avoiding" state that
  robots enter and leave fast against the clusters' changes: the model stays the paper's, with its
  constants taken at the setting's interference.

At the calibration setting the mixture gives back (up to the one-second sampling of the poses) the
calibrated constants themselves, so the interference PFSM differs from the calibrated one only where the
density of robots differs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pfsm.geometry import Geometry
from pfsm.tables import InverseLinear, Table


@dataclass(frozen=True)
class Interference:
    """The interference measured in one setting: what ``Interference.adjust`` needs for any other.

    Rates are pairs (without a seed, with a seed); ``*_factor`` pairs are (alone, near).
    """

    distance: float  # m, centre to centre
    share: float  # pi measured in the calibration setting
    robots: int  # of the calibration setting
    surface: float  # m^2, of the calibration setting
    rate_alone: tuple[float, float]
    rate_near: tuple[float, float]
    lone_alone: float
    lone_near: float
    construction_factor: tuple[float, float]
    destruction_factor: tuple[float, float]
    counts: dict  # what the estimates rest on

    def __post_init__(self):
        values = [self.distance, self.share, self.surface, self.lone_alone, self.lone_near,
                  *self.rate_alone, *self.rate_near, *self.construction_factor, *self.destruction_factor]
        if not all(isinstance(v, (int, float)) and math.isfinite(v) and v >= 0 for v in values):
            raise ValueError("an interference estimate is negative or not a finite number")
        if not 0 <= self.share < 1:
            raise ValueError(f"the share of robot-time near another robot must be below 1, not {self.share!r}")
        if self.robots < 2:
            raise ValueError(f"interference is measured among 2 robots or more, not {self.robots!r}")

    @property
    def kappa(self) -> float:
        """m^2: the law's constant, from the calibration setting's share."""
        return -math.log(1 - self.share) * self.surface / (self.robots - 1)

    def share_at(self, robots: int, surface: float) -> float:
        """pi(N, S): the expected share of a robot's time near another one, by the module's law."""
        return 1.0 - math.exp(-self.kappa * max(0, robots - 1) / surface)

    def adjust(self, construction: Table, destruction: Table, robots: int, surface: float
               ) -> tuple[Table, Table, tuple[float, float], float]:
        """The calibrated tables and the rates at ``robots`` in ``surface``: (construction, destruction,
        encounter rates, lone-drop rate) for ``PFSM``."""
        pi = self.share_at(robots, surface)
        rates = tuple((1 - pi) * a + pi * n for a, n in zip(self.rate_alone, self.rate_near))
        lone = (1 - pi) * self.lone_alone + pi * self.lone_near
        tables = []
        for table, factors, k in ((construction, self.construction_factor, 1), (destruction, self.destruction_factor, 0)):
            near = pi * self.rate_near[k]
            weight = near / (near + (1 - pi) * self.rate_alone[k]) if near > 0 else 0.0
            tables.append(scaled(table, (1 - weight) * factors[0] + weight * factors[1]))
        return tables[0], tables[1], rates, lone

    def to_dict(self) -> dict:
        return {"distance_m": self.distance, "kappa_m2": self.kappa, "share_near": self.share,
                "robots": self.robots, "surface_m2": self.surface,
                "law": "share near = 1 - exp(-kappa (robots - 1) / surface)",
                "encounter_rate_alone": list(self.rate_alone), "encounter_rate_near": list(self.rate_near),
                "lone_drop_rate_alone": self.lone_alone, "lone_drop_rate_near": self.lone_near,
                "construction_factor": list(self.construction_factor),
                "destruction_factor": list(self.destruction_factor), "counts": self.counts}

    @classmethod
    def from_dict(cls, content: dict) -> "Interference":
        """What ``to_dict`` wrote. Raises KeyError, TypeError or ValueError for anything else."""
        pair = lambda key: tuple(float(v) for v in content[key])  # noqa: E731
        return cls(distance=float(content["distance_m"]), share=float(content["share_near"]), robots=int(content["robots"]),
                   surface=float(content["surface_m2"]), rate_alone=pair("encounter_rate_alone"),
                   rate_near=pair("encounter_rate_near"), lone_alone=float(content["lone_drop_rate_alone"]),
                   lone_near=float(content["lone_drop_rate_near"]), construction_factor=pair("construction_factor"),
                   destruction_factor=pair("destruction_factor"), counts=dict(content["counts"]))


def scaled(table: Table, factor: float) -> Table:
    """``table`` with every P(n) multiplied by ``factor`` (clipped to 1 where it is used)."""
    fit = InverseLinear(table.fit.a / factor, table.fit.b / factor) if factor > 0 else InverseLinear(math.inf, 0.0)
    return Table(name=table.name, given=tuple(g * factor for g in table.given), fit=fit)


def near_another(positions: np.ndarray, distance: float) -> np.ndarray:
    """(T, N) booleans: robot i's centre within ``distance`` of another robot's at each time, from
    ``positions`` (T, N, 2) in m."""
    t, n, _ = positions.shape
    if n < 2:
        return np.zeros((t, n), bool)
    gaps = positions[:, :, None, :] - positions[:, None, :, :]
    close = np.einsum("tijk,tijk->tij", gaps, gaps) < distance * distance
    close[:, np.arange(n), np.arange(n)] = False
    return close.any(axis=2)


@dataclass(frozen=True)
class Replication:
    """What one 3D replication recorded that interference is measured from, every ``times`` (s, evenly
    spaced): ``positions`` (T, N, 2) m, ``carrying`` (T, N), and the arena's ``clusters`` and
    ``seeds_on_floor`` (T,); ``encounters``: rows (time_s, robot, carrying, cluster_size, outcome)."""

    times: np.ndarray
    positions: np.ndarray
    carrying: np.ndarray
    clusters: np.ndarray
    seeds_on_floor: np.ndarray
    encounters: list


def measure(replications: list[Replication], construction: Table, destruction: Table, geometry: Geometry,
            surface: float, distance: float) -> Interference:
    """Estimate the interference from a setting's replications; ``construction`` and ``destruction`` are the
    tables calibrated on the same runs (``pfsm.calibration``).

    Raises:
      ValueError: for runs of a single robot, or in which no robot was ever near another.
    """
    if not replications:
        raise ValueError("there are no replications to measure interference in")
    robots = replications[0].positions.shape[1]
    if robots < 2:
        raise ValueError("a single robot has no other to interfere with")
    seconds = np.zeros((2, 2))  # [near][carrying] robot-seconds
    exposure = np.zeros((2, 2))  # the same, times the relative detection area
    events = np.zeros((2, 2))
    lone = np.zeros(2)
    changed = np.zeros((2, 2))  # [near][table: 0 destruction, 1 construction]
    predicted = np.zeros((2, 2))
    largest = max((int(row[3]) for rep in replications for row in rep.encounters), default=1)
    tables = (destruction.values(largest), construction.values(largest))  # indexed by carrying
    for rep in replications:
        step = float(rep.times[1] - rep.times[0]) if len(rep.times) > 1 else 1.0
        near = near_another(rep.positions, distance)
        area = geometry.total_area(rep.clusters, rep.seeds_on_floor)[:, None] / surface
        for n in (0, 1):
            for c in (0, 1):
                mask = (near == bool(n)) & (rep.carrying == bool(c))
                seconds[n, c] += step * np.count_nonzero(mask)
                exposure[n, c] += step * float(np.sum(np.where(mask, area, 0.0)))
        for time_s, robot, carrying, size, outcome in rep.encounters:
            i = max(0, int(np.searchsorted(rep.times, time_s, side="right")) - 1)  # the last pose at or before
            n, c = int(near[i, int(robot)]), int(bool(carrying))
            if size == 0:
                lone[n] += outcome == "built"
                continue
            events[n, c] += 1
            changed[n, c] += outcome == ("built" if c else "took")
            predicted[n, c] += tables[c][int(size)]
    share = float(seconds[1].sum() / seconds.sum())
    if share <= 0:
        raise ValueError(f"no robot came within {distance * 1000:.0f} mm of another; interference cannot be measured")
    factor = np.where(predicted > 0, changed / np.maximum(predicted, 1e-300), 1.0)
    rate = np.where(exposure > 0, events / np.maximum(exposure, 1e-300), 0.0)
    counts = {where: {"robot_seconds": [float(seconds[n, 0]), float(seconds[n, 1])],
                      "encounters": [int(events[n, 0]), int(events[n, 1])],
                      "changes": [int(changed[n, 0]), int(changed[n, 1])],
                      "changes_by_table": [float(predicted[n, 0]), float(predicted[n, 1])],
                      "lone_drops": int(lone[n])}
              for n, where in enumerate(("alone", "near"))}
    return Interference(distance=distance, share=share,
                        robots=robots, surface=surface, rate_alone=(float(rate[0, 0]), float(rate[0, 1])),
                        rate_near=(float(rate[1, 0]), float(rate[1, 1])),
                        lone_alone=float(lone[0] / seconds[0, 1]) if seconds[0, 1] else 0.0,
                        lone_near=float(lone[1] / seconds[1, 1]) if seconds[1, 1] else 0.0,
                        construction_factor=(float(factor[0, 1]), float(factor[1, 1])),
                        destruction_factor=(float(factor[0, 0]), float(factor[1, 0])), counts=counts)


def share_near(replications: list[Replication], distance: float) -> float:
    """The measured share of robot-time near another robot."""
    near = [near_another(rep.positions, distance) for rep in replications]
    return float(sum(np.count_nonzero(n) for n in near) / max(1, sum(n.size for n in near)))
