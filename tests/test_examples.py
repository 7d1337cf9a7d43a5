"""Every script in examples/ runs, from the repository root, as a user runs it."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))


def test_there_are_examples():
    assert {p.stem for p in EXAMPLES} >= {"own_controller", "drive_by_hand", "own_scene"}


#: Examples that need more than the test extra, and the short runs that show they work.
NEEDS = {"train_avoidance": ("stable_baselines3", ["--steps", "1000", "--every", "1000"])}


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.stem)
def test_an_example_runs(script, tmp_path):
    module, args = NEEDS.get(script.stem, (None, []))
    if module is not None:
        pytest.importorskip(module, reason=f"{script.name} needs the learn extra")
    result = subprocess.run([sys.executable, str(script), str(tmp_path / "out"), *args], cwd=ROOT,
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr and result.stdout.strip()
