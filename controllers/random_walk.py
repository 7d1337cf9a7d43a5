"""A random walk that picks up what it bumps into and drops it after a while: a template for a controller
that uses the gripper.

The robot drives straight ahead and turns on the spot by a random angle at random moments (a run-and-tumble
walk: runs of exponentially distributed length), steering away from walls and robots it sees coming.
Whatever it bumps into (both central sensors saturated), it tries to pick up: it backs off, opens and
lowers the gripper, creeps forward until the optical barrier between the fingers is cut, closes the
fingers and lifts the arm. Whatever it then holds (a seed; a wall or a robot cannot be held) it carries
until a random time has passed, and sets down where it is. It tells a seed from nothing but what the
barrier says, so it builds no clusters on purpose; compare ``controllers.clustering``.

Run it by name (``khepera run --controller random-walk``) or from an experiment file
(``class = "random-walk"``); ``rng`` is the robot's own random generator, handed to it by the runner.
It offers the optional ``behaviour``, ``behaviours`` and ``reset`` of ``controllers.api``.
"""

from __future__ import annotations

import math

import numpy as np

from controllers.api import ARM_DOWN, ARM_UP, MAX_PROXIMITY, PULSES_PER_MM, Khepera

WALKING, TURNING, PICKING_UP, CARRYING, DROPPING = "walking", "turning", "picking up", "carrying", "dropping"
CONTROL_PERIOD = 0.02  # s
WHEEL_BASE_MM = 53.0  # to turn encoder counts into angles
ARM_TIME, FINGER_TIME = 0.9, 0.4  # s the arm takes from up to down, and the fingers to open or close


