"""Martinoli and Mondada's clustering controller: a subsumption architecture of seven behaviours.

Layer 0, *avoiding deadlock*, suppresses everything else when the wheels are commanded but the encoders
do not move, or when discrimination does not settle in time: the robot backs off and rotates.
Layer 1 switches among *searching* (straight ahead until one of the 6 front sensors notices something),
*discriminating* (a wobble that samples the front sensors over several headings and time steps),
*obstacle avoidance* (a Braitenberg-3c-like network), *moving back* (watching the back sensors),
*picking up the seed* and *dropping the seed* next to the one found, each ending with a turn of about
180 degrees and a new search (section 2.1.2 of the paper).

The controller sees only ``controllers.api.Khepera``. Every threshold, speed and duration is a field of
``ClusteringParameters``. Each behaviour is a generator that issues commands and yields once a control
step; layer 0 may replace the running behaviour at any step.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from dataclasses import dataclass
from typing import Iterator

import numpy as np

from controllers.api import ARM_DOWN, ARM_UP, OBSTACLE, PULSES_PER_MM, SEARCHING, SEED, Khepera

FRONT = slice(0, 6)  # sensors 0 to 5
CENTRAL = (2, 3)
BACK = slice(6, 8)  # sensors 6 and 7
# The behaviours of the subsumption layers: the names ``ClusteringController.behaviour`` takes.
DISCRIMINATING = "discriminating"
AVOIDING_OBSTACLE = "obstacle avoidance"
MOVING_BACK = "moving back"
PICKING_UP = "picking up the seed"
DROPPING = "dropping the seed"
AVOIDING_DEADLOCK = "avoiding deadlock"
BEHAVIOURS = (SEARCHING, DISCRIMINATING, AVOIDING_OBSTACLE, MOVING_BACK, PICKING_UP, DROPPING, AVOIDING_DEADLOCK)
#: What a discrimination concludes (``ClusteringController.decisions``): the object examined was lost
#: on the way ("nothing"), or layer 0 took over before it concluded ("timeout").
NOTHING, TIMEOUT = "nothing", "timeout"
DECISIONS = (SEED, OBSTACLE, NOTHING, TIMEOUT)


@dataclass(frozen=True)
class ClusteringParameters:
    """Thresholds in IR counts (0..1023), speeds in pulses per 10 ms, times in s, distances in mm."""

    control_period: float = 0.02  # s between calls
    search_speed: int = 10  # about 80 mm/s, the paper's mean speed
    notice_threshold: int = 50  # any front sensor above it: something is there
    # Discriminating: approach slowly, steering towards the object, until both central sensors are
    # above ``central_threshold`` (an object that close to a side sensor is faced on the spot, at the
    # wobble speed); then wobble left, right and back, sampling every step. A sample
    # with both centrals above it and a lateral (1 or 4) above ``lateral_threshold`` is "wide";
    # at least ``wide_share`` of wide samples make an obstacle, fewer a seed.
    approach_speed: int = 3
    approach_steer: float = 2.0
    approach_limit_mm: float = 40.0
    central_threshold: int = 900
    # The lower these two, the fewer arrays of seeds pass for a seed. While both centrals read a lone
    # seed above the central threshold, the laterals read only IR noise (at most 18 counts over 80 lone
    # seeds met on the discrimination bench).
    lateral_threshold: int = 60
    wide_share: float = 0.08
    wobble_speed: int = 4
    wobble_angle_deg: float = 30.0
    discrimination_timeout: float = 6.0  # layer 0 takes over if no decision by then
    # Obstacle avoidance (Braitenberg 3c): a base speed and weights on the front sensors.
    avoid_speed: int = 6
    avoid_gain: float = 14.0  # speed units per unit of normalised reading
    avoid_clear_threshold: int = 30  # all front sensors below it ...
    avoid_clear_time: float = 0.3  # ... this long: avoidance is over
    avoid_max_time: float = 4.0
    # Closing in before picking up or dropping: creep on, steering the seed onto the axis, until both
    # central sensors read ``close_in_threshold`` (a seed under about 10 mm from the body).
    close_in_threshold: int = 1000
    close_in_limit_mm: float = 15.0
    # Moving back, picking up and dropping.
    back_speed: int = 4
    back_obstacle_threshold: int = 200  # a back sensor above it stops moving back
    # The open fingers come down on an arc about the arm's hinge that reaches 66 mm from the robot's
    # centre at a standing seed's height (25 mm), 16 mm beyond where they land. Closed in, the seed found
    # is 40 to 48 mm from the centre; backed off 35 mm, its near side and its neighbours' are beyond the
    # arc, which would otherwise land the pads on a neighbour and knock it over.
    pickup_back_mm: float = 35.0
    pickup_forward_speed: int = 2
    pickup_forward_limit_mm: float = 55.0
    pickup_centre_mm: float = 5.0  # on from where the seed cuts the optical barrier, to centre it
    drop_back_mm: float = 50.0  # far enough that the seed coming down clears the one found ...
    drop_forward_mm: float = 24.0  # ... then carried forward to land a few mm short of it ...
    drop_carry_position: int = 240  # ... with the arm this low: the seed clears the floor by about 5 mm
    arm_time: float = 0.9  # the arm travels between up and down in this time
    arm_up: int = ARM_UP  # arm position while searching and carrying
    finger_time: float = 0.4
    # Turning about 180 degrees on the spot, counted with the encoders.
    turn_speed: int = 5
    turn_angle_deg: float = 180.0
    turn_jitter_deg: float = 30.0  # the turn is drawn uniformly within +- this
    wheel_base_mm: float = 53.0  # the Khepera's, used to turn encoder counts into angles
    # Layer 0: avoiding deadlock.
    stuck_time: float = 1.0  # wheels commanded but not turning this long: stuck
    stuck_fraction: float = 0.2  # of the commanded travel
    escape_back_time: float = 0.6
    escape_turn_time: tuple[float, float] = (0.4, 1.2)  # drawn uniformly
    escape_speed: int = 6

    def steps(self, seconds: float) -> int:
        return max(1, int(round(seconds / self.control_period)))

    @classmethod
    def from_arguments(cls, **given) -> "ClusteringParameters":
        """The defaults with ``given`` fields replaced (lists standing for tuples, ints for floats).

        Raises:
          ValueError: for a name that is no field, or a value of the wrong kind, in one sentence.
        """
        fields = {f.name for f in dataclasses.fields(cls)}
        defaults = cls()
        for name, value in given.items():
            if name not in fields:
                raise ValueError(f"Unknown controller parameter '{name}'")
            default = getattr(defaults, name)
            if not _like(value, default):
                raise ValueError(f"Controller parameter '{name}' must be like {default!r}, not {value!r}")
        return dataclasses.replace(defaults, **{k: tuple(v) if isinstance(v, list) else v for k, v in given.items()})


class ClusteringController:
    """One robot's program.

    Args:
      rng: the robot's own random source (turn jitter, escapes).
      params: every setting; or leave it out and give any of its fields as keyword arguments, as an
        experiment file's ``[controller]`` table does.
    """

    behaviours = BEHAVIOURS

    def __init__(self, rng: np.random.Generator, params: ClusteringParameters | None = None, **parameters):
        if params is not None and parameters:
            raise ValueError("Give the clustering controller's parameters or its params, not both")
        self.p = params if params is not None else ClusteringParameters.from_arguments(**parameters)
        self.rng = rng
        self.control_period = self.p.control_period
        self.decisions: list[str] = []  # what each discrimination concluded (``DECISIONS``)
        self.reset()

    @property
    def parameters(self) -> dict:
        return dataclasses.asdict(self.p)

    def reset(self) -> None:
        """Back to the start of a run: searching, carrying nothing, no decisions (the generator goes on)."""
        params = self.p
        self.carrying = False
        self.behaviour = SEARCHING
        self._behaviour: Iterator | None = None
        self._last_encoders: tuple[int, int] | None = None
        self._commanded = [0, 0]
        # encoder pulses moved, and pulses the wheel commands asked for, over the last ``stuck_time``
        self._moved: deque[int] = deque(maxlen=params.steps(params.stuck_time))
        self._expected: deque[float] = deque(maxlen=params.steps(params.stuck_time))
        self.decisions.clear()
        self._steps = 0
        self._discrimination_started: int | None = None

    # Arbitration -------------------------------------------------------------------------------------
    def step(self, robot: Khepera, time: float) -> None:
        self._steps += 1
        if self._deadlocked(robot) or self._discrimination_timed_out():
            self._start(AVOIDING_DEADLOCK, self._avoid_deadlock(robot))
        if self._behaviour is None:
            self._start(SEARCHING, self._search(robot))
        try:
            next(self._behaviour)
        except StopIteration:
            self._behaviour = None
            self.behaviour = SEARCHING

    def _start(self, name: str, behaviour: Iterator) -> None:
        self._discrimination_started = None
        self.behaviour = name
        self._behaviour = behaviour
        self._moved.clear()
        self._expected.clear()

    def _drive(self, robot: Khepera, left: float, right: float) -> None:
        self._commanded = [int(round(left)), int(round(right))]
        robot.set_speed(*self._commanded)

    # Layer 0 -------------------------------------------------------------------------------------------
    def _discrimination_timed_out(self) -> bool:
        if self.behaviour != DISCRIMINATING:
            self._discrimination_started = None
            return False
        if self._discrimination_started is None:
            self._discrimination_started = self._steps
        if self._steps - self._discrimination_started > self.p.steps(self.p.discrimination_timeout):
            self.decisions.append(TIMEOUT)
            return True
        return False

    def _deadlocked(self, robot: Khepera) -> bool:
        """Wheels commanded all through ``stuck_time`` but the encoders barely moving the way commanded.

        Only a whole window of commands counts: the encoders show a command a step or two late (the
        robot acts on readings one sensing period old, and the motors take time to speed up), so the
        first steps after a standstill always look stuck. Only motion the way each wheel is commanded
        counts: a stalled wheel that jitters to and fro has not moved.
        """
        encoders = robot.encoders()
        if self._last_encoders is not None and self.behaviour != AVOIDING_DEADLOCK:
            (left, right), (last_left, last_right) = encoders, self._last_encoders
            command_left, command_right = self._commanded
            moved = (left - last_left) * _sign(command_left) + (right - last_right) * _sign(command_right)
            expected = (abs(command_left) + abs(command_right)) * self.p.control_period * 100.0
            self._moved.append(moved)
            self._expected.append(expected)
            if (len(self._moved) == self._moved.maxlen and min(self._expected) > 0
                    and sum(self._moved) < self.p.stuck_fraction * sum(self._expected)):
                self._last_encoders = encoders
                return True
        self._last_encoders = encoders
        return False

    def _avoid_deadlock(self, robot: Khepera):
        p = self.p
        self._drive(robot, -p.escape_speed, -p.escape_speed)
        for _ in range(p.steps(p.escape_back_time)):
            if max(robot.proximity()[BACK]) > p.back_obstacle_threshold:
                break
            yield
        side = 1 if self.rng.random() < 0.5 else -1
        self._drive(robot, side * p.escape_speed, -side * p.escape_speed)
        yield from self._wait(self.rng.uniform(*p.escape_turn_time))
        self._drive(robot, 0, 0)

    # Layer 1 -------------------------------------------------------------------------------------------
    def _search(self, robot: Khepera):
        p = self.p
        if abs(robot.arm_position() - p.arm_up) > 5:  # left low by layer 0: lift it before driving on
            self._drive(robot, 0, 0)
            robot.set_arm_position(p.arm_up)
            yield from self._wait(p.arm_time)
        while True:
            if self._notices(robot):
                self.behaviour = DISCRIMINATING
                yield from self._discriminate(robot)
                return
            self._drive(robot, p.search_speed, p.search_speed)
            yield

    def _discriminate(self, robot: Khepera):
        """Approach, wobble, then call the object a seed or an obstacle (the paper's rule, many samples).

        Whenever both central sensors are above ``central_threshold``, the lateral pair (1 and 4) is
        checked at the same moment: a large object (wall, robot, array of seeds) lights them too, a
        single seed does not. The share of such samples with active laterals decides.
        """
        p = self.p
        start = robot.encoders()
        while True:  # approach, steering towards the object
            s = robot.proximity()
            if min(s[2], s[3]) >= p.central_threshold:
                break
            if max(s[FRONT]) <= p.notice_threshold // 2 and self._travelled_mm(robot, start) > 5:
                return  # lost it: search again
            if self._travelled_mm(robot, start) > p.approach_limit_mm:
                break
            strongest = int(np.argmax(s[FRONT]))
            if s[strongest] >= p.central_threshold and strongest not in CENTRAL:
                # close beside it: creeping on would wedge the robot against it; face it on the spot
                side = 1 if strongest < CENTRAL[0] else -1  # sensors 0 and 1 are on the left
                self._drive(robot, -side * p.wobble_speed, side * p.wobble_speed)
            else:
                balance = ((s[0] + s[1] + s[2]) - (s[3] + s[4] + s[5])) / 1023.0
                self._creep(robot, max(-1.0, min(1.0, balance)) * p.approach_steer)
            yield
        centred = wide = 0
        for direction, share in ((1, 1.0), (-1, 2.0), (1, 1.0)):  # wobble: left, right, back to centre
            for _ in self._turn(robot, direction * p.wobble_angle_deg * share, p.wobble_speed):
                s = robot.proximity()
                if min(s[2], s[3]) >= p.central_threshold:
                    centred += 1
                    wide += max(s[1], s[4]) >= p.lateral_threshold
                yield
        self._drive(robot, 0, 0)
        if centred == 0:  # never faced it: a wall or a robot alongside is still there, avoid it
            decision = OBSTACLE if self._notices(robot) else NOTHING
        elif wide >= p.wide_share * centred:
            decision = OBSTACLE
        else:
            decision = SEED
        self.decisions.append(decision)
        if decision == OBSTACLE:
            self.behaviour = AVOIDING_OBSTACLE
            yield from self._avoid_obstacle(robot)
        elif decision == SEED:
            if self.carrying:
                self.behaviour = DROPPING
                yield from self._drop_seed(robot)
            else:
                self.behaviour = PICKING_UP
                yield from self._pick_up_seed(robot)

    def _avoid_obstacle(self, robot: Khepera):
        """Braitenberg 3c: each side's sensors speed up the wheel on their side, turning away."""
        p = self.p
        weights_left = [w * p.avoid_gain for w in (0.9, 0.8, 0.5, -0.5, -0.8, -0.9)]
        clear = 0
        for _ in range(p.steps(p.avoid_max_time)):
            s = np.array(robot.proximity()[FRONT]) / 1023.0
            if s.max() * 1023 < p.avoid_clear_threshold:
                clear += 1
                if clear >= p.steps(p.avoid_clear_time):
                    return
            else:
                clear = 0
            # sensors on the left speed the left wheel up and the right one down: the robot turns right. A
            # plain sum in order, not a BLAS dot product, whose kernel (and so its last bit) varies by CPU.
            turn = sum(w * float(v) for w, v in zip(weights_left, s))
            if abs(turn) < 1.0 and s.max() > 0:  # head-on or faint: turn firmly, away from the side seen
                turn = math.copysign(p.avoid_gain * 0.5, turn)
            self._drive(robot, p.avoid_speed * (1 - s.max()) + turn, p.avoid_speed * (1 - s.max()) - turn)
            yield

    def _move_back(self, robot: Khepera, mm: float):
        """Back up ``mm`` watching the back sensors; returns False if something was in the way."""
        p = self.p
        start = robot.encoders()
        self._drive(robot, -p.back_speed, -p.back_speed)
        while self._travelled_mm(robot, start) < mm:
            if max(robot.proximity()[BACK]) > p.back_obstacle_threshold:
                self._drive(robot, 0, 0)
                return False
            yield
        self._drive(robot, 0, 0)
        return True

    def _close_in(self, robot: Khepera):
        """Creep up to the seed ahead, turning towards the brighter central sensor, until both read high."""
        p = self.p
        start = robot.encoders()
        while self._travelled_mm(robot, start) < p.close_in_limit_mm:
            s = robot.proximity()
            if min(s[2], s[3]) >= p.close_in_threshold:
                break
            turn = (s[2] - s[3]) / 1023.0 * p.approach_steer
            self._creep(robot, turn)
            yield
        self._drive(robot, 0, 0)

    def _pick_up_seed(self, robot: Khepera):
        p = self.p
        yield from self._close_in(robot)
        self.behaviour = MOVING_BACK
        if not (yield from self._move_back(robot, p.pickup_back_mm)):
            yield from self._turn_about(robot)  # blocked behind: give this seed up
            return
        self.behaviour = PICKING_UP
        robot.set_fingers(False)
        robot.set_arm_position(ARM_DOWN)
        yield from self._wait(p.arm_time)
        start = robot.encoders()
        self._drive(robot, p.pickup_forward_speed, p.pickup_forward_speed)
        while not robot.object_in_gripper() and self._travelled_mm(robot, start) < p.pickup_forward_limit_mm:
            yield
        cut = robot.encoders()
        while robot.object_in_gripper() and self._travelled_mm(robot, cut) < p.pickup_centre_mm:
            yield
        self._drive(robot, 0, 0)
        if robot.object_in_gripper():
            robot.set_fingers(True)
            yield from self._wait(p.finger_time)
        robot.set_arm_position(p.arm_up)
        yield from self._wait(p.arm_time)
        self.carrying = robot.object_in_gripper()
        if not self.carrying:
            robot.set_fingers(False)
        yield from self._turn_about(robot)

    def _drop_seed(self, robot: Khepera):
        """Put the carried seed down a few mm short of the seed found ahead.

        The held seed tilts with the arm, and on the way down its lower end sweeps forward, over the
        height of a standing seed, to about 70 mm from the robot's centre, while it lands at about 45 mm.
        Lowered right behind the seed found, it would knock it over; so the robot backs off, lowers the
        seed until it nearly touches the floor, carries it on, and only then puts it down and lets go.
        Before carrying it on it sets the seed down and takes it again: a seed held lower in the fingers
        (one slides towards the fingertips when it is pushed against a wall, or while the robot turns) would
        drag on the floor and hold the robot back, and layer 0 would take over with the seed still held.
        """
        p = self.p
        yield from self._close_in(robot)
        self.behaviour = MOVING_BACK
        if not (yield from self._move_back(robot, p.drop_back_mm)):
            yield from self._turn_about(robot)  # blocked behind: drop elsewhere
            return
        self.behaviour = DROPPING
        robot.set_arm_position(ARM_DOWN)  # set it down and take it again (see above)
        yield from self._wait(p.arm_time)
        robot.set_fingers(False)
        yield from self._wait(p.finger_time)
        robot.set_fingers(True)
        yield from self._wait(p.finger_time)
        robot.set_arm_position(p.drop_carry_position)
        yield from self._wait(p.finger_time)
        start = robot.encoders()
        self._drive(robot, p.pickup_forward_speed, p.pickup_forward_speed)
        while self._travelled_mm(robot, start) < p.drop_forward_mm:
            yield
        self._drive(robot, 0, 0)
        robot.set_arm_position(ARM_DOWN)
        yield from self._wait(p.finger_time)  # the last few mm down to the floor
        robot.set_fingers(False)
        yield from self._wait(p.finger_time)
        yield from self._move_back(robot, 5.0)  # let the fingers clear the seed
        robot.set_arm_position(p.arm_up)
        yield from self._wait(p.arm_time)
        self.carrying = robot.object_in_gripper()
        yield from self._turn_about(robot)

    # Motion primitives -------------------------------------------------------------------------------
    def _turn_about(self, robot: Khepera):
        p = self.p
        angle = p.turn_angle_deg + self.rng.uniform(-p.turn_jitter_deg, p.turn_jitter_deg)
        direction = 1 if self.rng.random() < 0.5 else -1
        yield from self._turn(robot, direction * angle, p.turn_speed)
        self._drive(robot, 0, 0)

    def _turn(self, robot: Khepera, angle_deg: float, speed: int):
        """Turn on the spot by ``angle_deg`` (counter-clockwise positive), measured with the encoders."""
        arc = abs(math.radians(angle_deg)) * self.p.wheel_base_mm / 2 * PULSES_PER_MM
        start = robot.encoders()
        side = 1 if angle_deg > 0 else -1
        self._drive(robot, -side * speed, side * speed)
        limit = self.p.steps(3 * arc / PULSES_PER_MM / (speed * 100 / PULSES_PER_MM) + 0.5)
        for _ in range(limit):
            now = robot.encoders()
            if (abs(now[0] - start[0]) + abs(now[1] - start[1])) / 2 >= arc:
                return
            yield

    def _notices(self, robot: Khepera) -> bool:
        """Something is in front: one of the 6 front sensors is above the notice threshold."""
        return max(robot.proximity()[FRONT]) > self.p.notice_threshold

    def _creep(self, robot: Khepera, turn: float) -> None:
        """Forward at the approach speed, turning left for positive ``turn``."""
        self._drive(robot, self.p.approach_speed - turn, self.p.approach_speed + turn)

    def _travelled_mm(self, robot: Khepera, start: tuple[int, int]) -> float:
        now = robot.encoders()
        return (abs(now[0] - start[0]) + abs(now[1] - start[1])) / 2 / PULSES_PER_MM

    def _wait(self, seconds: float):
        for _ in range(self.p.steps(seconds)):
            yield


def _sign(x: float) -> int:
    return (x > 0) - (x < 0)


def _like(value, default) -> bool:
    """A TOML value that can stand for ``default``: ints for floats, lists of numbers for tuples."""
    if isinstance(value, bool) or isinstance(default, bool):
        return isinstance(value, bool) and isinstance(default, bool)
    if isinstance(default, float):
        return isinstance(value, (int, float))
    if isinstance(default, tuple):
        return (isinstance(value, (list, tuple)) and len(value) == len(default)
                and all(_like(v, d) for v, d in zip(value, default)))
    return isinstance(value, type(default))
