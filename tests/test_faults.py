"""A run folder is always whole or says why: interrupted at any stage, a run or a reproduction run again
ends with the files of an uninterrupted one; damaged files get one sentence; bad values are refused."""

import json
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
RUN = ["run", "--robots", "2", "--seeds", "5", "--arena", "0.4", "--duration", "6", "--replications", "2",
       "--seed", "4", "--jobs", "1"]
VOLATILE = {"wall_time_s", "replication_wall_time_s", "failures", "warnings"}


def khepera(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "experiments.cli", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=300)


def killed_at(stage, n, *args):
    return subprocess.run([sys.executable, str(HERE / "faults.py"), stage, str(n), *args], capture_output=True,
                          text=True, timeout=300)


def one_sentence(result, status=2) -> str:
    assert result.returncode == status, (result.returncode, result.stdout, result.stderr)
    assert "Traceback" not in result.stderr, result.stderr
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("khepera: ") and lines[0].endswith("."), result.stderr
    return lines[0]


def files(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def stable(meta: dict) -> dict:
    return {k: v for k, v in meta.items() if k not in VOLATILE}


def assert_same_folder(folder: Path, whole: Path) -> None:
    mine, theirs = files(folder), files(whole)
    assert sorted(mine) == sorted(theirs), sorted(set(mine) ^ set(theirs))
    for name, content in theirs.items():
        if name.endswith(".json"):
            assert stable(json.loads(mine[name])) == stable(json.loads(content)), name
        else:
            assert mine[name] == content, name


@pytest.fixture(scope="module")
def whole(tmp_path_factory):
    out = tmp_path_factory.mktemp("whole") / "run"
    result = khepera(*RUN, "--out", str(out))
    assert result.returncode == 0, result.stderr
    return out


@pytest.mark.parametrize("stage, n", [("stored", 1), ("stored", 2), ("marker", 2), ("table", 4), ("figure", 1),
                                      ("picture", 2), ("finished", 1), ("half-written", 3)])
def test_a_run_killed_at_any_stage_is_made_whole_by_running_it_again(whole, tmp_path, stage, n):
    out = tmp_path / "run"
    killed = killed_at(stage, n, *RUN, "--out", str(out))
    assert killed.returncode == -signal.SIGKILL, (stage, killed.stderr)
    again = khepera(*RUN, "--out", str(out))
    assert again.returncode == 0, again.stderr
    assert_same_folder(out, whole)
    assert json.loads((out / "run.json").read_text())["status"] == "finished"
    assert khepera(*RUN, "--out", str(out)).stdout.startswith("All 2 replication(s) of this experiment are already")


def test_a_reproduction_killed_is_made_whole_by_running_it_again(tmp_path):
    args = ["reproduce", "fig10", "--replications", "2", "--duration", "10", "--jobs", "1"]
    uninterrupted = khepera(*args, "--out", str(tmp_path / "whole"))
    assert uninterrupted.returncode == 0, uninterrupted.stderr
    for stage, n in (("stored", 5), ("figure", 3), ("report", 1)):
        out = tmp_path / stage
        assert killed_at(stage, n, *args, "--out", str(out)).returncode == -signal.SIGKILL, stage
        again = khepera(*args, "--out", str(out))
        assert again.returncode == 0, again.stderr
        mine, theirs = files(out), files(tmp_path / "whole")
        assert sorted(mine) == sorted(theirs), (stage, sorted(set(mine) ^ set(theirs)))

        def text(content: bytes, folder: Path) -> str:
            return content.decode().replace(str(folder), "OUT")

        for name, content in theirs.items():
            if name.endswith(".json"):
                assert stable(json.loads(text(mine[name], out))) == \
                       stable(json.loads(text(content, tmp_path / "whole"))), (stage, name)
            elif name == "report.md":  # but for the minutes it took
                assert [line for line in text(mine[name], out).splitlines() if "minutes" not in line] == \
                       [line for line in text(content, tmp_path / "whole").splitlines() if "minutes" not in line]
            else:
                assert mine[name] == content, (stage, name)


@pytest.fixture
def copy_of(whole, tmp_path):
    import shutil

    def make():
        out = tmp_path / "copy" / whole.name  # the same name: run.json records it
        shutil.copytree(whole, out)
        return out
    return make


@pytest.mark.parametrize("name, damage", [
    ("replications/1/poses.npz", lambda p: p.write_bytes(p.read_bytes()[:200])),
    ("replications/0/timeseries.csv", lambda p: p.write_text(p.read_text()[:40])),
    ("replications/1/encounters.csv", lambda p: p.write_text("")),
    ("replications/0/replication.json", lambda p: p.write_text("{")),
    ("timeseries.csv", lambda p: p.unlink()),
    ("start.png", lambda p: p.write_bytes(b"\x89PNG")),
    ("run.json", lambda p: p.write_text('{"simulator": "3d", "experim')),
])
def test_a_damaged_file_in_a_folder_is_made_again(whole, copy_of, name, damage):
    out = copy_of()
    damage(out / name)
    again = khepera(*RUN, "--out", str(out))
    assert again.returncode == 0, again.stderr
    assert_same_folder(out, whole)


@pytest.mark.parametrize("command, name, damage, says", [
    ("render", "replications/0/poses.npz", lambda p: p.write_bytes(p.read_bytes()[:300]), "poses.npz is damaged"),
    ("render", "replications/0/poses.npz", lambda p: p.write_bytes(b""), "poses.npz is damaged"),
    ("measure", "replications/0/poses.npz", lambda p: p.write_bytes(b"not a zip at all"), "poses.npz is damaged"),
    ("render", "replications/0/timeseries.csv", lambda p: p.write_text(p.read_text()[:100]), "timeseries.csv is damaged"),
    ("measure", "replications/0/timeseries.csv", lambda p: p.write_text(""), "timeseries.csv is damaged: it is empty"),
    ("render", "run.json", lambda p: p.write_text(json.dumps({**json.loads(p.read_text()), "experiment": {
        **json.loads(p.read_text())["experiment"], "wheels": 3}})), "unknown key 'wheels'"),
    ("render", "run.json", lambda p: p.write_text(json.dumps({**json.loads(p.read_text()), "experiment": {
        **json.loads(p.read_text())["experiment"], "robots": None}})), "'robots' of the wrong kind"),
    ("measure", "run.json", lambda p: p.write_text(json.dumps({**json.loads(p.read_text()), "experiment": {
        **json.loads(p.read_text())["experiment"], "arena": "big"}})), "'arena' of the wrong kind"),
    ("calibrate", "encounters.csv", lambda p: p.write_text(p.read_text() + "0,1.0,0,0,1.5,took,3\n"),
     "(1.5)"),
    ("calibrate", "encounters.csv", lambda p: p.write_text(p.read_text() + "0,1.0,0,0,1,kept,3\n"),
     "'kept' in its column outcome"),
    ("calibrate", "encounters.csv", lambda p: p.write_text(p.read_text()[:30]), "encounters.csv is not a run's table"),
    ("calibrate", "occupancy.csv", lambda p: p.write_text(""), "occupancy.csv is damaged"),
    ("calibrate", "run.json", lambda p: p.write_text(p.read_text().replace('"finished"', '"running"')),
     "not a finished run"),
])
def test_a_damaged_file_read_gets_one_sentence_and_loses_nothing(copy_of, tmp_path, command, name, damage, says):
    out = copy_of()
    damage(out / name)
    before = files(out)
    args = {"render": ["render", str(out), "--out", str(tmp_path / "r")],
            "measure": ["measure", str(out), "--from-images", "--out", str(tmp_path / "m")],
            "calibrate": ["pfsm", "--calibrate-from", str(out), "--duration", "60", "--out", str(tmp_path / "p")]}
    assert says in one_sentence(khepera(*args[command]))
    assert files(out) == before
    assert not (tmp_path / "p" / "calibration.json").exists()


def test_a_stored_replication_of_another_experiment_is_refused(whole, copy_of):
    out = copy_of()
    (out / "run.json").unlink()
    result = khepera(*[a if a != "4" else "5" for a in RUN], "--out", str(out))
    assert "holds a replication of another experiment (seed" in one_sentence(result)


def test_calibrating_from_a_folder_checks_the_output_before_writing(tmp_path):
    from test_calibration import synthetic_record

    from experiments.experiment import Experiment
    from experiments.records import ENCOUNTER_COLUMNS, OCCUPANCY_COLUMNS, write_csv, write_json

    source = tmp_path / "run"  # a finished 3D run's records, with encounters enough to calibrate on
    source.mkdir()
    encounters, occupancy = synthetic_record(np.random.default_rng(3))
    write_json(source / "run.json", {"simulator": "3d", "experiment": Experiment(replications=5).to_dict(),
                                     "status": "finished", "replications_done": 5})
    write_csv(source / "encounters.csv", ENCOUNTER_COLUMNS, [[0, 1.0, 0, c, n, o, k] for c, n, o, k in encounters])
    write_csv(source / "occupancy.csv", OCCUPANCY_COLUMNS, [[0, c, k, f, s] for c, k, f, s in occupancy])
    other = tmp_path / "other"
    assert khepera("pfsm", "--duration", "60", "--out", str(other)).returncode == 0
    before = files(other)
    result = khepera("pfsm", "--calibrate-from", str(source), "--duration", "60", "--out", str(other))
    assert "holds the records of another" in one_sentence(result)
    assert files(other) == before  # its calibration.json not written
    assert "another folder than the 3D run" in one_sentence(
        khepera("pfsm", "--calibrate-from", str(source), "--out", str(source)))
    calibrated = khepera("pfsm", "--calibrate-from", str(source), "--duration", "60", "--out", str(tmp_path / "p"))
    assert calibrated.returncode == 0 and (tmp_path / "p" / "calibration.json").exists(), calibrated.stderr


@pytest.mark.parametrize("args, says", [
    (["pfsm", "--seeds", "5000"], "no room left in the arena for seed"),
    (["pfsm", "--arena", "0.01"], "smaller than a robot needs"),
    (["pfsm", "--calibrate-from", "WHOLE", "--min-count", "-5"], "at least 1"),
    (["measure", "WHOLE", "--from-images", "--every", "1e-300"], "--every must be at least"),
    (["calibrate", "ir", "--distances", "nan"], "is not a range"),
    (["calibrate", "ir", "--seed", "-1"], "must be 0 or more"),
    (["calibrate", "discrimination", "--seed", "-1"], "must be 0 or more"),
    (["run", "EXPERIMENT:timestep = 1e-9"], "'timestep' must be at least"),
    (["run", "EXPERIMENT:timestep = 0.0003"], "'timestep' must divide"),
    (["run", "EXPERIMENT:robots = 3\n# caf\xe9"], "not UTF-8"),
])
def test_bad_values_are_refused_in_one_sentence(whole, tmp_path, args, says):
    expanded = []
    for a in args:
        if a == "WHOLE":
            a = str(whole)
        elif a.startswith("EXPERIMENT:"):
            path = tmp_path / "experiment.toml"
            path.write_bytes(a[len("EXPERIMENT:"):].encode("latin-1"))
            a = str(path)
        expanded.append(a)
    assert says in one_sentence(khepera(*expanded, "--out", str(tmp_path / "out")))


def test_rendering_that_cannot_work_leaves_whole_records_and_fails_where_pictures_were_asked_for(tmp_path):
    import os

    env = {**os.environ, "MUJOCO_GL": "glx", "DISPLAY": ""}

    def run(*args):
        return subprocess.run([sys.executable, "-m", "experiments.cli", *args], capture_output=True, text=True,
                              env=env, timeout=300)

    out = tmp_path / "run"
    result = run("run", "--robots", "1", "--seeds", "2", "--duration", "2", "--out", str(out))
    assert result.returncode == 0 and "no pictures: MUJOCO_GL=glx needs a display" in result.stderr, result.stderr
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"] == "finished" and meta["warnings"] and (out / "timeseries.csv").exists()
    assert "needs a display" in one_sentence(run("render", str(out)))
    video = run("run", "--robots", "1", "--seeds", "2", "--duration", "2", "--video", "--out", str(out))
    assert video.returncode == 2 and "video.mp4 is not" in video.stderr.splitlines()[-1]


def test_no_seeds_still_render(tmp_path):
    out = tmp_path / "run"
    assert khepera("run", "--seeds", "0", "--robots", "1", "--duration", "2", "--video", "--out",
                   str(out)).returncode == 0
    assert (out / "video.mp4").stat().st_size > 1000
    assert khepera("render", str(out), "--out", str(tmp_path / "r")).returncode == 0
    assert np.isnan(json.loads((out / "run.json").read_text())["final_mean_cluster_size"][0] or np.nan)


def _group_alive(pgid: int) -> bool:
    import os

    try:
        os.killpg(pgid, 0)
        return True
    except ProcessLookupError:
        return False


@pytest.mark.parametrize("how", [signal.SIGTERM, signal.SIGKILL, signal.SIGINT])
def test_a_stopped_run_stops_within_a_second_and_leaves_no_process_behind(tmp_path, how):
    import os
    import time

    out = tmp_path / "run"
    # a test run started in the background of a script has SIGINT ignored (POSIX), and a child inherits that:
    # the run stands for one started at a terminal, where Ctrl-C reaches it
    run = subprocess.Popen([sys.executable, "-m", "experiments.cli", "run", "--replications", "3", "--duration", "300",
                            "--jobs", "2", "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           text=True, start_new_session=True,
                           preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 60
        while not (out / "run.json").exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(2.0)  # the workers are simulating
        stopped = time.monotonic()
        os.kill(run.pid, how)
        run.wait(timeout=10)
        took = time.monotonic() - stopped
        deadline = time.monotonic() + 5
        while _group_alive(run.pid) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not _group_alive(run.pid), "a worker outlived the run"
    finally:
        if _group_alive(run.pid):
            os.killpg(run.pid, signal.SIGKILL)
    if how == signal.SIGKILL:
        return
    assert took < 1.0, took
    assert run.returncode == 130 and "Interrupted" in run.stderr.read()
    assert json.loads((out / "run.json").read_text())["status"] == "interrupted"
