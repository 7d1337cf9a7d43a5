"""A Braitenberg obstacle avoider: a template for a controller of one's own.

Each wheel's speed is a weighted sum of the front IR readings: what the left sensors see speeds the left
wheel up and slows the right one, so the robot turns away from it, and the nearer anything is, the slower
it goes forward (Braitenberg's vehicle 3b, as on the Khepera's own demonstrations). Where the two sides
see about as much (a wall met head-on), the sum cannot say which way to turn, so the robot keeps turning
the way it last turned until the way ahead is clear.

Run it as any controller an experiment names::

    khepera run --controller braitenberg --controller-arg speed=8 --duration 300

or from an experiment file's ``[controller]`` table (``class = "braitenberg"``, or
``"controllers.braitenberg:BraitenbergAvoider"``). It reads only ``controllers.api.Khepera``, and offers
the optional ``behaviour`` (and ``behaviours``) that records and pictures show; it reports no
``decisions``, so the run's encounters are what the world alone tells (there are none: it picks nothing up).
"""

from __future__ import annotations

from controllers.api import ARM_UP, MAX_PROXIMITY, Khepera

#: How much each front sensor (0 left side ... 5 right side) turns the robot: positive turns it right.
TURN_WEIGHTS = (0.6, 0.9, 1.2, -1.2, -0.9, -0.6)
CRUISING, AVOIDING = "cruising", "avoiding"


class BraitenbergAvoider:
    """Drive about, turning away from whatever the front IR sensors see.

    Args:
      speed: forward speed with nothing in sight, pulses per 10 ms (8 is about 64 mm/s).
      gain: turning speed, in pulses per 10 ms, for a saturated sensor of weight 1.
      threshold: a front reading above it makes the robot avoid (counts, 0 to 1023).
    """

    behaviours = (CRUISING, AVOIDING)

    def __init__(self, speed: int = 8, gain: float = 10.0, threshold: int = 60):
        if not 0 < speed <= 40:
            raise ValueError(f"speed must be from 1 to 40 pulses per 10 ms, not {speed}")
        if gain <= 0 or not 0 <= threshold < MAX_PROXIMITY:
            raise ValueError("gain must be positive and threshold a reading from 0 to 1022")
        self.speed, self.gain, self.threshold = speed, float(gain), threshold
        self.parameters = {"speed": speed, "gain": gain, "threshold": threshold}
        self.reset()

    def reset(self) -> None:
        self.behaviour = CRUISING
        self._side = 1  # the way it last turned: 1 right, -1 left
        self._started = False

    def step(self, robot: Khepera, time: float) -> None:
        if not self._started:  # carry the gripper out of the sensors' way
            robot.set_arm_position(ARM_UP)
            robot.set_fingers(False)
            self._started = True
        front = robot.proximity()[:6]
        if max(front) <= self.threshold:
            self.behaviour = CRUISING
            robot.set_speed(self.speed, self.speed)
            return
        self.behaviour = AVOIDING
        seen = [value / MAX_PROXIMITY for value in front]
        turn = self.gain * sum(w * s for w, s in zip(TURN_WEIGHTS, seen))
        if abs(turn) < 0.5 * self.gain * max(seen):  # head-on: the sides balance, keep turning the same way
            turn = self._side * 0.5 * self.gain * max(seen)
        self._side = 1 if turn > 0 else -1
        forward = self.speed * max(0.0, 1.0 - 2.0 * max(seen[1:5]))  # slow, then stop, as it closes in
        robot.set_speed(forward + turn, forward - turn)
