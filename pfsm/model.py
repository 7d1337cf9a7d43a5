"""The paper's probabilistic finite state machine (section 2.2, figures 7 and 8), many replications at once.

The state is how many clusters there are of each size, and which robots carry a seed. At every iteration
each robot in turn, independently of the others, goes through the paper's two random processes:

1. it lands at a random place of the arena, inside the detection area of some cluster with probability
   P_find = min(1, g * (total detection area) / (arena surface)); g = 1 is the paper's rule;
2. if it did, the cluster it found is drawn in proportion to its detection area, and it grows by the
   seed the robot carries with the construction probability B(n) of its size n, or loses one to a robot
   without a seed with the destruction probability D(n) (``pfsm.tables``).

Robots are points: they do not interfere, a cluster changes by one seed at a time, a robot acts at most once
an iteration, so moving a seed from one cluster to another takes at least two iterations. A cluster of
size n cannot be built while no cluster of size n - 1 exists: only such a cluster can grow into it. With
``single_seed`` > 0 (the last remark of section 3), a robot that carries a seed and finds no cluster drops
it there with that probability, making a new cluster of one: Table 1's size 0, the empty floor.

Time. An iteration lasts half the time a robot at ``speed`` (80 mm/s, the paper) needs to cross the mean
distance between clusters spread homogeneously, sqrt(surface / clusters): "the minimal time to move from
one cluster to another, which is set equal to two simulation iterations". ``time_step="initial"`` (the
default) counts the clusters at the start, the seeds: the iteration is a fixed time, and the rarer finds
as clusters merge come from the first random process alone, as their detection areas shrink.
``"following"`` recounts the clusters at every change, so iterations lengthen as clusters merge; that
charges the same effect a second time, which is why it is not the default (the report shows both).

``encounter_rate`` replaces the paper's rule g = 1 by a rate measured in the 3D simulation
(``pfsm.calibration``): encounters per robot-second per unit of relative detection area, one for robots
without and one for robots with a seed; then g = rate * iteration time. In that form the single-seed
process is a rate too, ``lone_drop_rate`` per carrying robot-second that finds no cluster: the chance of
a lone drop in an iteration is min(1, rate * iteration time).

The simulation is exact and event-driven (numba): between two changes of the state every robot's chance
to change it in an iteration is fixed, so the iterations in which nothing happens are skipped with one
geometric draw. Each replication draws from its own xoshiro256** stream seeded by
``numpy.random.SeedSequence(seed).spawn(replications)``: the same seed gives the same records, bit for bit,
whatever the number of threads.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from pfsm.geometry import Geometry
from pfsm.tables import Table

TIME_STEPS = ("initial", "following")
#: The records' columns, in the order of ``khepera run``'s time series after ``replication`` and ``time_s``.
RECORDED = ("mean_cluster_size", "n_clusters", "largest_cluster", "carried", "pickups", "drops")


@dataclass(frozen=True)
class PFSM:
    """One configuration of the macroscopic model.

    Args:
      robots, seeds: how many; arena: inner side of the square arena, m.
      construction, destruction: the tables (``pfsm.tables``).
      geometry: sizes for the detection areas (``pfsm.geometry``).
      single_seed: probability that a carrying robot that finds no cluster drops its seed alone (the
        paper's rule only).
      encounter_rate: None for the paper's rule, or (without a seed, with a seed) encounters per
        robot-second per unit of relative detection area.
      lone_drop_rate: with ``encounter_rate``, lone drops per second of a carrying robot finding nothing.
      speed: the robots' mean speed, m/s, for the iteration's duration.
      time_step: "initial" or "following" (see the module's docstring).
    """

    robots: int
    seeds: int
    arena: float
    construction: Table
    destruction: Table
    geometry: Geometry
    single_seed: float = 0.0
    encounter_rate: tuple[float, float] | None = None
    lone_drop_rate: float = 0.0
    speed: float = 0.08
    time_step: str = "initial"

    def __post_init__(self):
        for name, low in (("robots", 1), ("seeds", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
                raise ValueError(f"{name} must be a whole number of at least {low}, not {value!r}")
        for name in ("arena", "speed"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, not {value!r}")
        if not 0.0 <= self.single_seed <= 1.0:
            raise ValueError(f"single_seed must be a probability, not {self.single_seed!r}")
        if self.time_step not in TIME_STEPS:
            raise ValueError(f"time_step must be one of {', '.join(TIME_STEPS)}, not {self.time_step!r}")
        if self.encounter_rate is not None and (len(self.encounter_rate) != 2
                                                or not all(r >= 0 for r in self.encounter_rate)):
            raise ValueError(f"encounter_rate must be two rates of 0 or more, not {self.encounter_rate!r}")
        if not (math.isfinite(self.lone_drop_rate) and self.lone_drop_rate >= 0):
            raise ValueError(f"lone_drop_rate must be a rate of 0 or more, not {self.lone_drop_rate!r}")
        if self.encounter_rate is None and self.lone_drop_rate:
            raise ValueError("lone_drop_rate goes with encounter_rate; the paper's rule takes single_seed")
        if self.encounter_rate is not None and self.single_seed:
            raise ValueError("single_seed is the paper's rule; with encounter_rate give lone_drop_rate")

    @property
    def surface(self) -> float:
        return self.arena ** 2

    def iteration_time(self, clusters: int | None = None) -> float:
        """Seconds an iteration stands for with ``clusters`` clusters (default: the seeds, at the start)."""
        return iteration_path(self.surface, self.seeds if clusters is None else clusters) / self.speed

    def relative_areas(self) -> np.ndarray:
        """a(n) / surface for n = 0 .. seeds + 1."""
        return self.geometry.detection_area(np.arange(self.seeds + 2)) / self.surface

    def simulate(self, duration: float, replications: int = 1, seed: int = 0, record_every: float = 1.0,
                 threads: int | None = None) -> "Records":
        """Run ``replications`` independent replications for ``duration`` simulated seconds.

        Args:
          record_every: seconds between recorded states (from 0; the end is always recorded).
          threads: numba threads to spread the replications over (default: numba's, one per core).
        """
        if not (math.isfinite(duration) and duration > 0):
            raise ValueError(f"duration must be a positive number of seconds, not {duration!r}")
        if not (math.isfinite(record_every) and record_every > 0):
            raise ValueError(f"record_every must be a positive number of seconds, not {record_every!r}")
        if isinstance(replications, bool) or not isinstance(replications, (int, np.integer)) or replications < 1:
            raise ValueError(f"replications must be a whole number of at least 1, not {replications!r}")
        times = record_times(duration, record_every)
        n = self.seeds
        construction, destruction = self.construction.values(n + 1), self.destruction.values(n + 1)
        states = np.array([s.generate_state(4, np.uint64) for s in
                           np.random.SeedSequence(seed).spawn(replications)], dtype=np.uint64)
        states[np.all(states == 0, axis=1), 0] = 1  # xoshiro's one forbidden state
        out = np.zeros((6, replications, len(times)))
        rate = (0.0, 0.0) if self.encounter_rate is None else self.encounter_rate
        tau_coef = math.sqrt(self.surface) / self.speed / 2
        previous = numba.get_num_threads()
        if threads is not None:
            numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
        try:
            _simulate(self.robots, n, self.relative_areas(), construction, destruction, float(self.single_seed),
                      float(rate[0]), float(rate[1]), float(self.lone_drop_rate), self.encounter_rate is None, tau_coef,
                      self.time_step == "following", times, states, out)
        finally:
            numba.set_num_threads(previous)
        return Records(times=times, **{name: out[i] for i, name in enumerate(RECORDED)})


@dataclass(frozen=True)
class Records:
    """What a simulation recorded: ``times`` (n,) and, for each of ``RECORDED``, an array (replications, n)."""

    times: np.ndarray
    mean_cluster_size: np.ndarray
    n_clusters: np.ndarray
    largest_cluster: np.ndarray
    carried: np.ndarray
    pickups: np.ndarray
    drops: np.ndarray

    @property
    def replications(self) -> int:
        return self.mean_cluster_size.shape[0]


def iteration_path(surface: float, clusters: int) -> float:
    """The path an iteration stands for, m: half the mean distance between ``clusters`` (at least one) spread
    homogeneously over ``surface`` (m^2), "set equal to two simulation iterations"."""
    return math.sqrt(surface / max(1, clusters)) / 2


def record_times(duration: float, every: float) -> np.ndarray:
    """0, every, 2 every, ... up to ``duration``, and ``duration`` itself."""
    count = int(math.floor(duration / every + 1e-9))
    times = np.arange(count + 1) * every
    if duration - times[-1] > 1e-9 * max(1.0, duration):
        times = np.append(times, duration)
    return np.round(times, 9)


# The kernel ------------------------------------------------------------------------------------------

@numba.njit(inline="always")
def _rotl(x, k):
    return (x << np.uint64(k)) | (x >> np.uint64(64 - k))


@numba.njit(inline="always")
def _uniform(s):
    """xoshiro256**: a double in [0, 1) from the replication's state ``s`` (4 uint64), advanced in place."""
    result = _rotl(s[1] * np.uint64(5), 7) * np.uint64(9)
    t = s[1] << np.uint64(17)
    s[2] ^= s[0]
    s[3] ^= s[1]
    s[1] ^= s[2]
    s[0] ^= s[3]
    s[2] ^= t
    s[3] = _rotl(s[3], 45)
    return float(result >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@numba.njit(cache=True, parallel=True)
def _simulate(robots, seeds, area, construction, destruction, single_seed, rate_free, rate_carrying, lone_rate,
              paper_rule, tau_coef, following, times, states, out):
    for r in numba.prange(states.shape[0]):
        _replication(robots, seeds, area, construction, destruction, single_seed, rate_free, rate_carrying,
                     lone_rate, paper_rule, tau_coef, following, times, states[r], out[:, r, :])


@numba.njit(cache=True)
def _replication(robots, seeds, area, construction, destruction, single_seed, rate_free, rate_carrying,
                 lone_rate, paper_rule, tau_coef, following, times, rng, out):
    count = np.zeros(seeds + 2, np.int64)  # clusters of each size
    count[1] = seeds
    carrying = np.zeros(robots, np.bool_)
    suffix = np.ones(robots + 1)  # chance that robots k .. end all do nothing, in an iteration with an event
    n_carrying, n_clusters, largest = 0, seeds, 1 if seeds > 0 else 0
    pickups, drops = 0, 0
    n_times, duration = times.shape[0], times[-1]
    written = 0
    start = 0.0  # when the current iteration started
    next_robot = 0  # the next robot to act in it
    while True:
        # the chances of a change, fixed until the next change
        s_area = s_build = s_take = 0.0
        for n in range(1, largest + 1):
            if count[n]:
                a = count[n] * area[n]
                s_area += a
                s_build += a * construction[n]
                s_take += a * destruction[n]
        tau = tau_coef / np.sqrt(max(1, n_clusters if following else seeds))
        g_free = 1.0 if paper_rule else rate_free * tau
        g_carrying = 1.0 if paper_rule else rate_carrying * tau
        single = single_seed if paper_rule else min(1.0, lone_rate * tau)
        find_free, find_carrying = min(1.0, g_free * s_area), min(1.0, g_carrying * s_area)
        p_free = find_free * s_take / s_area if s_area > 0 else 0.0
        p_build = find_carrying * s_build / s_area if s_area > 0 else 0.0
        p_carrying = p_build + (1.0 - find_carrying) * single
        # who changes the state next, and at the end of which iteration
        actor = -1
        for k in range(next_robot, robots):  # the rest of the current iteration
            p = p_carrying if carrying[k] else p_free
            if p > 0 and _uniform(rng) < p:
                actor = k
                break
        if actor < 0:
            log_q = 0.0  # log of the chance that a whole iteration passes with no change
            for k in range(robots):
                p = p_carrying if carrying[k] else p_free
                log_q += np.log1p(-p) if p < 1 else -np.inf
            if log_q == 0.0:
                break  # nothing can change any more
            skipped = 0.0 if log_q == -np.inf else np.floor(np.log(1.0 - _uniform(rng)) / log_q)
            start += (1.0 + skipped) * tau
            if start + tau > duration:
                break
            for k in range(robots - 1, -1, -1):
                p = p_carrying if carrying[k] else p_free
                suffix[k] = suffix[k + 1] * (1.0 - p)
            for k in range(robots):  # the first robot to act, given that one does
                p = p_carrying if carrying[k] else p_free
                if p > 0 and _uniform(rng) * (1.0 - suffix[k]) < p:
                    actor = k
                    break
            if actor < 0:  # rounding in the suffix products: the last robot able to act
                for k in range(robots - 1, -1, -1):
                    if (p_carrying if carrying[k] else p_free) > 0:
                        actor = k
                        break
        end = start + tau
        if end > duration:
            break
        while written < n_times and times[written] < end:
            _write(out, written, seeds, n_carrying, n_clusters, largest, pickups, drops)
            written += 1
        # the change itself
        if carrying[actor]:
            if _uniform(rng) * p_carrying < p_build:  # build on a cluster drawn by area x B(n)
                n = _draw(count, area, construction, largest, s_build * _uniform(rng))
                count[n] -= 1
                count[n + 1] += 1
                largest = max(largest, n + 1)
            else:  # drop it alone: a new cluster of one
                count[1] += 1
                n_clusters += 1
                largest = max(largest, 1)
            carrying[actor] = False
            n_carrying -= 1
            drops += 1
        else:  # take a seed from a cluster drawn by area x D(n)
            n = _draw(count, area, destruction, largest, s_take * _uniform(rng))
            count[n] -= 1
            if n > 1:
                count[n - 1] += 1
            else:
                n_clusters -= 1
            while largest > 0 and count[largest] == 0:
                largest -= 1
            carrying[actor] = True
            n_carrying += 1
            pickups += 1
        next_robot = actor + 1
        if next_robot == robots:
            next_robot = 0
            start = end
    while written < n_times:
        _write(out, written, seeds, n_carrying, n_clusters, largest, pickups, drops)
        written += 1


@numba.njit(inline="always")
def _draw(count, area, table, largest, target):
    """The size n whose share count[n] area[n] table[n] of the summed weights holds ``target``."""
    last = 0
    for n in range(1, largest + 1):
        w = count[n] * area[n] * table[n]
        if w > 0:
            last = n
            if target < w:
                return n
            target -= w
    return last


@numba.njit(inline="always")
def _write(out, i, seeds, n_carrying, n_clusters, largest, pickups, drops):
    floor = seeds - n_carrying
    out[0, i] = floor / n_clusters if n_clusters > 0 else np.nan
    out[1, i] = n_clusters
    out[2, i] = largest
    out[3, i] = n_carrying
    out[4, i] = pickups
    out[5, i] = drops