class RandomWalker:
    """Walk at random, pick up what it bumps into, set it down after a while.

    Args:
      rng: the robot's random generator (turns, run lengths, how long it carries).
      speed: walking speed, pulses per 10 ms (8 is about 64 mm/s).
      run_time: mean seconds between random turns.
      carry_time: mean seconds it carries what it picked up.
      bump_threshold: both central sensors above it: something to pick up (counts).
      avoid_threshold: a lateral sensor above it: steer away (counts).
    """

    behaviours = (WALKING, TURNING, PICKING_UP, CARRYING, DROPPING)
    control_period = CONTROL_PERIOD

    def __init__(self, rng: np.random.Generator, speed: int = 8, run_time: float = 4.0, carry_time: float = 20.0,
                 bump_threshold: int = 950, avoid_threshold: int = 300):
        for name, value in (("speed", speed), ("run_time", run_time), ("carry_time", carry_time)):
            if not value > 0:
                raise ValueError(f"{name} must be positive, not {value}")
        if not 0 < avoid_threshold < bump_threshold <= MAX_PROXIMITY:
            raise ValueError("the thresholds must satisfy 0 < avoid_threshold < bump_threshold <= 1023")
        self.rng = rng
        self.speed, self.run_time, self.carry_time = speed, run_time, carry_time
        self.bump_threshold, self.avoid_threshold = bump_threshold, avoid_threshold
        self.parameters = {"speed": speed, "run_time": run_time, "carry_time": carry_time,
                           "bump_threshold": bump_threshold, "avoid_threshold": avoid_threshold}
        self.reset()

    def reset(self) -> None:
        self.behaviour = WALKING
        self.carrying = False
        self._program = None

    def step(self, robot: Khepera, time: float) -> None:
        if self._program is None:
            self._program = self._walk(robot)
        next(self._program)

    # The program: generators that command the robot and yield once a control step ----------------------
    def _walk(self, robot: Khepera):
        robot.set_arm_position(ARM_UP)
        robot.set_fingers(False)
        yield from self._wait(ARM_TIME)
        put_down_at = math.inf
        steps = 0
        while True:
            steps_left = self._steps(self.rng.exponential(self.run_time))
            self.behaviour = CARRYING if self.carrying else WALKING
            while steps_left > 0:
                s = robot.proximity()
                if not self.carrying and min(s[2], s[3]) >= self.bump_threshold:
                    yield from self._pick_up(robot)
                    if self.carrying:
                        put_down_at = steps + self._steps(self.rng.exponential(self.carry_time))
                    break
                if self.carrying and steps >= put_down_at:
                    yield from self._put_down(robot)
                    put_down_at = math.inf
                    break
                left, right = max(s[0], s[1]), max(s[4], s[5])
                if max(left, right) > self.avoid_threshold:  # steer away from the side that sees more
                    turn = 0.6 * self.speed * (1 if left > right else -1)
                    robot.set_speed(self.speed / 2 + turn, self.speed / 2 - turn)
                else:
                    robot.set_speed(self.speed, self.speed)
                steps += 1
                steps_left -= 1
                yield
            before = self.behaviour
            self.behaviour = TURNING
            yield from self._turn(robot, self.rng.uniform(-180.0, 180.0))
            self.behaviour = before

    def _pick_up(self, robot: Khepera):
        self.behaviour = PICKING_UP
        yield from self._travel(robot, -35.0, 4)  # room for the open fingers to come down in front of it
        robot.set_fingers(False)
        robot.set_arm_position(ARM_DOWN)
        yield from self._wait(ARM_TIME)
        start = robot.encoders()
        robot.set_speed(2, 2)
        while not robot.object_in_gripper() and self._travelled_mm(robot, start) < 55.0:
            yield
        robot.set_speed(0, 0)
        if robot.object_in_gripper():
            robot.set_fingers(True)
            yield from self._wait(FINGER_TIME)
        robot.set_arm_position(ARM_UP)
        yield from self._wait(ARM_TIME)
        self.carrying = robot.object_in_gripper()
        if not self.carrying:
            robot.set_fingers(False)
        self.behaviour = CARRYING if self.carrying else WALKING

    def _put_down(self, robot: Khepera):
        self.behaviour = DROPPING
        robot.set_speed(0, 0)
        robot.set_arm_position(ARM_DOWN)
        yield from self._wait(ARM_TIME)
        robot.set_fingers(False)
        yield from self._wait(FINGER_TIME)
        yield from self._travel(robot, -20.0, 4)  # let the fingers clear it
        robot.set_arm_position(ARM_UP)
        yield from self._wait(ARM_TIME)
        self.carrying = robot.object_in_gripper()
        self.behaviour = CARRYING if self.carrying else WALKING

    # Motion primitives ---------------------------------------------------------------------------------
    def _turn(self, robot: Khepera, angle_deg: float, speed: int = 5):
        """On the spot by ``angle_deg`` (counter-clockwise positive), counted with the encoders."""
        arc = abs(math.radians(angle_deg)) * WHEEL_BASE_MM / 2 * PULSES_PER_MM
        side = 1 if angle_deg > 0 else -1
        start = robot.encoders()
        robot.set_speed(-side * speed, side * speed)
        for _ in range(self._steps(3 * arc / (speed * 100) + 0.5)):  # at most three times as long as it should
            now = robot.encoders()
            if (abs(now[0] - start[0]) + abs(now[1] - start[1])) / 2 >= arc:
                break
            yield
        robot.set_speed(0, 0)

    def _travel(self, robot: Khepera, mm: float, speed: int):
        """Straight on by ``mm`` (backwards when negative), counted with the encoders, for at most 3 s."""
        start = robot.encoders()
        direction = 1 if mm > 0 else -1
        robot.set_speed(direction * speed, direction * speed)
        for _ in range(self._steps(3.0)):
            if self._travelled_mm(robot, start) >= abs(mm):
                break
            yield
        robot.set_speed(0, 0)

    def _wait(self, seconds: float):
        for _ in range(self._steps(seconds)):
            yield

    def _steps(self, seconds: float) -> int:
        return max(1, int(round(seconds / CONTROL_PERIOD)))

    @staticmethod
    def _travelled_mm(robot: Khepera, start: tuple[int, int]) -> float:
        now = robot.encoders()
        return (abs(now[0] - start[0]) + abs(now[1] - start[1])) / 2 / PULSES_PER_MM
