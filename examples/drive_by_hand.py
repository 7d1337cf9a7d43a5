"""One Khepera driven by hand towards a wall, reading its IR sensors in Khepera units on the way.

No controller: commands given between ticks take effect at the next 20 ms tick, and the readings are those
of the last sensing cycle, as on the real robot over its serial line. Run it from the repository root:
``python examples/drive_by_hand.py``.
"""

import numpy as np

from controllers.api import PULSES_PER_MM
from mjsim import Simulation, WorldConfig, build_world


def main() -> None:
    world = build_world(WorldConfig(arena=0.8, robots=1, seeds=0, seed=0))
    world.place_robot(0, 0.2, 0.0, 0.0)  # 20 cm east of the arena's centre, facing the east wall
    sim = Simulation(world, np.random.default_rng(0))
    robot = sim.robots[0]
    robot.set_speed(5, 5)  # pulses per 10 ms: about 42 mm/s
    print(" time   gap to wall   encoders        IR 0..7 (0 nothing, 1023 saturated)")
    start = robot.encoders()
    for tick in range(1, 200):
        sim.tick()
        if tick % 20:
            continue
        gap = world.half_side - world.robot_poses()[0, 0] - world.robot_radius
        print(f"{sim.time:5.2f} s  {gap * 1000:6.1f} mm   {robot.encoders()}   {list(robot.proximity())}")
        if max(robot.proximity()[2:4]) > 800:
            robot.set_speed(0, 0)  # stop before the wall
    travelled = sum(b - a for a, b in zip(start, robot.encoders())) / 2 / PULSES_PER_MM
    gap = world.half_side - world.robot_poses()[0, 0] - world.robot_radius
    print(f"stopped {gap * 1000:.1f} mm from the wall after {travelled:.1f} mm by the encoders; the arm at "
          f"{robot.arm_position()} (255 down, about 180 up), fingers {'closed' if robot.fingers_closed() else 'open'}")


if __name__ == "__main__":
    main()
