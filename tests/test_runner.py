"""The runner: resuming after an interruption, isolating a failing run, and the Ray backend."""

import json

import pytest

import experiments.runner as runner
from experiments.errors import UserError
from experiments.experiment import Experiment
from experiments.records import RunFolder
from experiments.runs import configuration_3d

TINY = Experiment(robots=2, seeds=5, arena=0.4, duration=8, replications=3, seed=5)
TABLES = ("timeseries.csv", "encounters.csv", "occupancy.csv")


def run_into(out, experiment=TINY, **options):
    return runner.run([configuration_3d(experiment, out)], progress=False, **options)


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    out = tmp_path_factory.mktemp("whole")
    outcome = run_into(out, jobs=1)
    assert outcome.ran == 3 and not outcome.failed
    return out


def stop_at(replication, error):
    real = runner.execute

    def execute(task, *args, **kwargs):
        if task.key == replication:
            raise error
        return real(task, *args, **kwargs)

    return execute


def test_an_interrupted_run_resumes_and_gives_the_same_files(uninterrupted, tmp_path, monkeypatch):
    monkeypatch.setattr(runner, "execute", stop_at(1, KeyboardInterrupt()))
    outcome = run_into(tmp_path, jobs=1)
    assert outcome.interrupted
    folder = RunFolder(tmp_path)
    assert folder.done_replications() == [0]
    assert folder.metadata()["status"] == "interrupted"
    monkeypatch.undo()
    outcome = run_into(tmp_path, jobs=1)
    assert outcome.ran == 2 and outcome.skipped == 1
    assert folder.metadata()["status"] == "finished"
    for name in TABLES:
        assert (tmp_path / name).read_bytes() == (uninterrupted / name).read_bytes(), name
    again = run_into(tmp_path, jobs=1)  # nothing left to do
    assert again.ran == 0 and again.skipped == 3 and not again.repaired


def test_a_failing_run_is_reported_and_the_others_go_on(uninterrupted, tmp_path, monkeypatch):
    monkeypatch.setattr(runner, "execute", stop_at(1, ValueError("the world fell apart")))
    outcome = run_into(tmp_path, jobs=1)
    assert len(outcome.failed) == 1
    message = outcome.failed[0]
    assert "replication 1" in message and "seed 5" in message and "the world fell apart" in message
    folder = RunFolder(tmp_path)
    assert folder.done_replications() == [0, 2]
    meta = folder.metadata()
    assert meta["status"] == "failed" and meta["failures"] == [message]
    monkeypatch.undo()
    run_into(tmp_path, jobs=1)  # the failed one runs again, and the files come out whole
    for name in TABLES:
        assert (tmp_path / name).read_bytes() == (uninterrupted / name).read_bytes(), name


def test_a_folder_of_another_experiment_is_refused(uninterrupted):
    other = Experiment(robots=2, seeds=5, arena=0.4, duration=8, replications=3, seed=6)
    with pytest.raises(UserError, match="seed differ"):
        run_into(uninterrupted, other)


def test_local_processes_give_the_same_files(uninterrupted, tmp_path):
    run_into(tmp_path, jobs=2)
    for name in TABLES:
        assert (tmp_path / name).read_bytes() == (uninterrupted / name).read_bytes(), name


def test_the_ray_backend_runs_a_tiny_sweep_on_a_local_ray(uninterrupted, tmp_path):
    pytest.importorskip("ray")
    from experiments.runner.macro import ModelSizes
    from experiments.runs import run_pfsm

    outcome = run_into(tmp_path / "3d", backend="ray", jobs=2)
    assert outcome.ran == 3 and not outcome.failed
    for name in TABLES:
        assert (tmp_path / "3d" / name).read_bytes() == (uninterrupted / name).read_bytes(), name
    sizes = ModelSizes(robot_radius=0.0275, seed_radius=0.008, detection_range=0.024, robot_reach=0.1255)
    run_pfsm(TINY, tmp_path / "ray", sizes=sizes, backend="ray", jobs=2, progress=False)
    run_pfsm(TINY, tmp_path / "local", sizes=sizes, progress=False)
    assert (tmp_path / "ray" / "timeseries.csv").read_bytes() == (tmp_path / "local" / "timeseries.csv").read_bytes()
    assert json.loads((tmp_path / "ray" / "run.json").read_text())["backend"] == "ray"


def test_a_worker_takes_a_second_thread_once_the_other_tasks_leave_it_a_core(monkeypatch):
    import multiprocessing
    import os

    from experiments.runner import backends
    from mjsim.simulation import ThreadChoice

    running = multiprocessing.get_context("spawn").Value("i", 1)  # another task runs
    seen = {}

    def execute(task, progress, threaded, threads):
        choice = seen["choice"] = threaded
        seen["running"] = running.value
        seen["while both run"] = choice.threaded
        running.value -= 1  # the other one finished
        for _ in range(ThreadChoice.ASK_EVERY):
            choice.ticked(1.0)
        seen["once alone"] = choice.threaded
        return "result"

    monkeypatch.setattr(runner, "execute", execute)
    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    monkeypatch.setattr(backends._Worker, "running", running)
    assert backends._guarded(None, 7) == ("result", None)
    assert isinstance(seen["choice"], ThreadChoice)
    assert seen["running"] == 2
    assert seen["while both run"] is False and seen["once alone"] is True
    assert running.value == 0  # the task counted itself out
