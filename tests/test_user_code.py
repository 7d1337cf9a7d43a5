"""A user's own controller, measure and arguments, from files outside the project, through every command."""

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from experiments.errors import UserError
from experiments.experiment import Experiment, ExperimentError
from experiments.records import RunFolder, read_poses

CONTROLLER = '''
import numpy as np

class Spinner:
    """No behaviour, no decisions: only step, and reset."""

    resets = 0

    def __init__(self, rng, speed=6, turn_chance=0.02):
        self.rng, self.speed, self.turn_chance = rng, speed, turn_chance

    def reset(self):
        type(self).resets += 1
        self.turning = 0

    def step(self, robot, time):
        if self.turning > 0:
            self.turning -= 1
            robot.set_speed(-self.speed, self.speed)
        elif max(robot.proximity()[:6]) > 200 or self.rng.random() < self.turn_chance:
            self.turning = 15
        else:
            robot.set_speed(self.speed, self.speed)


class Slow(Spinner):
    control_period = 0.1


def spread(truth):
    xy = truth.robot_poses[:, :2]
    return {"robot_spread_m": float(np.linalg.norm(xy - xy.mean(axis=0), axis=1).mean()),
            "seeds_carried": int(truth.seed_carried.sum())}


def no_mapping(truth):
    return 3.0


def fails(truth):
    if truth.time > 2:
        raise ZeroDivisionError("no")
    return {"x": 1.0}
'''


def khepera(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "experiments.cli", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=300)


def assert_one_sentence(result, status=None):
    assert result.returncode != 0 if status is None else result.returncode == status, result.stderr
    assert "Traceback" not in result.stderr
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) >= 1 and lines[-1].startswith("khepera: ") and lines[-1].endswith("."), result.stderr
    return lines[-1]


@pytest.fixture(scope="module")
def user_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("user")
    (folder / "lab").mkdir()
    (folder / "lab" / "spin.py").write_text(CONTROLLER)
    (folder / "lab" / "exp.toml").write_text(textwrap.dedent("""
        robots = 2
        seeds = 6
        arena = 0.5
        duration = 12
        replications = 2
        seed = 3
        measure = "spin.py:spread"
        [controller]
        class = "spin.py:Spinner"
        speed = 8
    """))
    return folder


@pytest.fixture(scope="module")
def user_run(user_folder):
    out = user_folder / "out"
    result = khepera("run", str(user_folder / "lab" / "exp.toml"), "--out", str(out), cwd=user_folder)
    assert result.returncode == 0, result.stderr
    return out


