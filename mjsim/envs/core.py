"""What the environments share: their settings, spaces, and an episode of robots in a world.

**Observation** of a robot, a ``float32`` vector of 13, in the robot's own units (``controllers.api``):

| index | what | range |
|---|---|---|
| 0-7 | the 8 IR proximity readings of the last sensing cycle (0 nothing, 1023 saturated), sensors 0 (left side) to 7 | 0 .. 1023 |
| 8, 9 | the left and right wheel encoders' change since the step before, pulses (12 a mm of travel) | +- 254 x ``frame_skip`` |
| 10 | the gripper arm's position (255 down, about 180 up) | 0 .. 255 |
| 11 | the fingers are closed | 0 or 1 |
| 12 | the optical barrier between the fingers is cut (an object is there) | 0 or 1 |

**Action** of a robot, a ``float32`` vector of 4: the left and right wheel speeds in pulses per 10 ms
(-``max_speed`` .. ``max_speed``, rounded; 10 is about 80 mm/s), the arm (below 0.5: up, position 180;
from 0.5: down, 255) and the fingers (below 0.5: open; from 0.5: closed). A step applies them for
``frame_skip`` sensing periods of 20 ms.

**Rewards**, from the world's truth (the robot never sees it):

- ``"avoid"``: the robot's forward speed over the step as a share of ``max_speed`` (in -1 .. 1), less
  ``contact_penalty`` when at the step's end its body, wheels or gripper touch anything but the floor
  (a wall, a seed, another robot);
- ``"cluster"``: the change of the mean cluster size over the step (``mjsim.clusters``; 0 while no seed
  lies on the floor). With several robots, ``reward="shared"`` gives every robot that change, and
  ``"per_robot"`` gives it to the robots that picked a seed up or set one down in the step, 0 to the others.

An episode ends by truncation after ``episode_seconds``; nothing terminates it earlier.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np

from controllers.api import ARM_DOWN, ARM_UP, MAX_PROXIMITY, MAX_SPEED, N_PROXIMITY
from mjsim.clusters import DEFAULT_CLUSTER_DISTANCE, held_up, measure, seed_centres
from mjsim.simulation import SENSING_PERIOD, Simulation
from mjsim.world import WorldConfig, build_world

TASKS = ("avoid", "cluster")
REWARDS = ("shared", "per_robot")
PULSES_PER_TICK = 2 * MAX_SPEED  # at most, a wheel at full speed over one 20 ms tick


@dataclass(frozen=True)
class EnvConfig:
    """An environment's settings; ``from_experiment`` reads them from an experiment file."""

    task: str = "avoid"
    robots: int = 1
    seeds: int = 10
    arena: float = 0.8
    episode_seconds: float = 60.0
    frame_skip: int = 1  # sensing periods of 20 ms a step
    max_speed: int = 20  # pulses per 10 ms: the largest wheel speed an action can ask for (the robot's: 127)
    contact_penalty: float = 1.0
    reward: str = "shared"  # several robots, clustering: "shared" or "per_robot"
    cluster_distance: float = DEFAULT_CLUSTER_DISTANCE
    timestep: float = 0.005
    view: str = "top"  # what render shows: "top" or "photo"

    def __post_init__(self):
        if self.task not in TASKS:
            raise ValueError(f"task must be one of {', '.join(TASKS)}, not {self.task!r}")
        if self.reward not in REWARDS:
            raise ValueError(f"reward must be one of {', '.join(REWARDS)}, not {self.reward!r}")
        for name in ("robots", "frame_skip", "max_speed"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be a whole number of at least 1, not {value!r}")
        if self.max_speed > MAX_SPEED:
            raise ValueError(f"max_speed must be at most the robot's {MAX_SPEED}, not {self.max_speed}")
        if isinstance(self.seeds, bool) or not isinstance(self.seeds, int) or self.seeds < 0:
            raise ValueError(f"seeds must be a whole number of at least 0, not {self.seeds!r}")
        if not (isinstance(self.episode_seconds, (int, float)) and self.episode_seconds >= self.step_seconds):
            raise ValueError(f"episode_seconds must be at least one step ({self.step_seconds:g} s)")
        if self.view not in ("top", "photo"):
            raise ValueError(f"view must be 'top' or 'photo', not {self.view!r}")
        WorldConfig(arena=self.arena, robots=self.robots, seeds=self.seeds, timestep=self.timestep).check()

    @property
    def step_seconds(self) -> float:
        return self.frame_skip * SENSING_PERIOD

    @property
    def steps(self) -> int:
        """Steps an episode lasts."""
        return int(math.floor(self.episode_seconds / self.step_seconds + 1e-9))

    @classmethod
    def from_experiment(cls, experiment, **settings) -> "EnvConfig":
        """The robots, seeds, arena, duration (as ``episode_seconds``), timestep and cluster distance of an
        experiment (an ``experiments.Experiment`` or the path of its TOML file), with ``settings`` on top."""
        if isinstance(experiment, (str, Path)):
            from experiments.experiment import Experiment

            experiment = Experiment.from_toml(Path(experiment))
        taken = {"robots": experiment.robots, "seeds": experiment.seeds, "arena": experiment.arena,
                 "episode_seconds": experiment.duration, "timestep": experiment.timestep,
                 "cluster_distance": experiment.cluster_distance}
        return cls(**{**taken, **settings})


@numba.njit(cache=True, nogil=True)
def _touching(pairs, count, owner, floor, out):
    """Mark in ``out`` the robots one of whose geoms is in one of the first ``count`` contact ``pairs`` with
    a geom not their own and not the floor."""
    for c in range(count):
        a, b = pairs[c, 0], pairs[c, 1]
        if floor[a] or floor[b] or owner[a] == owner[b]:
            continue
        if owner[a] >= 0:
            out[owner[a]] = True
        if owner[b] >= 0:
            out[owner[b]] = True


def observation_bounds(config: EnvConfig) -> tuple[np.ndarray, np.ndarray]:
    delta = PULSES_PER_TICK * config.frame_skip
    low = np.array([0] * N_PROXIMITY + [-delta, -delta, 0, 0, 0], dtype=np.float32)
    high = np.array([MAX_PROXIMITY] * N_PROXIMITY + [delta, delta, ARM_DOWN, 1, 1], dtype=np.float32)
    return low, high


def action_bounds(config: EnvConfig) -> tuple[np.ndarray, np.ndarray]:
    return (np.array([-config.max_speed, -config.max_speed, 0, 0], dtype=np.float32),
            np.array([config.max_speed, config.max_speed, 1, 1], dtype=np.float32))


class Rendered:
    """``render`` and ``close`` of an environment that holds its ``episode`` and ``render_mode``."""

    episode: "Episode | None"
    render_mode: str | None

    def render(self):
        if self.render_mode != "rgb_array" or self.episode is None:
            return None
        return self.episode.frame()

    def close(self):
        if self.episode is not None:
            self.episode.close()


class Episode:
    """One episode: a world built from ``seed`` (its layout, the sensors' gains and noise), its robots driven
    by the actions given, and the task's rewards."""

    def __init__(self, config: EnvConfig, seed: int):
        self.config = config
        rng = np.random.default_rng(seed)
        world_config = WorldConfig(arena=config.arena, robots=config.robots, seeds=config.seeds,
                                   seed=int(seed), timestep=config.timestep)
        self.world = build_world(world_config, rng)
        self.sim = Simulation(self.world, rng)
        self.robots = self.sim.robots
        self.steps = 0
        self._low, self._high = observation_bounds(config)
        self._encoders = [robot.encoders() for robot in self.robots]
        self._bodies = self.world.robot_body_ids
        self._poses = self._robot_poses()
        self._owner = self.world.geom_robot.astype(np.int64)
        self._floor = np.array([s == "floor" for s in self.world.geom_surface], dtype=np.bool_)
        self._held = held_up(seed_centres(self.world))
        self._size = self._mean_size()
        self.touch = np.zeros(config.robots, dtype=bool)  # at the end of the last step
        self._gripper = [None] * config.robots  # the arm and fingers commanded last, as (down, closed)
        self._view = None

    def observe(self) -> list[np.ndarray]:
        """Every robot's observation (see the module's docstring)."""
        out = []
        bound = float(self._high[N_PROXIMITY])
        for i, robot in enumerate(self.robots):
            left, right = robot.encoders()
            before = self._encoders[i]
            moved = [max(-bound, min(bound, left - before[0])), max(-bound, min(bound, right - before[1]))]
            out.append(np.array([*robot.proximity(), *moved, robot.arm_position(), robot.fingers_closed(),
                                 robot.object_in_gripper()], dtype=np.float32))
        return out

    def act(self, robot: int, action) -> None:
        """Command robot ``robot`` as ``action`` (see the module's docstring) says, from the next tick."""
        speed = self.config.max_speed
        values = action.tolist() if isinstance(action, np.ndarray) else list(action)
        if len(values) != 4:
            raise ValueError(f"an action is 4 numbers (left and right wheel speeds, arm, fingers), not {action!r}")
        left, right, arm, fingers = (float(v) for v in values)
        controls = self.robots[robot]
        controls.set_speed(max(-speed, min(speed, left)), max(-speed, min(speed, right)))
        gripper = (arm >= 0.5, fingers >= 0.5)
        if gripper != self._gripper[robot]:  # a command the robot has already is not sent again
            controls.set_arm_position(ARM_DOWN if gripper[0] else ARM_UP)
            controls.set_fingers(gripper[1])
            self._gripper[robot] = gripper

    def step(self) -> list[float]:
        """Advance one step (``frame_skip`` ticks) under the commands given; the rewards of the step."""
        self._encoders = [robot.encoders() for robot in self.robots]
        for _ in range(self.config.frame_skip):
            self.sim.tick()
        self.steps += 1
        self.touch = self.touching()
        return self._avoid_rewards() if self.config.task == "avoid" else self._cluster_rewards()

    @property
    def truncated(self) -> bool:
        return self.steps >= self.config.steps

    def touching(self) -> np.ndarray:
        """For each robot: whether any of its geoms touches anything but the floor, now."""
        data = self.world.data
        out = np.zeros(self.config.robots, dtype=np.bool_)
        if data.ncon:
            _touching(data.contact.geom, data.ncon, self._owner, self._floor, out)
        return out

    def _robot_poses(self) -> list[tuple[float, float, float]]:
        """x, y and heading of every robot now: plain floats, cheaper than arrays for a few robots."""
        data = self.world.data
        return [(float(data.xpos[b, 0]), float(data.xpos[b, 1]), math.atan2(data.xmat[b, 3], data.xmat[b, 0]))
                for b in self._bodies]

    def _avoid_rewards(self) -> list[float]:
        poses = self._robot_poses()
        fastest = self.config.max_speed * 100 / 12.0 / 1000.0 * self.config.step_seconds  # m a step
        rewards = []
        for (x, y, _), (x0, y0, heading), touching in zip(poses, self._poses, self.touch):
            forward = (x - x0) * math.cos(heading) + (y - y0) * math.sin(heading)
            rewards.append(max(-1.0, min(1.0, forward / fastest)) - self.config.contact_penalty * bool(touching))
        self._poses = poses
        return rewards

    def _cluster_rewards(self) -> list[float]:
        centres = seed_centres(self.world)
        held = held_up(centres)
        size = self._mean_size(centres)
        change = 0.0 if not (math.isfinite(size) and math.isfinite(self._size)) else size - self._size
        changed = held != self._held
        self._held, self._size = held, size
        if self.config.reward == "shared" or self.config.robots == 1:
            return [change] * self.config.robots
        poses = self.world.robot_poses()[:, :2]
        credited = np.zeros(self.config.robots, dtype=bool)
        for seed in np.flatnonzero(changed):  # the robot nearest a seed lifted or set down did it
            credited[int(np.argmin(np.linalg.norm(poses - centres[seed, :2], axis=1)))] = True
        return [change if c else 0.0 for c in credited]

    def frame(self) -> np.ndarray:
        """An RGB picture of the world now through ``config.view`` (480 x 480; ``mjsim.render``)."""
        if self._view is None:
            from mjsim.render import ArenaView

            self._view = ArenaView(self.world, self.config.view, size=(480, 480))
        return self._view.render()

    def close(self) -> None:
        if self._view is not None:
            self._view.close()
            self._view = None

    def _mean_size(self, centres: np.ndarray | None = None) -> float:
        centres = seed_centres(self.world) if centres is None else centres
        return measure(centres, self.config.cluster_distance).mean_cluster_size if len(centres) else float("nan")

