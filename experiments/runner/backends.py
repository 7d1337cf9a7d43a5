"""Where tasks run: ``local`` processes (or the calling process for one job), or a Ray cluster.

Both call ``advance(task, seconds)`` as simulated seconds pass and ``finished(task, result, error,
reported)`` once per task, in the calling process, with ``error`` a one-line description when the task
raised. A task's failure never stops the others.
"""

from __future__ import annotations

import functools
import multiprocessing
import os
import time
import traceback
from pathlib import Path

from experiments.errors import UserError

BACKENDS = ("local", "ray")
PROGRESS_EVERY = 10.0  # simulated seconds between progress reports from a Ray task


def workers(backend: str, jobs: int | None, tasks: int) -> int:
    """How many tasks run at once: ``jobs``, or one per core (local); Ray decides for itself."""
    if backend == "ray":
        return jobs or 0
    return max(1, min(tasks, jobs or os.cpu_count() or 1))


def second_thread(jobs: int = 1) -> bool | str:
    """How a replication among ``jobs`` running at once should use threads (``mjsim.Simulation``'s
    ``threaded``): "auto" (a second thread where it is faster) when each can have a second core, else one."""
    return "auto" if two_cores_each(jobs) else False


def two_cores_each(tasks: int) -> bool:
    """Whether ``tasks`` running at once on this machine could each have two cores."""
    return 2 * tasks <= (os.cpu_count() or 1)


def execute_all(backend: str, tasks, jobs: int, address: str | None, advance, finished,
                ship_code: bool = False) -> None:
    if backend == "ray":
        _ray(tasks, address, jobs, advance, finished, ship_code)
    elif jobs == 1:
        _in_process(tasks, advance, finished)
    else:
        _processes(tasks, jobs, advance, finished)


def _describe(error: BaseException) -> str:
    return f"{type(error).__name__}: {error}".strip()


def _in_process(tasks, advance, finished) -> None:
    from experiments import runner
    for task in tasks:
        reported = [0.0]

        def progress(seconds, task=task):
            reported[0] += seconds
            advance(task, seconds)

        try:
            result = runner.execute(task, progress, threaded=second_thread(1))
        except KeyboardInterrupt:
            raise
        except Exception as error:  # a failing task is reported, the others go on
            finished(task, None, _describe(error), reported[0])
            continue
        finished(task, result, None, reported[0])


class _Worker:
    """What a pool's worker process shares with the others: set once in each by ``_start_worker``."""

    progress = None  # a queue of (task key, simulated seconds) to the parent
    running = None  # a shared count of the tasks running now