def test_a_controller_of_ones_own_writes_every_file_of_a_run(user_run, user_folder):
    meta = json.loads((user_run / "run.json").read_text())
    assert meta["status"] == "finished"
    assert meta["controller"] == {"class": f"{user_folder / 'lab' / 'spin.py'}:Spinner", "arguments": {"speed": 8}}
    assert meta["encounters_from"] == "pick-ups and drops" and meta["behaviour_share"] == [{}, {}]
    spin = str(user_folder / "lab" / "spin.py")
    assert meta["experiment"]["sources"][spin] and meta["experiment"]["measure"] == f"{spin}:spread"
    header = (user_run / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert header[-2:] == ["robot_spread_m", "seeds_carried"]
    table = RunFolder(user_run).table("timeseries.csv")
    assert len(table["time_s"]) == 2 * 13 and np.all(table["robot_spread_m"] > 0)
    for name in ("encounters.csv", "occupancy.csv", "mean_cluster_size.png", "start.png", "end_photo.png"):
        assert (user_run / name).exists(), name
    poses = read_poses(user_run / "replications/1/poses.npz", robots=2)
    assert poses.names == () and (poses.behaviour == -1).all()


def test_its_folder_renders_and_measures(user_run):
    result = khepera("render", str(user_run), "--video", "--speed", "4", "--fps", "10")
    assert result.returncode == 0, result.stderr
    assert (user_run / "render" / "video_r0.mp4").stat().st_size > 10000
    result = khepera("measure", str(user_run), "--from-images", "--every", "4")
    assert result.returncode == 0, result.stderr
    assert json.loads((user_run / "vision.json").read_text())["moments"] == 2 * 4


def test_rings_say_only_what_the_controller_tells(user_run):
    from experiments.pictures import RunRecord

    record = RunRecord.open(user_run)
    assert [name for name, _, _ in record.legend.entries] == ["not carrying", "carrying"]
    assert record.activities(5.0) == [0, 0]


def test_a_controller_by_module_from_the_current_folder_with_arguments_on_the_command_line(user_folder):
    out = user_folder / "module_run"
    result = khepera("run", "--controller", "spin:Spinner", "--controller-arg", "speed=5", "--controller-arg",
                     "turn_chance=0.1", "--robots", "1", "--seeds", "2", "--duration", "3", "--out", str(out),
                     cwd=user_folder / "lab")
    assert result.returncode == 0, result.stderr
    meta = json.loads((out / "run.json").read_text())
    assert meta["controller"] == {"class": "spin:Spinner", "arguments": {"speed": 5, "turn_chance": 0.1}}


@pytest.mark.parametrize("spec, says", [
    ("nosuchmodule:X", "no module 'nosuchmodule'"),
    ("nosuch.py:X", "no controller file"),
    ("spin.py:Nope", "defines no 'Nope'"),
    ("spin.py:spread", "a function, not a class"),
    ("json:JSONDecoder", "no step(robot, time) method"),
    ("spin.py", "names no code"),
    ("broken.py:X", "fails when run, line 2"),
])
def test_bad_controllers_get_one_sentence(user_folder, spec, says):
    (user_folder / "lab" / "broken.py").write_text("import math\nraise RuntimeError('boom')\n")
    line = assert_one_sentence(khepera("run", "--controller", spec, "--duration", "2", "--out",
                                       str(user_folder / "bad"), cwd=user_folder / "lab"), status=2)
    assert says in line, line


@pytest.mark.parametrize("args, says", [
    (["--controller", "spin.py:Spinner", "--controller-arg", "wobble=3"], "unexpected keyword argument 'wobble'"),
    (["--controller-arg", "wobble=3"], "Unknown controller parameter 'wobble'"),
    (["--controller-arg", "search_speed=fast"], "must be like 10"),
    (["--controller-arg", "nothing"], "KEY=VALUE"),
    (["--measure", "spin.py:nowhere"], "defines no 'nowhere'"),
    (["--measure", "spin.py:Spinner", "--controller", "spin.py:Slow"], None),  # a class is callable: ok here
])
def test_bad_arguments_and_measures_get_one_sentence(user_folder, args, says):
    result = khepera("run", *args, "--robots", "1", "--seeds", "1", "--duration", "1", "--out",
                     str(user_folder / f"bad_{abs(hash(tuple(args)))}"), cwd=user_folder / "lab")
    if says is None:
        assert "Traceback" not in result.stderr
        return
    assert says in assert_one_sentence(result, status=2)


@pytest.mark.parametrize("measure, says", [("no_mapping", "not a mapping"), ("fails", "failed at 3 s (ZeroDivisionError: no)")])
def test_a_failing_measure_fails_its_replication_with_one_sentence(user_folder, measure, says):
    result = khepera("run", "--controller", "spin.py:Spinner", "--measure", f"spin.py:{measure}", "--robots", "1",
                     "--seeds", "1", "--duration", "4", "--out", str(user_folder / f"measure_{measure}"),
                     cwd=user_folder / "lab")
    assert result.returncode == 1 and says in result.stderr and "Traceback" not in result.stderr, result.stderr


def test_reset_is_called_per_replication_and_the_control_period_is_the_controllers(user_folder, monkeypatch):
    from experiments import loading
    from experiments.runner.replication import run_replication

    monkeypatch.chdir(user_folder / "lab")
    experiment = Experiment(robots=2, seeds=2, arena=0.5, duration=2, replications=2,
                            controller={"class": "spin.py:Slow"}).validated()
    cls = loading.controller_class(experiment.controller_class, experiment.texts())
    before = cls.resets
    first = run_replication(experiment, 0)
    assert cls.resets == before + 2  # one per robot, at the start of the replication
    again = run_replication(experiment, 0)
    assert first.rows == again.rows and first.poses[-1].tolist() == again.poses[-1].tolist()
    assert run_replication(experiment, 1).poses[-1].tolist() != first.poses[-1].tolist()
    with pytest.raises(ExperimentError, match="control_period"):
        (user_folder / "lab" / "odd.py").write_text(CONTROLLER + "\nclass Odd(Spinner):\n    control_period = 0.03\n")
        Experiment(controller={"class": "odd.py:Odd"}).validated()


def test_a_changed_controller_file_is_another_experiment(user_folder, tmp_path):
    lab = tmp_path / "lab"
    lab.mkdir()
    (lab / "spin.py").write_text(CONTROLLER)
    experiment = Experiment(robots=1, seeds=1, arena=0.4, duration=2, controller={"class": str(lab / "spin.py") + ":Spinner"})
    from experiments.runs import run_3d

    run_3d(experiment, tmp_path / "out", progress=False, pictures=False)
    (lab / "spin.py").write_text(CONTROLLER.replace("turning = 15", "turning = 16"))
    with pytest.raises(UserError, match="sources differ"):
        run_3d(experiment, tmp_path / "out", progress=False, pictures=False)


def test_a_module_in_the_current_folder_loads_by_its_name_and_leaves_the_search_path_alone(tmp_path, monkeypatch):
    from experiments import loading

    (tmp_path / "my_lab_walker.py").write_text("class Walker:\n    pass\n")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", str(tmp_path))])
    before = list(sys.path)
    assert loading.load("my_lab_walker:Walker").__name__ == "Walker"
    assert sys.path == before
    with pytest.raises(loading.LoadError, match="no module 'no_such_lab_module'"):
        loading.load("no_such_lab_module:Walker")


def test_the_command_works_from_a_folder_that_holds_folders_named_like_the_projects_packages(tmp_path):
    """A reproduction's output folder holds ``pfsm/``: run from there, the command must not import it."""
    from pathlib import Path

    for name in ("pfsm", "experiments", "mjsim", "controllers"):
        (tmp_path / name).mkdir()
    command = Path(sys.executable).parent / "khepera"
    if not command.exists():
        pytest.skip("the khepera console script is not installed beside this interpreter")
    result = subprocess.run([str(command), "pfsm", "--duration", "60", "--replications", "2", "--out", "o"],
                            capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "o" / "timeseries.csv").exists()
