"""Stepping a world: physics at its timestep, sensing at 20 ms, each robot's controller at its period.

A robot senses the world at the start of every tick (every 20 ms, the rate at which the real Khepera
refreshes its 8 proximity values): its IR counts, wheel encoders, arm, fingers and optical barrier are
frozen there. Its controller decides from them while the physics moves the world on through the tick
under the commands decided at the tick before; the new commands take effect at the start of the next
tick. So a robot acts on what it sensed one sensing period (20 ms) earlier, as the real robot acts on the
last completed sensing cycle. The physics and the sensing with the controllers can therefore run on two
threads (``threaded``); the result is the same, bit for bit, on one. Whether two threads are faster depends
on the machine (``ThreadChoice``): ``threaded="auto"`` times both ways as it goes and keeps the faster.
"""

from __future__ import annotations

import math
import time
from typing import Callable, Sequence

import mujoco
import numpy as np

from mjsim import handoff
from mjsim.ir import IRModel, IRSensors
from mjsim.khepera import Khepera
from mjsim.units import SENSING_PERIOD

_NO_SENSORS = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)


class SensedState:
    """The world copied at one instant: what the robots' sensors read from it (poses for the IR rays and the
    gripper barriers' ray, the joint sensors), the bodies' poses and positions for whoever watches
    (``Simulation.watch``), and the time.

    The arrays are those of ``frame``, an ``MjData`` of the world's model that holds only these copies: a
    ray MuJoCo casts in it (``mjsim.khepera.barrier_reading``) sees the world as it was. They are copied
    from ``data`` as it is now, and again at each ``take``.
    """

    SENSED = ("cam_xpos", "cam_xmat", "geom_xpos", "geom_xmat", "site_xpos", "site_xmat", "sensordata")
    WATCHED = ("xpos", "xmat", "qpos")  # all named as in MjData

    def __init__(self, data: mujoco.MjData):
        self.frame = mujoco.MjData(data.model)
        for name in self.SENSED + self.WATCHED:
            setattr(self, name, getattr(self.frame, name))
        self._data = data
        # The arrays of an MjData stay where they are, but each attribute read makes a new view of one:
        # kept, the views make the ten copies a third cheaper.
        self._copies = tuple((getattr(self, name), getattr(data, name)) for name in self.SENSED + self.WATCHED)
        self.take()

    def take(self, watched: bool = True) -> None:
        """Copy the world's state now; the ``WATCHED`` arrays only if ``watched``."""
        for target, source in self._copies if watched else self._copies[:len(self.SENSED)]:
            np.copyto(target, source)
        self.time = float(self._data.time)


