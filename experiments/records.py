"""The files a run leaves: one format for the 3D simulation and the PFSM, read by everything downstream.

A *run folder* holds one configuration's records:

- ``run.json``: the simulator (``"3d"`` or ``"pfsm"``), the experiment, seeds, versions, status, summary,
  and ``files``, the SHA-256 of every folder-level file below. It is written at the start ("running") and
  last ("finished" once every other file is whole, or "interrupted" or "failed");
- ``timeseries.csv``: ``TIMESERIES_COLUMNS`` (and the columns of the experiment's own measure), one row per
  replication and recorded moment;
- 3D only: ``encounters.csv`` (``ENCOUNTER_COLUMNS``: every discrimination that ended at a cluster of
  seeds, and every seed set down alone, as ``cluster_size`` 0), ``occupancy.csv`` (``OCCUPANCY_COLUMNS``:
  robot-seconds by whether the robot carried a seed, the clusters present and the seeds on the floor),
  and ``replications/<index>/``, each finished replication's own files and ``poses.npz``;
- figures and pictures made from these.

Each task's records are stored as it finishes, with a *marker* written last (a 3D replication's
``replications/<index>/replication.json``, the PFSM's ``pfsm.json``) that holds the experiment and the
SHA-256 of the task's files: a task with a whole marker is done. The folder-level files are rebuilt from
the stored tasks, so a folder interrupted at any moment is made whole by running the same command again.
Every file is written under a temporary name (``timeseries.partial.csv``) and renamed once whole, so a
reader never sees half a file.

Every reader here checks what it reads: a damaged or foreign file raises ``UserError`` with one sentence
that names it.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import json
import math
import warnings
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from experiments.errors import UserError

TIMESERIES_COLUMNS = ["replication", "time_s", "mean_cluster_size", "n_clusters", "largest_cluster", "carried",
                      "pickups", "drops"]
ENCOUNTER_COLUMNS = ["replication", "time_s", "robot", "carrying", "cluster_size", "outcome", "clusters_present"]
OCCUPANCY_COLUMNS = ["replication", "carrying", "n_clusters", "seeds_on_floor", "robot_seconds"]
TABLES = {"timeseries.csv": TIMESERIES_COLUMNS, "encounters.csv": ENCOUNTER_COLUMNS,
          "occupancy.csv": OCCUPANCY_COLUMNS}
OUTCOMES = ("built", "took", "left")
DONE_MARKER = "replication.json"
PARTIAL = ".partial"  # put before a file's suffix while it is written: timeseries.partial.csv

# What each column holds: "count" a whole number of at least 0, "flag" 0 or 1, "time" and "amount" a finite
# number of at least 0, "size" a positive number or empty (nan: no seed on the floor), "outcome" one of
# OUTCOMES; a column of a measure of one's own is any number ("number").
_KINDS = {"replication": "count", "time_s": "time", "mean_cluster_size": "size", "n_clusters": "count",
          "largest_cluster": "count", "carried": "count", "pickups": "count", "drops": "count", "robot": "count",
          "carrying": "flag", "cluster_size": "count", "outcome": "outcome", "clusters_present": "count",
          "seeds_on_floor": "count", "robot_seconds": "amount"}


class DamagedFile(UserError):
    """A file of a run that cannot be read as what it should be; the message names it."""


# Writing ------------------------------------------------------------------------------------------------
@contextlib.contextmanager
def atomic(path: Path):
    """Yield a temporary path beside ``path`` to write; it becomes ``path`` only when the block ends without
    an error, and is removed otherwise."""
    tmp = partial_name(Path(path))
    try:
        yield tmp
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)


def partial_name(path: Path) -> Path:
    """Where ``path`` is written before it is whole: its name with ``PARTIAL`` before its suffix."""
    return path.with_name(f"{path.stem}{PARTIAL}{path.suffix}")


def write_json(path: Path, content: dict) -> None:
    """Write atomically: a reader never sees half a file."""
    with atomic(path) as tmp:
        tmp.write_text(json.dumps(content, indent=2, default=_json_default))


def write_csv(path: Path, columns: list[str], rows) -> None:
    """Rows of values under ``columns``, written atomically: floats in 6 significant digits, times and
    durations (columns ending in ``_s`` or ``seconds``) in 12."""
    digits = [_digits(c) for c in columns]
    with atomic(path) as tmp, open(tmp, "w", newline="") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_cell(v, d) for v, d in zip(row, digits)])


def write_columns(path: Path, columns: dict[str, np.ndarray]) -> None:
    """``write_csv`` of a table given as equal-length arrays by column (integer arrays as integers), the
    same text, without a Python loop over rows: for tables of many rows.

    Each distinct value of a column is formatted once, with the comma or line end after it (a PFSM's
    169 000 rows hold a few hundred), and the cells are laid out as bytes by numpy: fixed-width fields, the
    padding then dropped."""
    fields, kept = [], []
    last = len(columns) - 1
    for i, (name, array) in enumerate(columns.items()):
        array = np.asarray(array)
        whole = np.issubdtype(array.dtype, np.integer) or array.dtype == bool
        array = array.astype(np.int64 if whole else float).reshape(-1)
        form = ("%d" if whole else f"%.{_digits(name)}g") + ("\n" if i == last else ",")
        values, inverse = _distinct(array, whole)
        text = [form % value for value in values.tolist()]
        width = max((len(t) for t in text), default=1)
        table = np.frombuffer("".join(t.ljust(width) for t in text).encode("ascii"), np.uint8)
        fields.append(table.reshape(-1, width)[inverse])
        kept.append(np.arange(width) < np.array([len(t) for t in text], np.int64)[inverse, None])
    with atomic(path) as tmp, open(tmp, "wb") as f:
        f.write((",".join(columns) + "\n").encode("ascii"))
        if fields and len(fields[0]):
            f.write(np.concatenate(fields, axis=1)[np.concatenate(kept, axis=1)].tobytes())


def _distinct(array: np.ndarray, whole: bool) -> tuple[np.ndarray, np.ndarray]:
    """The values of ``array`` and, for each cell, which of them it holds: integers over a narrow range by
    their offset from the least (no sort), floats by their bits (-0.0 and 0.0 are written apart)."""
    if whole and len(array) and int(array.max()) - int(array.min()) <= 4 * len(array):
        low = int(array.min())
        return np.arange(low, int(array.max()) + 1), array - low
    _, first, inverse = np.unique(array if whole else array.view(np.int64), return_index=True,
                                  return_inverse=True)
    return array[first], inverse.reshape(-1)


def _digits(column: str) -> int:
    """Significant digits of a column's floats: 12 for times and durations, 6 for the rest."""
    return 12 if column.endswith("_s") or column.endswith("seconds") else 6


