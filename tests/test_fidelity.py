"""The fidelity guard (experiments.diagnostics.fidelity), as a slow test: 45 replications of the reference
setting, the discrimination test and the IR fit against their bounds. About 15 to 40 minutes on two cores;
run with ``pytest -m slow tests/test_fidelity.py``."""

import os

import pytest

from experiments.diagnostics import fidelity


@pytest.mark.slow
def test_the_fidelity_guard_holds(tmp_path):
    jobs = str(min(4, os.cpu_count() or 1))
    assert fidelity.main(["--out", str(tmp_path / "fidelity"), "--jobs", jobs]) == 0
