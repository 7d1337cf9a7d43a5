"""Khepera units at the controller boundary, converted to and from SI in this one place.

The robot's units are those of ``controllers.api`` (their one home): a speed unit is one encoder pulse per
10 ms, there are 12 pulses per mm of travel, and the gripper arm position p (0..255, 255 = down) maps to an
arm angle of 0.784 degrees a step (sources in ``models/REFERENCES.md``). The wheel radius is read from the
compiled model, never re-typed here.
"""

import functools
import math
from dataclasses import dataclass

from controllers.api import ARM_DOWN, MAX_SPEED, PULSES_PER_MM  # noqa: F401 (MAX_SPEED: for mjsim.khepera)

SENSING_PERIOD = 0.02  # s: the Khepera updates all 8 proximity values every 20 ms
SPEED_UNIT_PULSES_PER_S = 100.0  # 1 unit = 1 pulse per 10 ms
ARM_DEGREES_PER_STEP = 0.784
ARM_MIN = 0


@dataclass(frozen=True)
class KheperaUnits:
    """Conversions for one robot model; ``wheel_radius`` in metres."""

    wheel_radius: float

    @functools.cached_property
    def pulses_per_radian(self) -> float:
        return self.wheel_radius * 1000.0 * PULSES_PER_MM

    def speed_to_wheel_rate(self, units: float) -> float:
        """Speed command (pulses per 10 ms) to wheel angular velocity (rad/s)."""
        return units * SPEED_UNIT_PULSES_PER_S / self.pulses_per_radian

    def wheel_angle_to_pulses(self, angle: float) -> int:
        """Wheel joint angle (rad) to encoder count."""
        return int(math.floor(angle * self.pulses_per_radian + 0.5))

    def pulses_to_metres(self, pulses: float) -> float:
        return pulses / PULSES_PER_MM / 1000.0


def arm_position_to_angle(position: float) -> float:
    """Arm position 0..255 (255 = down) to the arm hinge angle in radians (0 = down, positive lifts)."""
    return math.radians((ARM_DOWN - position) * ARM_DEGREES_PER_STEP)


def arm_angle_to_position(angle: float) -> int:
    position = ARM_DOWN - math.degrees(angle) / ARM_DEGREES_PER_STEP
    return int(min(ARM_DOWN, max(ARM_MIN, round(position))))
