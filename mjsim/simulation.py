"""Stepping a world: physics at its timestep, IR sensing at 20 ms, each robot's controller at its period."""

from __future__ import annotations

import math
from typing import Callable, Sequence

import mujoco
import numpy as np

from mjsim.ir import IRParameters, IRSensors
from mjsim.khepera import Khepera

SENSING_PERIOD = 0.02  # s: the Khepera updates all 8 proximity values every 20 ms
_NO_SENSORS = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)


class Simulation:
    """A world with its robots' interfaces, IR sensors and (optionally) controllers.

    Args:
      world: a built ``mjsim.World``.
      rng: the run's generator (IR gains and noise).
      controllers: one object with ``step(robot, time)`` per robot, or None to drive robots by hand.
      control_period: seconds between controller calls, a whole multiple of the sensing period.
      ir_params: the IR model's parameters.
      nominal_ir: gain 1, no noise (calibration).
    """

    def __init__(self, world, rng: np.random.Generator, controllers: Sequence | None = None,
                 control_period: float = SENSING_PERIOD, ir_params: IRParameters = IRParameters(),
                 nominal_ir: bool = False):
        self.world = world
        self.model, self.data = world.model, world.data
        self.rng = rng
        self.robots = [Khepera(world, i) for i in range(world.n_robots)]
        self.ir = IRSensors(world, rng, ir_params, nominal=nominal_ir)
        if controllers is not None and len(controllers) != world.n_robots:
            raise ValueError(f"{len(controllers)} controllers for {world.n_robots} robots")
        self.controllers = controllers
        self.steps_per_tick = _whole_ratio(SENSING_PERIOD, self.model.opt.timestep, "sensing period", "timestep")
        self.ticks_per_control = _whole_ratio(control_period, SENSING_PERIOD, "control period", "sensing period")
        self.ticks = 0
        self.sense()

    @property
    def time(self) -> float:
        return self.ticks * SENSING_PERIOD

    def sense(self) -> None:
        """Cast the IR rays now and hand every robot its counts."""
        counts = self.ir.read()
        for robot, c in zip(self.robots, counts):
            robot.set_proximity(c)

    def tick(self) -> None:
        """Advance one sensing period: physics, then IR, then (at their period) the controllers."""
        self._step_physics()
        self.ticks += 1
        self.sense()
        if self.controllers is not None and self.ticks % self.ticks_per_control == 0:
            for robot, controller in zip(self.robots, self.controllers):
                controller.step(robot, self.time)

    def _step_physics(self) -> None:
        """The physics steps of one tick, MuJoCo's sensors computed on the last one only.

        Nothing reads the sensors between ticks, and each gripper barrier (a rangefinder) would cast a
        ray at every step; the dynamics do not depend on the sensors, so the trajectory is the same.
        """
        opt = self.model.opt
        flags = opt.disableflags
        if self.steps_per_tick > 1:
            opt.disableflags = flags | _NO_SENSORS
            try:
                mujoco.mj_step(self.model, self.data, nstep=self.steps_per_tick - 1)
            finally:
                opt.disableflags = flags
        mujoco.mj_step(self.model, self.data)

    def run(self, duration: float, every: Callable[["Simulation"], None] | None = None,
            every_period: float = 1.0) -> None:
        """Tick for ``duration`` seconds, calling ``every(self)`` each ``every_period`` of simulated time."""
        ticks = int(round(duration / SENSING_PERIOD))
        per_call = max(1, int(round(every_period / SENSING_PERIOD)))
        for _ in range(ticks):
            self.tick()
            if every is not None and self.ticks % per_call == 0:
                every(self)

    def warnings(self) -> dict[str, int]:
        """MuJoCo warnings raised so far, by name; empty when there were none."""
        return {mujoco.mjtWarning(i).name: int(n) for i, n in enumerate(self.data.warning.number) if n}


def _whole_ratio(period: float, unit: float, what: str, of: str) -> int:
    ratio = period / unit
    n = int(round(ratio))
    if n < 1 or not math.isclose(ratio, n, rel_tol=1e-6):
        raise ValueError(f"the {what} ({period:g} s) must be a whole multiple of the {of} ({unit:g} s)")
    return n
