"""The discrimination reliability test the paper cites ([13]: correct rate 0.89).

A robot meets a random object (a single seed, an array of 2 to 4 seeds, a wall or another robot) at a
random distance and bearing within sensing range, runs the clustering controller from *searching*, and
its first discrimination decides: a single seed should be called a seed, everything else an obstacle.
Writes ``discrimination_trials.csv``, ``discrimination_confusion.csv`` and ``discrimination.png``.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from controllers.clustering import ClusteringController, ClusteringParameters
from experiments import plotting
from mjsim.simulation import Simulation
from mjsim.world import WorldConfig, build_world

OBJECTS = ("seed", "seed array", "wall", "robot")
TRUTH = {"seed": "seed", "seed array": "obstacle", "wall": "obstacle", "robot": "obstacle"}
DECISIONS = ("seed", "obstacle", "nothing", "timeout")
ARENA = 1.2
TRIAL_TIME = 8.0  # s of simulated time before a trial without a decision counts as "nothing"
MAX_BEARING_DEG = 35.0  # the object lies within the six front sensors' field


@dataclass(frozen=True)
class Trial:
    obj: str
    distance_mm: float
    bearing_deg: float
    decision: str
    seeds: int = 0  # seeds in the object met: 1 for a seed, 2 to 4 for an array, 0 otherwise

    @property
    def correct(self) -> bool:
        return self.decision == TRUTH[self.obj]


class DiscriminationBench:
    """One world reused for every trial: two robots and four seeds, parked when not in use."""

    def __init__(self, rng: np.random.Generator, params: ClusteringParameters = ClusteringParameters()):
        self.rng = rng
        self.params = params
        self.world = build_world(WorldConfig(arena=ARENA, robots=2, seeds=4, seed=int(rng.integers(2**31))), rng)
        self.sim = Simulation(self.world, rng)
        self.gap = 2 * self.world.seed_radius + 0.001

    def _park(self):
        w = self.world
        for i in range(4):
            w.place_seed(i, -w.half_side + 0.05 + 0.05 * i, -w.half_side + 0.05)
        w.place_robot(1, -w.half_side + 0.08, w.half_side - 0.08, 0.0)

    def trial(self, obj: str) -> Trial:
        w, rng = self.world, self.rng
        self.sim.reset()
        self._park()
        bearing = math.radians(rng.uniform(-MAX_BEARING_DEG, MAX_BEARING_DEG))
        r = w.robot_radius
        n = 0
        if obj == "wall":
            distance = rng.uniform(5, 40)
            # the robot faces the east wall at ``bearing`` off square
            w.place_robot(0, w.half_side - r - distance / 1000, 0.0, -bearing)
        else:
            distance = rng.uniform(5, 25) if obj != "robot" else rng.uniform(10, 50)
            w.place_robot(0, 0.0, 0.0, 0.0)
            direction = np.array([math.cos(bearing), math.sin(bearing)])
            if obj == "robot":
                band = float(w.model.geom(w.robot_prefixes[1] + "reflecting_band").size[0])
                centre = direction * (r + distance / 1000 + band)
                w.place_robot(1, *centre, rng.uniform(-math.pi, math.pi))
            else:
                n = 1 if obj == "seed" else int(rng.integers(2, 5))
                centre = direction * (r + distance / 1000 + w.seed_radius)
                across = np.array([-direction[1], direction[0]])
                tilt = math.radians(rng.uniform(-30, 30))
                across = across * math.cos(tilt) + direction * math.sin(tilt)
                offsets = (np.arange(n) - rng.integers(0, n)) * self.gap  # the robot meets any of them
                for i, o in enumerate(offsets):
                    w.place_seed(i, *(centre + o * across))
        controller = ClusteringController(rng, self.params)
        self.sim.controllers = [controller, _Idle()]
        self.sim.sense()
        decision = "nothing"
        for _ in range(int(TRIAL_TIME / 0.02)):
            self.sim.tick()
            if controller.decisions:
                decision = controller.decisions[0]
                break
        return Trial(obj, float(distance), math.degrees(bearing), decision, n)


class _Idle:
    def step(self, robot, time):
        robot.set_speed(0, 0)


def run_trials(n: int, rng: np.random.Generator, params: ClusteringParameters = ClusteringParameters(),
               progress: bool = True) -> list[Trial]:
    bench = DiscriminationBench(rng, params)
    kinds = [OBJECTS[i % len(OBJECTS)] for i in range(n)]
    rng.shuffle(kinds)
    return [bench.trial(k) for k in tqdm(kinds, desc="discrimination", unit="trial", disable=not progress)]


def confusion(trials: list[Trial]) -> dict[str, dict[str, int]]:
    table = {obj: {d: 0 for d in DECISIONS} for obj in OBJECTS}
    for t in trials:
        table[t.obj][t.decision] += 1
    return table


def arrays_called_seed(trials: list[Trial]) -> dict[int, tuple[int, int]]:
    """For each size of seed array met: (trials called a seed, trials)."""
    arrays = [t for t in trials if t.obj == "seed array"]
    return {n: (sum(t.decision == "seed" for t in arrays if t.seeds == n), sum(t.seeds == n for t in arrays))
            for n in sorted({t.seeds for t in arrays})}


def correct_rate(trials: list[Trial]) -> float:
    return sum(t.correct for t in trials) / len(trials) if trials else float("nan")


def write(out: Path, trials: list[Trial]) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "discrimination_trials.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["object", "seeds", "distance_mm", "bearing_deg", "decision", "correct"])
        for t in trials:
            writer.writerow([t.obj, t.seeds, f"{t.distance_mm:.1f}", f"{t.bearing_deg:.1f}", t.decision,
                             int(t.correct)])
    table = confusion(trials)
    rate = correct_rate(trials)
    with open(out / "discrimination_confusion.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["object", *DECISIONS, "trials", "correct_rate"])
        for obj in OBJECTS:
            row = table[obj]
            total = sum(row.values())
            right = row[TRUTH[obj]]
            writer.writerow([obj, *(row[d] for d in DECISIONS), total, f"{right / total:.3f}" if total else ""])
        writer.writerow(["all", *(sum(table[o][d] for o in OBJECTS) for d in DECISIONS), len(trials), f"{rate:.3f}"])
    _plot(out / "discrimination.png", table, rate, len(trials))
    return {"trials": len(trials), "correct_rate": rate, "confusion": table,
            "arrays_called_seed": arrays_called_seed(trials)}


def _plot(path: Path, table, rate: float, n: int) -> None:
    plt = plotting.pyplot()
    matrix = np.array([[table[o][d] for d in DECISIONS] for o in OBJECTS], dtype=float)
    share = matrix / np.maximum(matrix.sum(axis=1, keepdims=True), 1)
    fig, ax = plt.subplots(figsize=(7, 4.2))
    ax.imshow(share, cmap="Blues", vmin=0, vmax=1)
    for i in range(len(OBJECTS)):
        for j in range(len(DECISIONS)):
            ax.text(j, i, f"{int(matrix[i, j])}", ha="center", va="center",
                    color="white" if share[i, j] > 0.6 else "black")
    ax.set_xticks(range(len(DECISIONS)), DECISIONS)
    ax.set_yticks(range(len(OBJECTS)), [f"{o} ({TRUTH[o]})" for o in OBJECTS])
    ax.set_xlabel("decision")
    ax.set_ylabel("object met (right answer)")
    ax.set_title(f"Discrimination: correct rate {rate:.2f} over {n} trials (paper: 0.89)")
    fig.tight_layout()
    plotting.save(fig, path, dpi=120)
    plt.close(fig)
