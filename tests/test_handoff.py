"""The second thread's hand-off: each task runs once, beside the caller, errors come back, the thread ends."""

import gc
import threading

import pytest

from mjsim import handoff
from mjsim.handoff import HandOff


def test_it_works_on_this_machine():
    assert handoff.available()


class Counter:
    def __init__(self):
        self.runs = 0
        self.threads = set()

    def task(self):
        self.runs += 1
        self.threads.add(threading.get_ident())


@pytest.mark.parametrize("spin_seconds", [0.002, 0.0])  # polling, and sleeping at once
def test_each_task_runs_once_on_another_thread(spin_seconds):
    counter = Counter()
    hand_off = HandOff(counter.task, spin_seconds=spin_seconds)
    for n in range(1, 501):
        hand_off.start()
        hand_off.finish()
        assert counter.runs == n
    assert counter.threads and threading.get_ident() not in counter.threads
    hand_off.close()
    with pytest.raises(RuntimeError):
        hand_off.start()


def test_the_caller_goes_on_while_the_task_runs():
    started, release = threading.Event(), threading.Event()

    class Waits:
        def task(self):
            started.set()
            release.wait(5)

    owner = Waits()
    hand_off = HandOff(owner.task)
    hand_off.start()
    assert started.wait(5), "the task runs before finish is called"
    release.set()
    hand_off.finish()
    hand_off.close()


def test_an_error_in_the_task_is_raised_by_finish_and_the_next_task_runs():
    class Fails:
        def __init__(self):
            self.calls = 0

        def task(self):
            self.calls += 1
            if self.calls == 1:
                raise ValueError("first")

    owner = Fails()
    hand_off = HandOff(owner.task)
    hand_off.start()
    with pytest.raises(ValueError, match="first"):
        hand_off.finish()
    hand_off.start()
    hand_off.finish()
    assert owner.calls == 2
    hand_off.close()


def test_the_thread_ends_when_the_task_owner_is_collected():
    counter = Counter()
    hand_off = HandOff(counter.task)
    hand_off.start()
    hand_off.finish()
    thread = hand_off._thread
    del counter, hand_off
    gc.collect()
    thread.join(5)
    assert not thread.is_alive()
