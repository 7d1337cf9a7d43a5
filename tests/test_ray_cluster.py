"""Ray across machines: a local two-node cluster whose worker node runs from a venv holding only the wheel, in a
folder without the source tree, gives the CSV files of local processes."""

import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[1]
REPRODUCE = ["reproduce", "fig10", "--replications", "2", "--duration", "60"]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def ray_command(python, *args, cwd=None, env=None):
    return subprocess.run([str(python), "-c", "import sys; from ray.scripts.scripts import main; "
                                              "sys.argv[0] = 'ray'; main()", *args],
                          capture_output=True, text=True, cwd=cwd, env=env, timeout=300)


def test_a_two_node_cluster_whose_worker_has_only_the_wheel_gives_the_local_files(wheel_venv, tmp_path):
    pytest.importorskip("ray")
    bin_dir, empty = wheel_venv
    port = free_port()
    address = f"127.0.0.1:{port}"
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
    head = ray_command(sys.executable, "start", "--head", "--port", str(port), "--num-cpus", "0",
                       "--include-dashboard", "false", "--node-ip-address", "127.0.0.1", env=env)
    assert head.returncode == 0, head.stderr
    try:
        worker_env = {k: v for k, v in env.items() if k != "PYTHONPATH"}
        worker = ray_command(bin_dir / "python", "start", "--address", address, "--num-cpus", "2",
                             "--node-ip-address", "127.0.0.1", cwd=empty, env=worker_env)
        assert worker.returncode == 0, worker.stderr
        time.sleep(2)
        remote = subprocess.run([sys.executable, "-m", "experiments.cli", *REPRODUCE, "--backend", "ray",
                                 "--address", address, "--out", str(tmp_path / "ray")],
                                capture_output=True, text=True, cwd=tmp_path, timeout=1200, env=env)
        assert remote.returncode == 0, remote.stderr
    finally:
        ray_command(sys.executable, "stop", "--force", env=env)
    local = subprocess.run([sys.executable, "-m", "experiments.cli", *REPRODUCE, "--out", str(tmp_path / "local")],
                           capture_output=True, text=True, cwd=tmp_path, timeout=1200)
    assert local.returncode == 0, local.stderr
    assert (tmp_path / "ray" / "fig10.csv").read_bytes() == (tmp_path / "local" / "fig10.csv").read_bytes()
    for folder in sorted((tmp_path / "local").glob("*/*/timeseries.csv")):
        mirror = tmp_path / "ray" / folder.relative_to(tmp_path / "local")
        assert mirror.read_bytes() == folder.read_bytes(), folder
    assert '"backend": "ray"' in (tmp_path / "ray" / "3d" / "reference" / "run.json").read_text()
    # the head offers no CPU, so every replication ran on the worker node, from the wheel
