"""Tables of many rows written and read without Python loops over cells, to the same text and values as the
cell-by-cell way; small results kept in the user's cache."""

import numpy as np
import pytest

from experiments.errors import UserError
from experiments.records import TIMESERIES_COLUMNS, read_table, write_columns, write_csv
from mjsim import cache


def test_columns_are_written_as_write_csv_writes_rows(tmp_path):
    rng = np.random.default_rng(0)
    columns = {"replication": np.repeat(np.arange(3), 4), "time_s": np.tile(np.arange(4) * 3600.123456789, 3),
               "mean_cluster_size": rng.random(12) * 20, "n_clusters": rng.integers(0, 20, 12),
               "pickups": rng.integers(-10**12, 10**12, 12), "carried": rng.random(12) < 0.5}  # wide: sorted
    columns["mean_cluster_size"][5] = np.nan
    columns["mean_cluster_size"][6:8] = -0.0, 0.0  # each value formatted once: these two stay apart
    columns["mean_cluster_size"][9] = columns["mean_cluster_size"][10]
    write_columns(tmp_path / "fast.csv", columns)
    rows = zip(*(a.tolist() for a in columns.values()))
    write_csv(tmp_path / "rows.csv", list(columns), rows)
    assert (tmp_path / "fast.csv").read_bytes() == (tmp_path / "rows.csv").read_bytes()
    write_columns(tmp_path / "empty.csv", {name: values[:0] for name, values in columns.items()})
    assert (tmp_path / "empty.csv").read_text() == "replication,time_s,mean_cluster_size,n_clusters,pickups,carried\n"


def test_a_table_of_numbers_reads_the_same_at_c_speed_and_is_still_checked(tmp_path):
    path = tmp_path / "timeseries.csv"
    header = ",".join(TIMESERIES_COLUMNS)
    path.write_text(f"{header}\n0,0,1,20,1,0,0,0\n0,1,1.5,13,3,1,1,0\n")
    table = read_table(path, TIMESERIES_COLUMNS)
    assert table["mean_cluster_size"].tolist() == [1.0, 1.5] and table["n_clusters"].tolist() == [20.0, 13.0]
    path.write_text(f"{header}\n0,0,1,20,1,0,0,0\n0,1,0.5,13,3,1,1,0\n")
    with pytest.raises(UserError, match="under 1"):
        read_table(path, TIMESERIES_COLUMNS)
    path.write_text(f"{header}\n0,0,1,20,1,0,0,0\n0,1,1.5,13\n")  # a last line cut short
    with pytest.raises(UserError, match="line 3 has 4 cells"):
        read_table(path, TIMESERIES_COLUMNS)


def test_a_cached_value_is_computed_once_for_the_same_sources_and_arguments(tmp_path, monkeypatch):
    monkeypatch.setenv("KHEPERA_CACHE", str(tmp_path / "cache"))
    source = tmp_path / "source.txt"
    source.write_text("one")
    calls = []

    def compute():
        calls.append(1)
        return {"value": len(calls)}

    assert cache.remembered("thing", lambda: [source], {"a": 1}, compute) == {"value": 1}
    assert cache.remembered("thing", lambda: [source], {"a": 1}, compute) == {"value": 1}
    assert cache.remembered("thing", lambda: [source], {"a": 2}, compute) == {"value": 2}
    source.write_text("two")  # a changed source is another key: never a stale value
    assert cache.remembered("thing", lambda: [source], {"a": 1}, compute) == {"value": 3}
    monkeypatch.setenv("KHEPERA_CACHE", "off")
    assert cache.remembered("thing", lambda: [source], {"a": 1}, compute) == {"value": 4}