def _start_worker(progress, running, parent: int) -> None:
    """A worker's initializer: it ends with its parent, leaves Ctrl-C to the parent (which stops the pool),
    and keeps the queue and the count it shares with the others."""
    import signal

    _end_with_parent(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _Worker.progress, _Worker.running = progress, running


def _end_with_parent(parent: int) -> None:
    """Have the kernel kill this process when its parent dies (Linux), so that no worker outlives a
    ``kill -9`` of the run."""
    import ctypes
    import signal

    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG
    except (AttributeError, OSError):  # not Linux: the pool's own pipes end it with its next task
        return
    if os.getppid() != parent:  # the parent died before the call
        os._exit(1)


def _guarded(task, key):
    """Run a task in a worker process; failures come back as text, so that any error crosses over.

    A replication takes a second thread while every task running could have two cores
    (``two_cores_each``), asked as it goes: so the last of a run's replications do not run on
    one core beside idle ones.
    """
    from experiments import runner
    from mjsim.simulation import ThreadChoice

    running = _Worker.running
    with running.get_lock():
        running.value += 1
    try:
        threaded = ThreadChoice(spare_core=functools.partial(_two_cores_each, running))
        return runner.execute(task, lambda seconds: _Worker.progress.put((key, seconds)), threaded=threaded,
                              threads=1), None
    except Exception as error:
        return None, _describe(error) + "\n" + traceback.format_exc(limit=-3)
    finally:
        with running.get_lock():
            running.value -= 1


def _two_cores_each(running) -> bool:
    return two_cores_each(running.value)


def _processes(tasks, jobs: int, advance, finished) -> None:
    context = multiprocessing.get_context("spawn")
    queue, running = context.SimpleQueue(), context.Value("i", 0)
    pool = context.Pool(jobs, initializer=_start_worker, initargs=(queue, running, os.getpid()))
    try:
        pending = {key: (task, pool.apply_async(_guarded, (task, key))) for key, task in enumerate(tasks)}
        reported = dict.fromkeys(pending, 0.0)

        def drain():
            while not queue.empty():
                key, seconds = queue.get()
                reported[key] += seconds
                advance(tasks[key], seconds)

        while pending:
            drain()
            for key in [k for k, (_, job) in pending.items() if job.ready()]:
                task, job = pending.pop(key)
                drain()
                try:
                    result, error = job.get()
                except Exception as crash:  # the worker itself died
                    result, error = None, _describe(crash)
                finished(task, result, error.splitlines()[0] if error else None, reported[key])
            time.sleep(0.05)
        pool.close()
    finally:
        pool.terminate()
        pool.join()


def checkout() -> Path:
    """The checkout this package runs from, which ``ship_code`` sends to a Ray cluster's workers.

    Raises:
      UserError: where the package is installed from a wheel (install it on the workers instead).
    """
    root = Path(__file__).resolve().parents[2]
    if not ((root / "pyproject.toml").is_file() and (root / "models" / "khepera.xml").is_file()):
        raise UserError("--ship-code sends a checkout to the workers, and this package is installed, not run from "
                        "one: install the same wheel on the workers instead")
    return root


#: What ``ship_code`` leaves out of the checkout it sends: the venv, run folders, git, the committed report.
SHIP_EXCLUDES = [".venv/", ".git/", "out/", "dist/", "build/", "experiments/paper/report/", "**/__pycache__/",
                 "*.mp4", "*.egg-info/", ".pytest_cache/"]


def _ray(tasks, address: str | None, jobs: int, advance, finished, ship_code: bool = False) -> None:
    """The tasks on a Ray cluster (``address``; None: one started here). The workers need this package: on
    their machines already (the same wheel), or, with ``ship_code``, this checkout sent to them through Ray's
    runtime environment (its ``working_dir``; the packages it depends on must be installed there)."""
    try:
        import ray
    except ImportError:
        raise UserError("The Ray backend needs Ray: pip install 'khepera-mujoco[ray]'")
    started_here = not ray.is_initialized()
    runtime_env = {"working_dir": str(checkout()), "excludes": SHIP_EXCLUDES} if ship_code else None
    if started_here:
        try:
            ray.init(address=address, include_dashboard=False, log_to_driver=False, runtime_env=runtime_env,
                     logging_level="ERROR", **({"num_cpus": jobs} if jobs and address is None else {}))
        except (ConnectionError, RuntimeError, ValueError) as error:
            raise UserError(f"Could not reach a Ray cluster at {address}: {error}" if address
                            else f"Could not start Ray here: {error}")
    try:
        _ray_run(ray, tasks, advance, finished)
    finally:
        if started_here:
            ray.shutdown()


def _ray_run(ray, tasks, advance, finished) -> None:
    @ray.remote
    class Progress:
        def __init__(self):
            self.seconds = {}

        def add(self, key, seconds):
            self.seconds[key] = self.seconds.get(key, 0.0) + seconds

        def take(self):
            seconds, self.seconds = self.seconds, {}
            return seconds

    @ray.remote(num_cpus=1, max_retries=0)
    def remote_task(task, key, progress):
        from experiments.runner.simulator import execute

        pending = [0.0]

        def report(seconds):
            pending[0] += seconds
            if pending[0] >= PROGRESS_EVERY:
                progress.add.remote(key, pending[0])
                pending[0] = 0.0

        try:
            return execute(task, report, threaded=False, threads=1), None
        except Exception as error:
            return None, _describe(error)

    progress = Progress.remote()
    refs = {remote_task.remote(task, key, progress): (key, task) for key, task in enumerate(tasks)}
    reported = {key: 0.0 for key in range(len(tasks))}

    def poll():
        for key, seconds in ray.get(progress.take.remote()).items():
            reported[key] += seconds
            advance(tasks[key], seconds)

    try:
        while refs:
            ready, _ = ray.wait(list(refs), num_returns=1, timeout=0.5)
            poll()
            for ref in ready:
                key, task = refs.pop(ref)
                try:
                    result, error = ray.get(ref)
                except Exception as crash:  # the worker died
                    result, error = None, _describe(crash).splitlines()[0]
                finished(task, result, error, reported[key])
    except KeyboardInterrupt:
        for ref in refs:
            ray.cancel(ref, force=True)
        raise
