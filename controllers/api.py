"""What a controller may read and command: exactly what a real Khepera with its Gripper offers.

Nothing here knows about MuJoCo. ``mjsim.khepera.Khepera`` implements this protocol in simulation; a class
talking to a real robot over its serial line (``N``, ``H``, ``D``, ``T,1,...`` commands) could implement it
too, and the controllers would run unchanged.
"""

from typing import Protocol, Sequence

N_PROXIMITY = 8
ARM_DOWN = 255
ARM_UP = 180


class Khepera(Protocol):
    """One robot, in Khepera units."""

    def proximity(self) -> Sequence[int]:
        """The 8 IR proximity readings, 0 (nothing) to 1023 (saturated), sensors 0..7 (left side first)."""

    def encoders(self) -> tuple[int, int]:
        """Left and right wheel encoder counts (12 pulses per mm of travel)."""

    def arm_position(self) -> int:
        """Gripper arm position, 0..255; 255 is down, about 180 up."""

    def fingers_closed(self) -> bool:
        """Whether the gripper's fingers are closed (on an object or on each other)."""

    def object_in_gripper(self) -> bool:
        """The optical barrier between the fingers: an object is there."""

    def set_speed(self, left: int, right: int) -> None:
        """Wheel speeds in pulses per 10 ms, -127..127 (10 is about 80 mm/s)."""

    def set_arm_position(self, position: int) -> None:
        """Move the arm to ``position`` (0..255)."""

    def set_fingers(self, closed: bool) -> None:
        """Close (True) or open (False) the fingers."""


class Controller(Protocol):
    """A robot program: called every control period with the robot it drives."""

    def step(self, robot: Khepera, time: float) -> None:
        """Read the robot, decide, command it. ``time`` is the robot's clock in seconds."""
