"""What a controller may read and command: exactly what a real Khepera with its Gripper offers.

Nothing here knows about MuJoCo. ``mjsim.khepera.Khepera`` implements ``Khepera`` in simulation; a class
talking to a real robot over its serial line (``N``, ``H``, ``D``, ``T,1,...`` commands) could implement it
too, and the controllers would run unchanged.

The units are the robot's own, and their figures have their one home here, for the controllers and for
``mjsim`` alike: the encoders' 12 pulses per mm from the seed paper (section 2.1.1), the speed unit and the
arm's scale from the serial protocol as the client libraries that drive real Kheperas use it (sources in
``models/REFERENCES.md``).
"""

from typing import Protocol, Sequence

N_PROXIMITY = 8  #: IR proximity sensors, 0 to 5 at the front (left to right), 6 and 7 at the back
MAX_PROXIMITY = 1023  #: a saturated IR reading
PULSES_PER_MM = 12.0  #: wheel encoder pulses per mm of travel
MAX_SPEED = 127  #: the largest wheel speed command, pulses per 10 ms
ARM_DOWN = 255  #: gripper arm position with the fingers at the floor
ARM_UP = 180  #: gripper arm position for carrying (the arm's top is about 180)


class Khepera(Protocol):
    """One robot, in Khepera units."""

    def proximity(self) -> Sequence[int]:
        """The 8 IR proximity readings of the last sensing cycle (every 20 ms): 0 (nothing) to 1023
        (saturated), sensors 0 to 7, left side first; 0 to 5 face forward, 6 and 7 back."""

    def encoders(self) -> tuple[int, int]:
        """Left and right wheel encoder counts since the start, 12 pulses per mm of travel, forward positive."""

    def arm_position(self) -> int:
        """Gripper arm position, 0 to 255: 255 is down (fingers at the floor), about 180 up."""

    def fingers_closed(self) -> bool:
        """Whether the gripper's fingers are closed (on an object or on each other)."""

    def object_in_gripper(self) -> bool:
        """The optical barrier between the fingers: an object is there."""

    def set_speed(self, left: int, right: int) -> None:
        """Wheel speeds in pulses per 10 ms, -127 to 127 (10 is about 80 mm/s), rounded and clipped;
        they take effect at the next sensing cycle."""

    def set_arm_position(self, position: int) -> None:
        """Move the arm towards ``position`` (0 to 255; 255 down), at the arm's own pace (about 0.9 s from up
        to down)."""

    def set_fingers(self, closed: bool) -> None:
        """Close (True) or open (False) the fingers, at their own pace (about 0.4 s)."""


class Controller(Protocol):
    """A robot program: one object per robot, called every control period with the robot it drives.

    Only ``step`` is required. A controller may also offer, and whatever runs it uses where offered:

    - ``reset()``: called at the start of every replication, before the first ``step``;
    - ``control_period``: seconds between calls to ``step``, a whole multiple of the 20 ms sensing period
      (default 20 ms);
    - ``behaviour``: the name (a string) of what it is doing now, read after each ``step``. The run's
      records count the time spent in each, its pictures ring each robot in a colour per behaviour;
    - ``behaviours``: every name ``behaviour`` can take, in the order pictures list them;
    - ``decisions``: a list to which it appends what it concluded each time it examined an object:
      ``"seed"`` or ``"obstacle"`` (or another word, which the records count but do not follow). A
      ``"seed"`` is followed until ``behaviour`` is ``SEARCHING`` again or it decides anew, to record
      whether it built on the cluster found or took a seed from it (``encounters.csv``);
    - ``parameters``: a mapping of its settings, recorded with the run.

    A class that the experiment names (``[controller] class = "module:Class"``) is built once per robot
    and replication with the table's other keys as keyword arguments, and with ``rng``, the robot's own
    ``numpy.random.Generator``, where it takes one: its only source of chance, so that the same seed gives
    the same run.
    """

    def step(self, robot: Khepera, time: float) -> None:
        """Read the robot, decide, command it. ``time`` is the robot's clock in seconds."""


#: The ``behaviour`` of a robot looking for something to examine: it ends an examined seed's follow-up.
SEARCHING = "searching"
#: The ``decisions`` that the records follow up.
SEED, OBSTACLE = "seed", "obstacle"
