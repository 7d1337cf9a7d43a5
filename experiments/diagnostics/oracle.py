"""The oracle: the digests of a short reference run, pinned per MuJoCo version and maths variant.

The run is the reference setting's first replication (``experiments/paper/reference.toml``) for
``DURATION`` simulated seconds: its ``timeseries.csv``, ``encounters.csv`` and recorded poses (every
joint, every second), each by SHA-256. ``tests/test_oracle.py`` runs it again and compares; a change that
moves any trajectory by a last bit changes the poses' digest. The digests hold for one MuJoCo version and
one C library maths build (``mjsim.numerics.maths_variant``); on another the test is skipped, saying so.

When a change is meant to move trajectories, run the fidelity guard (``pytest -m slow`` or
``python -m experiments.diagnostics.fidelity``), then pin the new digests::

    python -m experiments.diagnostics.oracle --write      # this machine's entry in tests/oracle.json
    python -m experiments.diagnostics.oracle              # compare only; non-zero when they differ
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
ORACLE = ROOT / "tests" / "oracle.json"
DURATION = 60.0
REGENERATE = "python -m experiments.diagnostics.oracle --write"


def key() -> dict[str, str]:
    """What the digests hold for: the MuJoCo version and this process's maths variant."""
    import mujoco

    from mjsim.numerics import maths_variant

    return {"mujoco": mujoco.__version__, "maths_variant": maths_variant()}


def reference_experiment(duration: float = DURATION):
    """The reference setting's first replication, ``duration`` simulated seconds of it."""
    from experiments.experiment import Experiment

    return Experiment.from_toml(ROOT / "experiments" / "paper" / "reference.toml").with_overrides(
        duration=duration, replications=1)


def run_digests(duration: float = DURATION) -> dict[str, str]:
    """The digests of the reference run of ``duration`` s, made now in a temporary folder."""
    from experiments.records import read_poses, sha256
    from experiments.runs import run_3d

    experiment = reference_experiment(duration)
    with tempfile.TemporaryDirectory() as folder:
        replication = run_3d(experiment, folder, jobs=1, pictures=False, progress=False).folder.replication_dir(0)
        digests = {name: sha256(replication / name) for name in ("timeseries.csv", "encounters.csv")}
        poses = read_poses(replication / "poses.npz")
        digests["poses"] = hashlib.sha256(np.ascontiguousarray(poses.qpos).tobytes()).hexdigest()
    return digests


def read_entries(path: Path = ORACLE) -> list[dict]:
    """The pinned entries, each ``{"key": ..., "digests": ...}``; none where the file is missing."""
    if not path.exists():
        return []
    return json.loads(path.read_text())["entries"]


def pinned(path: Path = ORACLE) -> dict[str, str] | None:
    """The digests pinned for this machine's key, or None."""
    here = key()
    return next((entry["digests"] for entry in read_entries(path) if entry["key"] == here), None)


def write(digests: dict[str, str], path: Path = ORACLE) -> None:
    """Pin ``digests`` for this machine's key, keeping the other keys' entries."""
    here = key()
    entries = [entry for entry in read_entries(path) if entry["key"] != here]
    entries.append({"key": here, "digests": digests})
    content = {"about": f"digests of the reference run's first {DURATION:g} s (experiments/diagnostics/oracle.py); "
                        f"made again with: {REGENERATE}",
               "entries": sorted(entries, key=lambda entry: json.dumps(entry["key"]))}
    path.write_text(json.dumps(content, indent=1) + "\n")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--write", action="store_true", help="pin this machine's digests in tests/oracle.json")
    args = parser.parse_args(argv)
    digests = run_digests()
    if args.write:
        write(digests)
        print(f"pinned for {key()}: {digests}")
        return 0
    expected = pinned()
    if expected is None:
        print(f"no oracle for {key()}; pin one with: {REGENERATE}", file=sys.stderr)
        return 1
    differ = [name for name in expected if expected[name] != digests.get(name)]
    print("the oracle holds" if not differ else f"these differ from the oracle: {', '.join(differ)}")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
