"""How far a held seed moves in the fingers while the robot stands, drives and turns: the creep defect's gauge.

One robot grips a seed as the controller does (stopped 5 mm past the optical barrier, fingers closed, arm
up), then for ``--seconds`` stands still, drives to and fro at 10 units, or turns on the spot at 4 and at 8
units, each from a fresh grip. It prints how far the seed moved relative to the fingers, with the forward (x)
and vertical (z) parts of that in the fingers' frame. ``--damping`` sets the finger pads' contact damping
(/s) instead of the model's, for comparison (see the finger pads in ``models/README.md``).

    python -m experiments.studies.grip_creep [--seconds 15] [--damping D ...]
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from mjsim import WorldConfig, build_world, units
from mjsim.simulation import Simulation

MOTIONS = ("still", "to and fro", "turning at 4", "turning at 8")


def grip_a_seed(rng: np.random.Generator, x: float, y: float, heading: float, lift_time: float = 1.0,
                centre_mm: float = 0.0, pad_damping: float | None = None) -> tuple:
    """A robot at (x, y) drives its open fingers onto a seed 75 mm ahead, closes them and lifts the arm.

    The robot stops where the seed cuts the optical barrier, or ``centre_mm`` on from there (the controller
    goes on 5 mm, which puts the seed between the middles of the pads). ``pad_damping`` (/s) replaces the
    damping of the pads' contacts. Returns the world and its simulation.

    Raises:
      RuntimeError: if the seed never cuts the barrier or the fingers do not close.
    """
    world = build_world(WorldConfig(arena=1.2, robots=1, seeds=1), rng)
    if pad_damping is not None:
        _set_pad_damping(world.model, pad_damping)
    world.place_robot(0, x, y, heading)
    world.place_seed(0, x + 0.075 * math.cos(heading), y + 0.075 * math.sin(heading))
    sim = Simulation(world, rng)
    robot = sim.robots[0]
    robot.set_arm_position(255)
    robot.set_fingers(False)
    sim.run(1.0)
    robot.set_speed(2, 2)
    for _ in range(200):
        sim.tick()
        if robot.object_in_gripper():
            break
    if not robot.object_in_gripper():
        raise RuntimeError("the seed never cut the gripper's optical barrier")
    cut = robot.encoders()
    while sum(abs(a - b) for a, b in zip(robot.encoders(), cut)) / 2 / units.PULSES_PER_MM < centre_mm:
        sim.tick()
    robot.set_speed(0, 0)
    robot.set_fingers(True)
    sim.run(0.5)
    if not robot.fingers_closed():
        raise RuntimeError("the fingers did not close on the seed")
    robot.set_arm_position(180)
    sim.run(lift_time)
    return world, sim


def seed_in_grip(world) -> np.ndarray:
    """The seed's centre relative to the middle of the fingers, in the left finger's frame (m)."""
    model, data = world.model, world.data
    fingers = [model.body("robot0/left_finger").id, model.body("robot0/right_finger").id]
    middle = data.xpos[fingers].mean(axis=0)
    return data.xmat[fingers[0]].reshape(3, 3).T @ (data.geom_xpos[world.seed_geom_ids[0]] - middle)


def creep(motion: str, seconds: float = 15.0, pad_damping: float | None = None) -> np.ndarray:
    """How far (m, finger frame) a freshly gripped seed moves in ``seconds`` of one of ``MOTIONS``."""
    if motion not in MOTIONS:
        raise ValueError(f"unknown motion {motion!r}; one of {', '.join(MOTIONS)}")
    world, sim = grip_a_seed(np.random.default_rng(12345), 0.0, 0.0, 0.0, lift_time=1.5, centre_mm=5.0,
                             pad_damping=pad_damping)
    robot = sim.robots[0]
    start = seed_in_grip(world)
    if motion == "still":
        sim.run(seconds)
    elif motion == "to and fro":
        for i in range(int(round(seconds))):
            robot.set_speed(*((10, 10) if i % 2 else (-10, -10)))
            sim.run(1.0)
    else:
        speed = int(motion.split()[-1])
        robot.set_speed(speed, -speed)
        sim.run(seconds)
    return seed_in_grip(world) - start


def _set_pad_damping(model, damping: float) -> None:
    pads = [g for g in range(model.ngeom) if model.geom(g).name.endswith("finger_pad")]
    if any(model.geom_solref[g][0] >= 0 for g in pads):
        raise ValueError("the finger pads' solref is not in the direct (-stiffness, -damping) format")
    for g in pads:
        model.geom_solref[g][1] = -damping


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=15.0)
    parser.add_argument("--damping", type=float, nargs="*", default=[None],
                        help="finger pads' contact damping (/s); the model's own if left out")
    args = parser.parse_args(argv)
    if not args.seconds > 0 or any(d is not None and not d > 0 for d in args.damping):
        print("khepera: --seconds and --damping must be positive.", file=sys.stderr)
        return 2
    for damping in args.damping:
        label = "the model's damping" if damping is None else f"damping {damping:g} /s"
        moves = []
        for motion in MOTIONS:
            moved = creep(motion, args.seconds, damping) * 1000
            moves.append(f"{motion}: {np.linalg.norm(moved):.2f} mm (x {moved[0]:.2f}, z {moved[2]:.2f})")
        print(f"{label}, {args.seconds:g} s: " + "; ".join(moves))
    return 0


if __name__ == "__main__":
    sys.exit(main())
