import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before any test module imports mujoco (mjsim sets it too, but late then)

import numpy as np
import pytest


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


def warnings_of(data):
    """MuJoCo warnings raised in ``data``, by name."""
    import mujoco

    return {mujoco.mjtWarning(i).name: int(n) for i, n in enumerate(data.warning.number) if n}


@pytest.fixture(scope="session")
def wheel_venv(tmp_path_factory):
    """A fresh venv holding only a wheel of this checkout, and an empty folder to run it from: (its bin
    folder, the empty folder). The packages the wheel depends on come from this venv, through a path line in
    a .pth file, which is not site-processed: so this checkout's editable install stays out of it."""
    import subprocess
    import sys
    import sysconfig
    import venv
    from pathlib import Path

    base = tmp_path_factory.mktemp("package")
    root = Path(__file__).resolve().parents[1]
    leftover = not (root / "build").exists()
    built = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", str(root), "-w",
                            str(base / "dist")], capture_output=True, text=True, timeout=600)
    if leftover:  # setuptools builds in the checkout's build/: leave the checkout as it was
        import shutil

        shutil.rmtree(root / "build", ignore_errors=True)
    assert built.returncode == 0, built.stderr
    wheel = next((base / "dist").glob("khepera_mujoco-*.whl"))
    venv.create(base / "venv", with_pip=True)
    python = base / "venv" / "bin" / "python"
    installed = subprocess.run([str(python), "-m", "pip", "install", "-q", "--no-deps", str(wheel)],
                               capture_output=True, text=True, timeout=600)
    assert installed.returncode == 0, installed.stderr
    site = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          capture_output=True, text=True).stdout.strip()
    (Path(site) / "khepera_test_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    empty = base / "empty"
    empty.mkdir()
    return base / "venv" / "bin", empty