class ThreadChoice:
    """Which way a simulation ticks faster on this machine now: with the sensing and the controllers on a
    second thread, or all on one.

    A second thread hides the robots' work behind the physics (``mjsim.handoff`` hands it over and back
    without waking a thread), but where two busy threads slow each other down (two hyperthreads of one
    core, a machine already loaded) that can cost more than it hides. So ``ticked`` is told how long each tick
    took, and the choice times windows of ``WINDOW`` ticks, the other way and the way it goes in turns,
    ``PAIRS`` times each, after the first ``WARM_UP`` ticks (slower whichever way they go: code and caches
    warm up) and then every ``RECHECK`` ticks (the load of a shared machine changes). It keeps the way it
    goes (at the start, two threads) unless the other way was ``MARGIN`` faster in every pair of windows: on
    a shared machine a window can take a fifth longer than the next for no reason of its own, and a choice
    on the sums of two windows each way took the slower way at a quarter of its checks. So a check ends at
    the first pair in which the other way was not that much faster: the pairs left could not change the
    choice, and where the way it goes is the faster, the other is timed for one window, not ``PAIRS``.
    ``threaded`` is the way the next tick goes. The choice changes only the speed, never the trajectory.

    ``spare_core``, if given, says whether this process may take a second core now: where other processes
    share the machine (the workers of ``khepera run``), a second thread pays only once they leave a core
    idle. While it says no, the choice goes on one thread and times nothing, asking again every
    ``ASK_EVERY`` ticks; once it says yes, the choice goes on as a new one starts: on two threads, checked
    after ``WARM_UP`` ticks. It is asked too before each recheck.
    """

    WINDOW = 50  # ticks timed in a row: 1 s of simulated time
    PAIRS = 4  # windows timed each way at a check, in turns, at most
    RECHECK = 6000  # ticks between checks: two simulated minutes
    MARGIN = 0.05  # the other way must be this much faster in every pair to be taken
    WARM_UP = 50  # ticks before the first check
    ASK_EVERY = 250  # ticks between asking ``spare_core`` while it says no: 5 simulated seconds

    def __init__(self, spare_core: Callable[[], bool] | None = None):
        self._spare_core = spare_core
        self._held_back = spare_core is not None and not spare_core()  # one thread, untimed, till a core is spare
        self._kept = not self._held_back  # the way chosen
        self._plan: list[bool] = []  # the ways the next windows are timed
        self._other = 0.0  # the time of the other way's window in the pair being timed
        self._window = 0.0
        self._count = 0
        self._settled = self.RECHECK - self.WARM_UP  # ticks since the last choice

    def _check_plan(self) -> list[bool]:
        return [not self._kept, self._kept] * self.PAIRS

    @property
    def threaded(self) -> bool:
        """Whether the next tick goes on two threads."""
        return self._plan[0] if self._plan else self._kept

    def ticked(self, seconds: float) -> None:
        """A tick took ``seconds`` the way ``threaded`` said."""
        if not self._plan:
            self._settled += 1
            if self._held_back:
                if self._settled % self.ASK_EVERY == 0 and self._spare_core():  # as a new choice from here
                    self._held_back, self._kept, self._settled = False, True, self.RECHECK - self.WARM_UP
            elif self._settled >= self.RECHECK:
                if self._spare_core is not None and not self._spare_core():
                    self._held_back, self._kept, self._settled = True, False, 0
                else:
                    self._plan = self._check_plan()
            return
        self._window += seconds
        self._count += 1
        if self._count < self.WINDOW:
            return
        way, window = self._plan.pop(0), self._window
        self._window, self._count = 0.0, 0
        if way != self._kept:  # a pair opens with the other way
            self._other = window
            return
        # the other way must win every pair: once it loses one, the pairs left cannot change the choice
        won = self._other < (1 - self.MARGIN) * window
        if won and self._plan:
            return
        if won:
            self._kept = not self._kept
        self._plan = []
        self._settled = 0


