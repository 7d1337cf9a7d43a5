"""The default ``khepera run`` against the physics of the same trajectory, timed in one run (the machine is
shared and noisy).

Runs replication 0 of an experiment (default: the reference setting) as ``khepera run`` does, IR, the
clustering controller, the encounter log and the records included, on one thread, on two, or as
``khepera run`` does on this machine (``--threads auto``: a second thread where it is faster). Beside it,
in turns, the physics alone of the same trajectory: after every ``TURN`` simulated seconds the run pauses
and that turn is replayed with physics alone (``mj_step`` from a copy of the state the turn started from,
with the commands applied at each tick), and the replay is checked to end in the run's state, bit for
bit. The pauses are left out of the run's time. So the machine's load, which drifts from one second to
the next, falls on both alike. Prints the wall time of each, their ratio, the real-time factors, and what
they make for the default run's 1200 s.

    python benchmarks/run_vs_physics.py [--seconds 240] [--robots 3 --seeds 20 --arena 0.8] [--threads one|two|auto]
"""

import argparse
import copy
import time

import mujoco
import numpy as np

from experiments.experiment import Experiment
from experiments.runner import replication
from mjsim.simulation import SENSING_PERIOD


THREADS = {"one": False, "two": True, "auto": "auto"}  # mjsim.Simulation's ``threaded``


def setting_parser(description: str, seconds: float | None = None) -> argparse.ArgumentParser:
    """A parser of the setting: ``--robots``, ``--seeds`` and ``--arena``, the reference setting's by default
    (``setting``), and, if ``seconds`` is given, of ``--seconds`` (simulated seconds timed, by default those)."""
    parser = argparse.ArgumentParser(description=description)
    if seconds is not None:
        parser.add_argument("--seconds", type=float, default=seconds, help="simulated seconds timed")
    parser.add_argument("--robots", type=int, default=3)
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--arena", type=float, default=0.8)
    return parser


def parse(parser: argparse.ArgumentParser) -> argparse.Namespace:
    """The command line parsed by ``parser`` (a ``setting_parser``); an error unless any ``--seconds`` > 0."""
    args = parser.parse_args()
    if not getattr(args, "seconds", 1.0) > 0:
        parser.error("--seconds must be positive")
    return args


def setting(args: argparse.Namespace, **more) -> Experiment:
    """The experiment of the parsed ``setting_parser``, with ``more`` of its fields."""
    return Experiment(robots=args.robots, seeds=args.seeds, arena=args.arena, **more)


def run_ticking(experiment: Experiment, threaded: bool | str, tick) -> tuple[float, float, object]:
    """Replication 0 as ``khepera run`` runs it, each tick made by ``tick(sim, real_tick)`` (which must call
    ``real_tick(sim)`` once): (the time it started, its wall time, its result with the world kept)."""
    real_tick = replication.Simulation.tick
    replication.Simulation.tick = lambda sim: tick(sim, real_tick)
    try:
        started = time.perf_counter()
        result = replication.run_replication(experiment, 0, keep_world=True, threaded=threaded)
        return started, time.perf_counter() - started, result
    finally:
        replication.Simulation.tick = real_tick


def run_full(experiment: Experiment, threaded: bool | str):
    """The replication as ``khepera run`` runs it: (wall time, result, start state, commands of each tick)."""
    recorded, starts = [], []

    def tick(sim, real_tick):
        if not starts:
            starts.append(copy.copy(sim.data))
        real_tick(sim)
        recorded.append(sim.data.ctrl.copy())

    _, wall, result = run_ticking(experiment, threaded, tick)
    return wall, result, starts[0], recorded


def replay(model, start, recorded, pool: int = 0, tick_times: list | None = None) -> tuple[float, np.ndarray]:
    """Physics alone from a copy of ``start`` with the recorded commands, on MuJoCo's own thread pool of
    ``pool`` workers if any (``mujoco.mju_threadpool``): (wall time, final qpos). ``tick_times``, if given,
    gets the wall time of each tick."""
    data = copy.copy(start)
    if pool:
        mujoco.mju_threadpool(data, pool)
    steps = int(round(SENSING_PERIOD / model.opt.timestep))
    flags = model.opt.disableflags
    started = time.perf_counter()
    for ctrl in recorded:  # as mjsim.Simulation steps a tick: MuJoCo's sensors on its last step only
        tick_started = time.perf_counter() if tick_times is not None else 0.0
        data.ctrl[:] = ctrl
        model.opt.disableflags = flags | int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
        mujoco.mj_step(model, data, nstep=steps - 1)
        model.opt.disableflags = flags
        mujoco.mj_step(model, data)
        if tick_times is not None:
            tick_times.append(time.perf_counter() - tick_started)
    return time.perf_counter() - started, data.qpos.copy()


