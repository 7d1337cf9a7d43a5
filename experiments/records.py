"""The files a run leaves: one format for the 3D simulation and the PFSM, read by everything downstream.

A *run folder* holds one configuration's replications:

- ``run.json``: the simulator (``"3d"`` or ``"pfsm"``), the experiment, seeds, versions, status, summary;
- ``timeseries.csv``: ``TIMESERIES_COLUMNS``, one row per replication and recorded moment;
- 3D only: ``encounters.csv`` (``ENCOUNTER_COLUMNS``: every discrimination that ended at a cluster of
  seeds, and every seed set down alone, as ``cluster_size`` 0), ``occupancy.csv`` (``OCCUPANCY_COLUMNS``:
  robot-seconds by whether the robot carried a seed, the clusters present and the seeds on the floor),
  and ``replications/<index>/``, each finished replication's own files and ``poses.npz``;
- figures and pictures made from these.

A 3D replication is stored in ``replications/<index>/`` as it finishes, ``replication.json`` last: a
replication with that file is done, and running the same experiment into the folder again skips it. The
folder-level CSV files are those of the finished replications put together in order, so an interrupted
run that is resumed leaves the same files as one that was not interrupted.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from experiments.errors import UserError

TIMESERIES_COLUMNS = ["replication", "time_s", "mean_cluster_size", "n_clusters", "largest_cluster", "carried",
                      "pickups", "drops"]
ENCOUNTER_COLUMNS = ["replication", "time_s", "robot", "carrying", "cluster_size", "outcome", "clusters_present"]
OCCUPANCY_COLUMNS = ["replication", "carrying", "n_clusters", "seeds_on_floor", "robot_seconds"]
TABLES = {"timeseries.csv": TIMESERIES_COLUMNS, "encounters.csv": ENCOUNTER_COLUMNS,
          "occupancy.csv": OCCUPANCY_COLUMNS}
DONE_MARKER = "replication.json"


def write_json(path: Path, content: dict) -> None:
    """Write atomically: a reader never sees half a file."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(content, indent=2, default=_json_default))
    tmp.replace(path)


def last_at(times: np.ndarray, t: float) -> int:
    """The index of the last of the recorded ``times`` (sorted) at or before ``t``; the first before them."""
    return int(np.clip(np.searchsorted(times, t + 1e-9, side="right") - 1, 0, len(times) - 1))


def as_json(content):
    """What ``content`` reads as once written to JSON and read back (tuples as lists, numpy scalars as
    numbers): to compare with a ``run.json``."""
    return json.loads(json.dumps(content, default=_json_default))


def _json_default(value):
    if isinstance(value, (np.integer, np.floating, np.bool_)):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def write_csv(path: Path, columns: list[str], rows) -> None:
    """Rows of values under ``columns``, written atomically: floats in 6 significant digits, times and
    durations (columns ending in ``_s`` or ``seconds``) in 12."""
    digits = [12 if c.endswith("_s") or c.endswith("seconds") else 6 for c in columns]
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_cell(v, d) for v, d in zip(row, digits)])
    tmp.replace(path)


def _cell(value, digits: int):
    if isinstance(value, (bool, np.bool_)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return f"{value:.{digits}g}"
    return value


def read_csv(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


class RunFolder:
    """One configuration's run folder (see the module's docstring)."""

    def __init__(self, path: Path):
        self.path = Path(path)

    @property
    def metadata_path(self) -> Path:
        return self.path / "run.json"

    def metadata(self) -> dict:
        """``run.json``; raises UserError for a folder that is not a run folder."""
        try:
            content = json.loads(self.metadata_path.read_text())
        except FileNotFoundError:
            raise UserError(f"{self.path} is not a run folder: it has no run.json")
        except json.JSONDecodeError:
            raise UserError(f"{self.path}/run.json is not valid JSON")
        if not isinstance(content, dict) or "simulator" not in content or "experiment" not in content:
            raise UserError(f"{self.path} is not a run folder: its run.json names no simulator and experiment")
        return content

    def exists(self) -> bool:
        return self.metadata_path.exists()

    def replication_dir(self, index: int) -> Path:
        return self.path / "replications" / str(index)

    def done_replications(self) -> list[int]:
        base = self.path / "replications"
        if not base.is_dir():
            return []
        return sorted(int(p.name) for p in base.iterdir() if p.name.isdigit() and (p / DONE_MARKER).exists())

    def table(self, name: str, replication: int | None = None) -> dict[str, np.ndarray]:
        """A CSV table of the folder, or of one of its replications, as arrays by column (numbers as floats,
        ``outcome`` as strings)."""
        path = (self.path if replication is None else self.replication_dir(replication)) / name
        if not path.exists():
            raise UserError(f"{self.path} has no {name}")
        header, rows = read_csv(path)
        columns = {}
        for i, column in enumerate(header):
            values = [row[i] for row in rows]
            columns[column] = np.array(values) if column == "outcome" else np.array(values, dtype=float)
        return columns

    def assemble(self) -> None:
        """Put the finished replications' CSV files together into the folder's own, in order."""
        done = self.done_replications()
        for name, columns in TABLES.items():
            parts = [self.replication_dir(i) / name for i in done]
            parts = [p for p in parts if p.exists()]
            if not parts and not (self.path / name).exists():
                continue
            tmp = self.path / (name + ".tmp")
            with open(tmp, "w", newline="") as out:
                out.write(",".join(columns) + "\n")
                for part in parts:
                    with open(part) as f:
                        next(f)
                        out.writelines(f)
            tmp.replace(self.path / name)


def timeseries_arrays(folder: RunFolder) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The time series as (times, {column: array (replications, times)}), replications in order.

    Raises:
      UserError: when the replications were not recorded at the same moments.
    """
    table = folder.table("timeseries.csv")
    replications = np.unique(table["replication"])
    if not len(replications):
        raise UserError(f"{folder.path}/timeseries.csv holds no rows")
    first = table["replication"] == replications[0]
    times = table["time_s"][first]
    out = {}
    for column in TIMESERIES_COLUMNS[2:]:
        rows = []
        for r in replications:
            pick = table["replication"] == r
            if not np.array_equal(table["time_s"][pick], times):
                raise UserError(f"the replications in {folder.path}/timeseries.csv were recorded at different times")
            rows.append(table[column][pick])
        out[column] = np.array(rows)
    return times, out
