"""A test bench for the IR sensors: one robot in a large empty arena and one target placed around it.

Distances are from the robot's body surface to the target's nearest surface, headings are the robot's
heading relative to the direction of the target (0 = the robot faces it), as in the measured table.
"""

from __future__ import annotations

import math

import numpy as np

from mjsim.ir import IRModel
from mjsim.simulation import Simulation
from mjsim.world import WorldConfig, build_world

TARGETS = ("wall", "seed", "robot")
BENCH_ARENA = 1.0  # m: other walls stay out of range of the robot measuring
PARKED = (-0.35, -0.35)  # where targets not in use wait, out of range


class IRBench:
    """Place a wall, a seed or another robot in front of robot 0 and read its sensors.

    Args:
      target: "wall", "seed" or "robot".
      rng: generator for the sensor gains and noise.
      nominal: every gain 1 and no noise.
      ir: the IR sensors' model (the real Khepera's fit by default).
    """

    def __init__(self, target: str, rng: np.random.Generator, nominal: bool = False, ir: IRModel = IRModel()):
        if target not in TARGETS:
            raise ValueError(f"unknown target {target!r}; choose one of {', '.join(TARGETS)}")
        self.target = target
        config = WorldConfig(arena=BENCH_ARENA, robots=2 if target == "robot" else 1,
                             seeds=1 if target == "seed" else 0, seed=int(rng.integers(2**31)))
        self.world = build_world(config, rng)
        self.sim = Simulation(self.world, rng, ir=ir, nominal_ir=nominal)
        model = self.world.model
        self.body_radius = self.world.robot_radius
        self.band_radius = float(model.geom(self.world.robot_prefixes[0] + "reflecting_band").size[0])

    def place(self, distance_mm: float, heading_deg: float) -> None:
        """Put the target ``distance_mm`` from the body surface, the robot at ``heading_deg`` to it."""
        d = distance_mm / 1000.0
        heading = math.radians(heading_deg)
        world = self.world
        if self.target == "wall":
            world.place_robot(0, world.half_side - self.body_radius - d, 0.0, heading)
            return
        world.place_robot(0, 0.0, 0.0, heading)
        if self.target == "seed":
            world.place_seed(0, self.body_radius + d + world.seed_radius, 0.0)
        else:
            world.place_robot(1, self.body_radius + d + self.band_radius, 0.0, math.pi)

    def rays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """What robot 0's rays meet with the world as placed: per sensor and ray (8, rays), the distance
        (m; inf for none), the cosine of incidence and the reflectance of the surface met (0 for none)."""
        ir = self.sim.ir
        self.sim.sensed.take()
        ir.cast(self.sim.sensed)
        rows = slice(0, ir.hit_geom.shape[0] // self.world.n_robots)
        geom = ir.hit_geom[rows]
        hit = geom >= 0
        reflectance = np.array([ir.params.reflectance[s] for s in self.world.geom_surface])
        return (np.where(hit, ir.hit_distance[rows], np.inf), np.where(hit, ir.hit_cosine[rows], 0.0),
                np.where(hit, reflectance[np.maximum(geom, 0)], 0.0))

    def read(self, samples: int = 1) -> np.ndarray:
        """``samples`` readings (samples, 8) of robot 0 with the world as placed."""
        readings = []
        for _ in range(samples):
            self.sim.sense()
            readings.append(self.sim.robots[0].proximity())
        return np.array(readings)


def seed_notice_distance(threshold: int, headings_deg=np.arange(-60.0, 61.0, 5.0), step_mm: float = 0.5,
                         longest_mm: float = 80.0) -> float:
    """How far from its body (m) a robot with nominal sensors notices a lone seed: the largest distance at
    which one of its 6 front sensors reads above ``threshold`` at some heading to the seed.

    Deterministic: every gain 1 and no noise.
    """
    return notice_distance("seed", threshold, headings_deg, step_mm, longest_mm)


def robot_notice_reach(threshold: int, headings_deg=np.arange(-60.0, 61.0, 5.0), step_mm: float = 0.5,
                       longest_mm: float = 150.0) -> float:
    """How far apart (m, centre to centre) two robots are when the first, with nominal sensors, notices the
    other: as ``seed_notice_distance``, with another robot (its reflecting band) for the seed."""
    bench = IRBench("robot", np.random.default_rng(0), nominal=True)
    surface = notice_distance("robot", threshold, headings_deg, step_mm, longest_mm, bench)
    return bench.body_radius + surface + bench.band_radius


def notice_distance(target: str, threshold: int, headings_deg, step_mm: float, longest_mm: float,
                    bench: IRBench | None = None) -> float:
    """The largest distance from robot 0's body to ``target``'s nearest surface (m) at which one of its 6
    front sensors reads above ``threshold`` at some heading, searched outwards in steps of ``step_mm``."""
    bench = IRBench(target, np.random.default_rng(0), nominal=True) if bench is None else bench
    farthest = 0.0
    for distance in np.arange(step_mm, longest_mm + step_mm / 2, step_mm):
        seen = False
        for heading in headings_deg:
            bench.place(float(distance), float(heading))
            if bench.read(1)[0][:6].max() > threshold:
                seen = True
                break
        if seen:
            farthest = float(distance)
        elif farthest:
            break
    return farthest / 1000.0