TURN = 2.0  # simulated seconds run, then replayed, in each turn


class Turns:
    """The physics alone of a run's own trajectory, turn by turn: ``begin(data)`` as a turn starts,
    ``ticked(data)`` after each of its ticks, ``replay(model, data)`` as it ends. ``physics`` adds up the
    replays' wall time; ``same`` stays True while every replay ends in the run's state, bit for bit;
    ``tick_times``, if a list, gets the wall time of each tick replayed."""

    def __init__(self, tick_times: list | None = None):
        self.physics, self.same = 0.0, True
        self.tick_times = tick_times
        self._start, self._commands = None, []

    @property
    def open(self) -> bool:
        """Whether a turn has begun and not been replayed."""
        return self._start is not None

    @property
    def ticks(self) -> int:
        """The ticks of the turn so far."""
        return len(self._commands)

    def begin(self, data) -> None:
        self._start, self._commands = copy.copy(data), []

    def ticked(self, data) -> None:
        self._commands.append(data.ctrl.copy())  # applied at the tick's start, left there by it

    def replay(self, model, data) -> None:
        wall, qpos = replay(model, self._start, self._commands, tick_times=self.tick_times)
        self.physics += wall
        self.same &= bool(np.array_equal(qpos, data.qpos))
        self._start = None


def run_in_turns(experiment: Experiment, threaded: bool | str, turn: float = TURN,
                 turns: Turns | None = None) -> dict:
    """The replication as ``khepera run`` runs it, paused after every ``turn`` simulated seconds to replay
    that turn with physics alone (in ``turns``, a new ``Turns`` by default): the wall time of its set-up (the
    world built, the IR response fitted) and of its loop without the pauses, the replays' time, and whether
    every replay ended in the run's state."""
    per_turn = max(1, int(round(turn / SENSING_PERIOD)))
    turns = Turns() if turns is None else turns
    aside = 0.0  # the pauses' wall time
    first_tick = None

    def tick(sim, real_tick):
        nonlocal aside, first_tick
        paused = time.perf_counter()
        first_tick = first_tick or paused
        if not turns.open:
            turns.begin(sim.data)
        aside += time.perf_counter() - paused
        real_tick(sim)
        turns.ticked(sim.data)
        if turns.ticks == per_turn:
            paused = time.perf_counter()
            turns.replay(sim.model, sim.data)
            aside += time.perf_counter() - paused

    started, wall, result = run_ticking(experiment, threaded, tick)
    if turns.open:
        turns.replay(result.world.model, result.world.data)
    set_up = first_tick - started
    return {"set-up": set_up, "full": wall - set_up - aside, "physics": turns.physics, "same": turns.same}


def main():
    parser = setting_parser(__doc__.splitlines()[0], 240.0)
    parser.add_argument("--threads", choices=list(THREADS), default="one",
                        help="sense and decide on the physics' thread, on a second one, or where faster (default one)")
    args = parse(parser)
    threaded = THREADS[args.threads]
    experiment = setting(args, duration=args.seconds)
    run_full(Experiment(robots=1, seeds=1, duration=1), threaded)  # compiled code loaded once
    r = run_in_turns(experiment, threaded)
    full, physics = r["full"], r["physics"]
    scale = 1200.0 / args.seconds
    print(f"{args.robots} robots, {args.seeds} seeds, {args.arena} m, {args.seconds:g} simulated s in turns of "
          f"{TURN:g} s, threads: {args.threads}:")
    print(f"  khepera run's loop {full:6.2f} s: {args.seconds / full:6.1f}x real time, "
          f"{r['set-up'] + full * scale:5.1f} s for 1200 s with the set-up's {r['set-up']:.2f} s")
    print(f"  physics alone      {physics:6.2f} s: {args.seconds / physics:6.1f}x real time, "
          f"{physics * scale:5.1f} s for 1200 s")
    print(f"  cost ratio full/physics {full / physics:.2f}; same trajectory: {r['same']}")
    if not r["same"]:
        raise SystemExit("a replay diverged from the run")


if __name__ == "__main__":
    main()