class Simulation:
    """A world with its robots' interfaces, IR sensors and (optionally) controllers.

    Args:
      world: a built ``mjsim.World``.
      rng: the run's generator (IR gains and noise).
      controllers: one object with ``step(robot, time)`` per robot (``controllers.api.Controller``), or
        None to drive robots by hand (commands given between ticks take effect at the start of the next
        one). Each one's ``reset()``, where it has one, is called here and by ``reset``.
      control_period: seconds between controller calls, a whole multiple of the sensing period; by
        default the controllers' own ``control_period`` (which must agree), else the sensing period.
      ir: the IR sensors' model (``mjsim.ir.IRModel``: the real Khepera's fit by default).
      nominal_ir: gain 1, no noise (calibration).
      threaded: let the robots sense and decide on a second thread while the physics steps (True), or
        not (False), or time both as it goes and keep the faster ("auto", or a ``ThreadChoice`` of one's
        own, one told whether a core is spare, say; one thread where ``mjsim.handoff.available()`` is
        False). It changes the speed only; leave it off when other processes keep every core busy.
    """

    def __init__(self, world, rng: np.random.Generator, controllers: Sequence | None = None,
                 control_period: float | None = None, ir: IRModel = IRModel(),
                 nominal_ir: bool = False, threaded: bool | str = False):
        self.world = world
        self.model, self.data = world.model, world.data
        self.rng = rng
        self.sensed = SensedState(self.data)
        self._commands = self.data.ctrl.copy()
        self.robots = [Khepera(world, i, self.sensed.frame, self._commands) for i in range(world.n_robots)]
        self.ir = IRSensors(world, rng, ir, nominal=nominal_ir)
        if controllers is not None and len(controllers) != world.n_robots:
            raise ValueError(f"{len(controllers)} controllers for {world.n_robots} robots")
        self.controllers = controllers
        if control_period is None:
            control_period = _controllers_period(controllers)
        self.steps_per_tick = _whole_ratio(SENSING_PERIOD, self.model.opt.timestep, "sensing period", "timestep")
        self.ticks_per_control = _whole_ratio(control_period, SENSING_PERIOD, "control period", "sensing period")
        self.ticks = 0
        if threaded == "auto":
            threaded = ThreadChoice()
        if not isinstance(threaded, (bool, ThreadChoice)):
            raise ValueError(f"threaded is True, False, 'auto' or a ThreadChoice, not {threaded!r}")
        if isinstance(threaded, ThreadChoice) and not handoff.available():
            threaded = False
        self.thread_choice = threaded if isinstance(threaded, ThreadChoice) else None
        self._watcher = None
        self._deciding = None
        if threaded is True or self.thread_choice is not None:
            self._deciding = handoff.HandOff(self._sense_and_decide)
        self._reset_controllers()
        self.sense()

    @property
    def time(self) -> float:
        return self.ticks * SENSING_PERIOD

    def sense(self) -> None:
        """Let every robot sense the world as it is now: freeze its sensors' values, cast the IR rays."""
        self.sensed.take()
        self._hand_out_ir()

    def reset(self) -> None:
        """The world back as built (``World.reset``), the robots' pending commands with it, time 0, and
        each controller's ``reset()`` called where it has one."""
        self.world.reset()
        np.copyto(self._commands, self.data.ctrl)
        self.ticks = 0
        self._reset_controllers()
        self.sense()

    def _reset_controllers(self) -> None:
        for controller in self.controllers or ():
            reset = getattr(controller, "reset", None)
            if callable(reset):
                reset()

    def tick(self) -> None:
        """Advance one sensing period.

        The commands given so far take effect and the physics steps through the period; meanwhile every
        robot senses the world as it was at the start of the period and, at their period, the
        controllers decide the commands of the next tick.
        """
        choice = self.thread_choice
        started = time.perf_counter() if choice is not None else 0.0
        np.copyto(self.data.ctrl, self._commands)
        self.sensed.take(watched=self._watcher is not None)
        if self._deciding is None or (choice is not None and not choice.threaded):
            self._step_physics()
            self._sense_and_decide()
        else:
            self._deciding.start()
            try:
                self._step_physics(in_one_call=True)
            finally:
                self._deciding.finish()
        self.ticks += 1
        if choice is not None:
            choice.ticked(time.perf_counter() - started)

    def watch(self, watcher: Callable[[SensedState, int], None] | None) -> None:
        """Show ``watcher(state, ticks)`` the world at the start of every tick from the next on, frozen as the
        robots sense it, with the ticks done so far; None stops it.

        It is called before the controllers decide, so it sees them as they were at the end of the tick
        before, and on the thread that senses: where there are two, beside the physics, which its measuring
        then costs no time. The world after the last tick is seen by no tick:
        ``watcher(SensedState(sim.data), sim.ticks)`` shows it.
        """
        self._watcher = watcher

    def _sense_and_decide(self) -> None:
        """The watcher's look at the frozen state, the robots' IR counts from it, then (at their period) the
        controllers' step."""
        if self._watcher is not None:
            self._watcher(self.sensed, self.ticks)
        self._hand_out_ir()
        if self.controllers is not None and self.ticks % self.ticks_per_control == 0:
            for robot, controller in zip(self.robots, self.controllers):
                controller.step(robot, self.time)

    def _hand_out_ir(self) -> None:
        for robot, counts in zip(self.robots, self.ir.read(self.sensed).tolist()):
            robot.set_proximity(counts)

    def _step_physics(self, in_one_call: bool = False) -> None:
        """The physics steps of one tick.

        Nothing reads MuJoCo's sensors (the joints') between ticks, so by default they are computed on the
        last step only, in a second call (a little under 1 % fewer instructions; benchmarks/README.md).
        ``in_one_call`` steps the whole tick in one call, sensors on: the Python between two calls needs the
        GIL, which the second thread may be holding. The dynamics do not depend on the sensors, so the
        trajectory is the same either way.
        """
        if in_one_call or self.steps_per_tick == 1:
            mujoco.mj_step(self.model, self.data, nstep=self.steps_per_tick)
            return
        opt = self.model.opt
        flags = opt.disableflags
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


def _controllers_period(controllers) -> float:
    periods = {getattr(c, "control_period", SENSING_PERIOD) for c in controllers or ()}
    if len(periods) > 1:
        raise ValueError(f"the controllers ask for different control periods ({sorted(periods)})")
    return periods.pop() if periods else SENSING_PERIOD


def _whole_ratio(period: float, unit: float, what: str, of: str) -> int:
    ratio = period / unit
    n = int(round(ratio))
    if n < 1 or not math.isclose(ratio, n, rel_tol=1e-6):
        raise ValueError(f"the {what} ({period:g} s) must be a whole multiple of the {of} ({unit:g} s)")
    return n