def _cell(value, digits: int):
    if isinstance(value, (bool, np.bool_)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return f"{value:.{digits}g}"
    return value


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


def sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def digests(folder: Path, names) -> dict[str, str]:
    """The SHA-256 of each of the files ``names`` in ``folder`` that exist, by name."""
    return {name: sha256(folder / name) for name in names if (folder / name).is_file()}


def damaged(folder: Path, files: dict[str, str]) -> list[str]:
    """The names among ``files`` (name -> SHA-256) that are missing from ``folder`` or differ."""
    return [name for name, digest in files.items()
            if not (folder / name).is_file() or sha256(folder / name) != digest]


# Reading ------------------------------------------------------------------------------------------------
def read_json(path: Path) -> dict:
    """A JSON file holding a table (dict).

    Raises:
      UserError: for a missing file, one that is not JSON, or JSON that is not a table.
    """
    try:
        content = json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise UserError(f"There is no {path}")
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise DamagedFile(f"{path} is damaged: it is not valid JSON")
    if not isinstance(content, dict):
        raise DamagedFile(f"{path} is damaged: it holds no table of keys")
    return content


def read_csv(path: Path) -> tuple[list[str], list[list[str]]]:
    """The header and the rows of a CSV file, checked to be whole: a header, and as many cells in every row.

    Raises:
      UserError: for a missing, empty or damaged file.
    """
    try:
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
    except FileNotFoundError:
        raise UserError(f"There is no {path}")
    except (UnicodeDecodeError, csv.Error) as error:
        raise DamagedFile(f"{path} is damaged: it is not CSV text ({error})")
    if not rows or not rows[0]:
        raise DamagedFile(f"{path} is damaged: it is empty")
    header = rows[0]
    for number, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise DamagedFile(f"{path} is damaged: line {number} has {len(row)} cells, not {len(header)}")
    return header, rows[1:]


def read_table(path: Path, columns: list[str]) -> dict[str, np.ndarray]:
    """A run's CSV table as arrays by column (numbers as floats, ``outcome`` as strings), every value checked
    for what its column holds. ``columns`` must all be there; others (a measure's) are read as numbers.

    Raises:
      UserError: naming the file and what is wrong with it.
    """
    fast = _numeric_table(path)
    header, rows = fast if fast is not None else read_csv(path)
    missing = [c for c in columns if c not in header]
    if missing:
        raise UserError(f"{path} is not a run's table: it has no column '{missing[0]}'")
    table = {}
    for i, column in enumerate(header):
        kind = _KINDS.get(column, "number")
        if fast is not None:
            values = rows[:, i].copy()
        else:
            cells = [row[i] for row in rows]
            if kind == "outcome":
                bad = next((c for c in cells if c not in OUTCOMES), None)
                if bad is not None:
                    raise DamagedFile(f"{path} is damaged: '{bad}' in its column {column} is none of "
                                      f"{', '.join(OUTCOMES)}")
                table[column] = np.array(cells, dtype=str)
                continue
            try:
                values = np.array([float(c) if c != "" else math.nan for c in cells], dtype=float)
            except ValueError:
                bad = next(c for c in cells if not _is_number(c))
                raise DamagedFile(f"{path} is damaged: '{bad}' in its column {column} is not a number")
        problem = _check(values, kind)
        if problem:
            raise DamagedFile(f"{path} is damaged: its column {column} holds {problem}")
        table[column] = values
    return table


def _numeric_table(path: Path) -> tuple[list[str], np.ndarray] | None:
    """A table of numbers only, every cell filled, read by numpy at C speed: (header, rows x columns); None
    for anything else (text columns, empty cells, a damaged file), which ``read_table`` reads cell by cell
    to say what is wrong."""
    try:
        with open(path, encoding="utf-8") as f:
            header = next(csv.reader([f.readline()]))
        if not header or any(_KINDS.get(c) == "outcome" for c in header):
            return None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # numpy's notice of a table with no rows
            values = np.loadtxt(path, delimiter=",", skiprows=1, dtype=float, ndmin=2, encoding="utf-8")
    except (OSError, UnicodeDecodeError, csv.Error, ValueError, StopIteration):
        return None
    if values.shape[0] == 0 or values.shape[1] != len(header):
        return None
    return header, values


def _is_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return text == ""


def _check(values: np.ndarray, kind: str) -> str | None:
    """What is wrong with a column's ``values`` for their ``kind``, or None."""
    finite = np.isfinite(values)
    if kind == "number":
        return None
    if kind == "size":
        bad = finite & (values < 1.0) | np.isinf(values)
        return f"a mean cluster size under 1 ({values[bad][0]:g})" if bad.any() else None
    if not finite.all():
        return "a value that is not a finite number"
    if (values < 0).any():
        return f"a negative value ({values[values < 0][0]:g})"
    if kind in ("count", "flag") and (values != np.round(values)).any():
        return f"a value that is not a whole number ({values[values != np.round(values)][0]:g})"
    if kind == "flag" and (values > 1).any():
        return f"a value other than 0 or 1 ({values[values > 1][0]:g})"
    return None


class RunFolder:
    """One configuration's run folder (see the module's docstring)."""

    def __init__(self, path: Path):
        self.path = Path(path)

    @property
    def metadata_path(self) -> Path:
        return self.path / "run.json"

    def metadata(self) -> dict:
        """``run.json``, checked to be a run folder's.

        Raises:
          UserError: for a folder that is not a run folder, or a damaged ``run.json``.
        """
        if not self.metadata_path.exists():
            raise UserError(f"{self.path} is not a run folder: it has no run.json")
        content = read_json(self.metadata_path)
        if content.get("simulator") not in ("3d", "pfsm") or not isinstance(content.get("experiment"), dict):
            raise UserError(f"{self.path} is not a run folder: its run.json names no simulator and experiment")
        return content

    def exists(self) -> bool:
        return self.metadata_path.exists()

    def replication_dir(self, index: int) -> Path:
        return self.path / "replications" / str(index)

    def done_replications(self) -> list[int]:
        """The replications with a marker (whether whole or not is for the runner to check)."""
        base = self.path / "replications"
        if not base.is_dir():
            return []
        return sorted(int(p.name) for p in base.iterdir() if p.name.isdigit() and (p / DONE_MARKER).exists())

    def table(self, name: str, replication: int | None = None) -> dict[str, np.ndarray]:
        """A CSV table of the folder, or of one of its replications, as arrays by column, checked
        (``read_table``)."""
        path = (self.path if replication is None else self.replication_dir(replication)) / name
        if not path.exists():
            raise UserError(f"{self.path} has no {name}")
        return read_table(path, TABLES[name])

    def remove_partials(self) -> None:
        """Remove the temporary files an interrupted writer left."""
        for pattern in (f"*{PARTIAL}*", f"*/*{PARTIAL}*", f"replications/*/*{PARTIAL}*"):
            for leftover in self.path.glob(pattern):
                leftover.unlink(missing_ok=True)


def join_tables(parts: list[Path], out: Path) -> None:
    """Write ``out`` as the CSV files ``parts`` one after another, the header once; with no parts, there is no
    ``out``. The parts are the stored tasks' files, whose markers vouch for them whole."""
    if not parts:
        Path(out).unlink(missing_ok=True)
        return
    header = None
    with atomic(out) as tmp, open(tmp, "w", newline="") as f:
        for part in parts:
            with open(part) as source:
                first = next(source, "")
                if header is None:
                    header = first
                    f.write(header)
                elif first != header:
                    raise DamagedFile(f"{part} has other columns than {parts[0]}")
                f.writelines(source)


def timeseries_arrays(folder: RunFolder) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The time series as (times, {column: array (replications, times)}), replications in order; a
    measure's own columns too.

    Raises:
      UserError: for a damaged file, or replications not recorded at the same moments.
    """
    table = folder.table("timeseries.csv")
    path = folder.path / "timeseries.csv"
    replications = np.unique(table["replication"])
    if not len(replications):
        raise UserError(f"{path} holds no rows")
    rows = len(table["replication"])
    order = np.lexsort((table["time_s"], table["replication"]))
    first = table["replication"][order] == replications[0]
    times = table["time_s"][order][first]
    if rows != len(replications) * len(times):
        raise UserError(f"the replications in {path} were recorded at different times")
    shaped = {c: v[order].reshape(len(replications), len(times)) for c, v in table.items()}
    if not (shaped["time_s"] == times).all():
        raise UserError(f"the replications in {path} were recorded at different times")
    return times, {c: v for c, v in shaped.items() if c not in ("replication", "time_s")}


def measure_columns(header: list[str]) -> list[str]:
    """The columns of a time series that an experiment's own measure added."""
    return [c for c in header if c not in TIMESERIES_COLUMNS]


def last_at(times: np.ndarray, t: float) -> int:
    """The index of the last of the recorded ``times`` (sorted) at or before ``t``; the first before them."""
    return int(np.clip(np.searchsorted(times, t + 1e-9, side="right") - 1, 0, len(times) - 1))


# Poses ----------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PoseRecord:
    """A replication's recorded poses: ``times`` (n,), ``qpos`` (n, nq), and per robot ``behaviour``
    (n, robots: index in ``names``, -1 for none) and ``carrying`` (n, robots)."""

    times: np.ndarray
    qpos: np.ndarray
    behaviour: np.ndarray
    carrying: np.ndarray
    names: tuple[str, ...]

    def at(self, t: float) -> int:
        """The index of the last record at or before ``t``."""
        return last_at(self.times, t)


POSE_ARRAYS = ("time_s", "qpos", "behaviour", "carrying", "behaviour_names")


def write_poses(path: Path, record: PoseRecord) -> None:
    with atomic(path) as tmp, open(tmp, "wb") as f:
        np.savez_compressed(f, time_s=record.times, qpos=record.qpos, behaviour=record.behaviour,
                            carrying=record.carrying, behaviour_names=np.array(record.names, dtype=str))


def read_poses(path: Path, robots: int | None = None, nq: int | None = None) -> PoseRecord:
    """A ``poses.npz``, checked to be whole and, where given, to fit ``robots`` robots and a model of ``nq``
    positions.

    Raises:
      UserError: for a missing, damaged or foreign file.
    """
    try:
        with np.load(path, allow_pickle=False) as poses:
            missing = [name for name in POSE_ARRAYS if name not in poses]
            if missing:
                raise DamagedFile(f"{path} is damaged: it holds no {missing[0]}")
            arrays = {name: poses[name] for name in POSE_ARRAYS}
    except FileNotFoundError:
        raise UserError(f"There is no {path}")
    except (zipfile.BadZipFile, ValueError, OSError, EOFError, KeyError) as error:
        raise DamagedFile(f"{path} is damaged: it cannot be read as numpy arrays ({type(error).__name__})")
    times, qpos, behaviour, carrying = (arrays[n] for n in POSE_ARRAYS[:4])
    n = len(times)
    if times.ndim != 1 or n == 0 or not np.all(np.isfinite(times)) or np.any(np.diff(times) < 0):
        raise DamagedFile(f"{path} is damaged: its times are not an increasing list")
    if qpos.ndim != 2 or len(qpos) != n or not np.all(np.isfinite(qpos)):
        raise DamagedFile(f"{path} is damaged: its qpos are not one row of finite numbers per time")
    if behaviour.shape != carrying.shape or behaviour.ndim != 2 or len(behaviour) != n:
        raise DamagedFile(f"{path} is damaged: its behaviours and carrying are not one row per time")
    names = tuple(str(v) for v in arrays["behaviour_names"])
    if behaviour.size and (behaviour.min() < -1 or behaviour.max() >= len(names)):
        raise DamagedFile(f"{path} is damaged: a behaviour is none of its behaviour_names")
    if nq is not None and qpos.shape[1] != nq:
        raise UserError(f"the poses in {path} do not fit the model as it is now; run the experiment again")
    if robots is not None and behaviour.shape[1] != robots:
        raise UserError(f"{path} records {behaviour.shape[1]} robots, not the experiment's {robots}")
    return PoseRecord(times, qpos, behaviour, carrying.astype(bool), names)
