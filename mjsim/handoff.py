"""A second thread that takes one task a tick, handed over and back without waking a sleeping thread.

A task handed to a sleeping thread, and waited for, wakes a thread twice. On a virtual machine's cores a
wake-up can cost a good share of a tick (``benchmarks/second_thread.py`` times it; benchmarks/README.md has
the figures). So each side here waits for the other by polling a counter in compiled code that has let go of Python's
GIL, yielding the core at every poll, for up to ``SPIN_SECONDS``; only then does it sleep, to be woken the
slow way. A thread that asks for the GIL while the other holds it sleeps too, so the worker counts a task
done from compiled code, after letting go of the GIL, and once handed a task waits ``GRACE_SECONDS`` for
the caller to let go of it in the call that follows (the physics' step). The counters are read without the
GIL; what the task reads and writes passes between the threads through the GIL's hand-over, which orders
memory. POSIX only (``sched_yield``): ``available()`` says whether it works here.
"""

from __future__ import annotations

import ctypes
import threading
import time
import weakref
from typing import Callable

import numba
import numpy as np
from numba import types

SPIN_SECONDS = 0.002  # how long a side polls before it sleeps: more than a tick at 10 robots
GRACE_SECONDS = 20e-6  # how long the worker waits, once handed a task, for the caller to let go of the GIL
SLEEP_CHECK_SECONDS = 0.001  # how often a sleeping caller looks at the count of tasks done

_sched_yield = types.ExternalFunction("sched_yield", types.int32())
_HANDED, _DONE = 0, 1  # the counters: tasks handed over, tasks done


@numba.njit(nogil=True, cache=True)
def _poll(counts, which, value, polls, then):
    """Whether ``counts[which]`` reached ``value`` within ``polls`` polls; if it did, ``then`` polls more (the
    call in the loop keeps the load in it)."""
    for _ in range(polls):
        if counts[which] >= value:
            for _ in range(then):
                _sched_yield()
            return True
        _sched_yield()
    return False


@numba.njit(nogil=True, cache=True)
def _count_and_poll(counts, counted, which, value, polls, then):
    """``_poll`` after counting one more in ``counts[counted]``, with the GIL let go first."""
    counts[counted] += 1
    return _poll(counts, which, value, polls, then)


def _seconds_a_poll() -> float:
    """About how long a poll takes on this machine now."""
    counts = np.zeros(2, np.int64)
    _count_and_poll(counts, _DONE, _HANDED, 1, 1, 0)  # both compiled (or loaded from the cache) before the
    _poll(counts, _HANDED, 1, 1, 0)  # timing and the first task
    polls = 1000
    started = time.perf_counter()
    _poll(counts, _HANDED, 1, polls, 0)
    return max(time.perf_counter() - started, 1e-9) / polls


def available() -> bool:
    """Whether the hand-off works on this machine: its compiled polls call the C library's ``sched_yield``
    (asked of the process's own symbols first, since compiled code that calls a missing one ends the process)."""
    try:
        ctypes.CDLL(None).sched_yield
    except (AttributeError, OSError, TypeError):  # no such symbol, or no C library to ask (Windows)
        return False
    return True


class _Shared:
    """What the caller and the worker thread share; it holds nothing of the task's owner."""

    def __init__(self, spin_seconds: float, grace_seconds: float):
        self.counts = np.zeros(2, np.int64)
        a_poll = _seconds_a_poll()
        self.polls = max(1, int(spin_seconds / a_poll))
        self.grace = int(grace_seconds / a_poll)
        self.asleep = [False, False]  # by counter: whether the side waiting on it sleeps
        self.wake = [threading.Event(), threading.Event()]
        self.error: BaseException | None = None
        self.closed = False

    def count(self, which: int) -> None:
        self.counts[which] += 1
        if self.asleep[which]:
            self.wake[which].set()

    def sleep_until(self, which: int, value: int) -> None:
        # The worker may count a task done from compiled code just as the caller falls asleep, with no one
        # to wake it: so the caller looks again now and then. The caller hands tasks over in Python only.
        timeout = SLEEP_CHECK_SECONDS if which == _DONE else None
        self.asleep[which] = True
        while self.counts[which] < value:
            self.wake[which].wait(timeout)
            self.wake[which].clear()
        self.asleep[which] = False

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            self.count(_HANDED)


def _work(shared: _Shared, task: weakref.WeakMethod) -> None:
    counts, done = shared.counts, 0
    while True:
        if done and not shared.asleep[_DONE]:  # the caller polls: count the task done without the GIL
            handed = _count_and_poll(counts, _DONE, _HANDED, done + 1, shared.polls, shared.grace)
        else:
            if done:
                shared.count(_DONE)
            handed = _poll(counts, _HANDED, done + 1, shared.polls, shared.grace)
        if not handed:
            shared.sleep_until(_HANDED, done + 1)
        run = task()
        if shared.closed or run is None:
            return
        try:
            run()
        except BaseException as error:  # re-raised by ``HandOff.finish`` on the caller's thread
            shared.error = error
        del run  # the worker holds no reference to the task's owner between tasks
        done += 1


class HandOff:
    """Runs the bound method ``task`` on a second thread each time ``start`` is called, while the caller goes
    on; ``finish`` waits for it and raises what it raised. Call ``start`` and ``finish`` in turn, from one
    thread. The worker keeps only a weak reference to the task's owner, and ends when the owner or this
    object is collected, or at ``close``.
    """

    def __init__(self, task: Callable[[], None], spin_seconds: float = SPIN_SECONDS,
                 grace_seconds: float = GRACE_SECONDS):
        self._shared = _Shared(spin_seconds, grace_seconds)
        self._started = 0
        self._thread = threading.Thread(target=_work, args=(self._shared, weakref.WeakMethod(task)),
                                        name="sensing", daemon=True)
        self._thread.start()
        weakref.finalize(self, self._shared.close)
        weakref.finalize(task.__self__, self._shared.close)

    def start(self) -> None:
        """Hand the task over."""
        if self._shared.closed:
            raise RuntimeError("the hand-off is closed")
        self._started += 1
        self._shared.count(_HANDED)

    def finish(self) -> None:
        """Wait until the task handed over is done; raise what it raised."""
        shared = self._shared
        # Mostly the task is done by now. Seen from Python, that costs no compiled call, whose GIL taken
        # back was half of a tick's wait here: the worker counts a task done after it last let go of the
        # GIL, which this thread then took, so what the task wrote is seen here too.
        if shared.counts[_DONE] < self._started and not _poll(shared.counts, _DONE, self._started, shared.polls, 0):
            shared.sleep_until(_DONE, self._started)
        if shared.error is not None:
            error, shared.error = shared.error, None
            raise error

    def close(self) -> None:
        """End the worker thread."""
        self._shared.close()
        if self._thread is not threading.current_thread():
            self._thread.join()
