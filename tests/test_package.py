"""The package is whole: a wheel built from this checkout, installed into a fresh venv, runs every command from
an empty folder, with the model, the measured data and the paper's experiment files inside it."""

import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def fresh(wheel_venv):
    return wheel_venv


def run(fresh, *args):
    bin_dir, empty = fresh
    return subprocess.run([str(bin_dir / args[0]), *args[1:]], capture_output=True, text=True, cwd=empty,
                          timeout=600)


def test_the_installed_package_is_the_wheels_not_this_checkout(fresh):
    result = run(fresh, "python", "-c", "import mjsim, experiments, mjsim.assets as a; "
                                        "print(mjsim.__file__); print(a.ROBOT_XML); print(a.model_version())")
    assert result.returncode == 0, result.stderr
    module, robot, model = result.stdout.split()
    assert "site-packages" in module and not module.startswith(str(ROOT))
    assert robot.endswith("site-packages/mjsim/models/khepera.xml") and model != "unknown"
    version = run(fresh, "khepera", "--version")
    assert version.returncode == 0 and version.stdout.startswith("khepera 0.") and model in version.stdout


def test_every_command_runs_from_an_empty_folder(fresh):
    bin_dir, empty = fresh
    for args in (["run", "--robots", "1", "--seeds", "3", "--duration", "5", "--out", "run"],
                 ["pfsm", "--duration", "120", "--out", "pfsm"],
                 ["render", "run", "--time", "0", "--view", "top"],
                 ["export", "run", "--out", "export"],
                 ["calibrate", "ir", "--distances", "10:30:10", "--headings", "0", "--out", "ir"],
                 ["reproduce", "fig10", "--replications", "1", "--duration", "5", "--out", "reproduce"]):
        result = run(fresh, "khepera", *args)
        assert result.returncode == 0, (args, result.stderr)
        assert "Traceback" not in result.stderr
    import json

    meta = json.loads((empty / "run" / "run.json").read_text())
    assert meta["status"] == "finished" and meta["versions"]["khepera-mujoco"] and meta["versions"]["khepera_model"]
    assert (empty / "reproduce" / "report.md").exists() and (empty / "export" / "assets" / "wheel.stl").exists()
