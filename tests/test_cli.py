"""The khepera command: bad input gets one sentence on stderr and a non-zero exit, never a traceback."""

import json
import subprocess
import sys

import pytest


def khepera(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "experiments.cli", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=120)


def assert_one_sentence(result):
    assert result.returncode != 0
    assert "Traceback" not in result.stderr
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("khepera: ") and lines[0].endswith(".")


@pytest.mark.parametrize("args", [
    ["run", "--bogus"],
    ["run", "--robots", "0"],
    ["run", "--robots", "-3"],
    ["run", "--seeds", "-1"],
    ["run", "--arena", "0.05"],
    ["run", "--robots", "50", "--arena", "0.3"],
    ["run", "--duration", "-5"],
    ["run", "--robots", "three"],
    ["frobnicate"],
    ["calibrate", "ir", "--target", "tree"],
    ["calibrate", "ir", "--distances", "9:5:1"],
    ["run", "--record-every", "0.03"],
    ["pfsm", "--single-seed", "2"],
    ["pfsm", "--time-step", "sometimes"],
    ["pfsm", "--calibrate-from", "no_such_folder"],
    ["pfsm", "--calibration", "no_such_file.json"],
    ["pfsm", "--backend", "carrier-pigeon"],
    ["reproduce", "fig8"],
    ["reproduce"],
    ["reproduce", "all", "--replications", "0"],
    ["render", "no_such_folder"],
    ["measure", "no_such_folder", "--from-images"],
    ["measure", "no_such_folder"],
])
def test_bad_command_lines(args, tmp_path):
    out = ["--out", str(tmp_path)] if args[0] in ("run", "calibrate", "pfsm", "reproduce", "render", "measure") else []
    assert_one_sentence(khepera(*args, *out))


@pytest.mark.parametrize("text", [
    "robots = 3\nseeds = [1, 2\n",  # malformed TOML
    "robots = 3\nspeed = 4\n",  # unknown key
    "robots = 'three'\n",  # wrong type
    "[controller]\nwobble = 3\n",  # unknown controller parameter
])
def test_bad_experiment_files(text, tmp_path):
    path = tmp_path / "experiment.toml"
    path.write_text(text)
    assert_one_sentence(khepera("run", str(path), "--out", str(tmp_path / "out")))


def test_a_missing_experiment_file(tmp_path):
    assert_one_sentence(khepera("run", str(tmp_path / "nowhere.toml")))


def test_help_works():
    result = khepera("--help")
    assert result.returncode == 0
    for command in ("run", "pfsm", "reproduce", "calibrate"):
        assert command in result.stdout


def test_a_folder_holding_another_experiment_is_refused_and_kept(tmp_path):
    first = khepera("run", "--robots", "1", "--seeds", "2", "--duration", "2", "--out", str(tmp_path))
    assert first.returncode == 0, first.stderr
    before = (tmp_path / "timeseries.csv").read_bytes()
    result = khepera("run", "--robots", "1", "--seeds", "3", "--duration", "2", "--out", str(tmp_path))
    assert_one_sentence(result)
    assert "seeds differ" in result.stderr
    assert (tmp_path / "timeseries.csv").read_bytes() == before
    again = khepera("run", "--robots", "1", "--seeds", "2", "--duration", "2", "--out", str(tmp_path))
    assert again.returncode == 0 and "already in" in again.stdout


def test_a_pfsm_run_writes_the_files_of_a_3d_run(tmp_path):
    result = khepera("pfsm", "--robots", "4", "--seeds", "12", "--duration", "600", "--replications", "3",
                     "--record-every", "10", "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    assert "mean cluster size at the end" in result.stdout
    lines = (tmp_path / "timeseries.csv").read_text().splitlines()
    assert lines[0] == "replication,time_s,mean_cluster_size,n_clusters,largest_cluster,carried,pickups,drops"
    assert len(lines) == 1 + 3 * 61
    meta = json.loads((tmp_path / "run.json").read_text())
    assert meta["simulator"] == "pfsm" and meta["experiment"]["robots"] == 4
    assert (tmp_path / "mean_cluster_size.png").stat().st_size > 1000


def test_a_tiny_run_from_an_experiment_file(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text("robots = 1\nseeds = 3\nduration = 3\n[controller]\nsearch_speed = 8\n")
    result = khepera("run", str(path), "--out", str(tmp_path / "out"))
    assert result.returncode == 0, result.stderr
    assert "mean cluster size" in result.stdout
    assert (tmp_path / "out" / "timeseries.csv").exists()


def test_calibrate_ir_writes_its_table_and_figures(tmp_path):
    result = khepera("calibrate", "ir", "--target", "seed", "--distances", "5:25:10", "--headings", "-20:20:20",
                     "--samples", "2", "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    lines = (tmp_path / "ir_response.csv").read_text().splitlines()
    assert lines[0] == "target,distance_mm,heading_deg,sensor,reading,reading_sd"
    assert len(lines) == 1 + 3 * 3 * 8
    for name in ("ir_response.png", "ir_lobes.png"):
        assert (tmp_path / name).stat().st_size > 1000
    assert json.loads((tmp_path / "ir_calibration.json").read_text())["target"] == "seed"


def test_calibrate_discrimination_prints_and_writes_the_confusion_table(tmp_path):
    result = khepera("calibrate", "discrimination", "--trials", "8", "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    assert "correct rate" in result.stdout
    table = (tmp_path / "discrimination_confusion.csv").read_text().splitlines()
    assert table[0] == "object,seed,obstacle,nothing,timeout,trials,correct_rate"
    assert table[-1].startswith("all,") and table[-1].split(",")[5] == "8"
    assert (tmp_path / "discrimination.png").stat().st_size > 1000


def test_a_run_without_seeds_says_so_instead_of_a_mean(tmp_path):
    result = khepera("run", "--seeds", "0", "--duration", "2", "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    assert "mean cluster size at the end: none, no seed on the floor" in result.stdout


def test_render_and_measure_a_finished_run_and_refuse_what_is_not_one(tmp_path):
    run = tmp_path / "run"
    assert khepera("run", "--robots", "2", "--seeds", "5", "--duration", "6", "--out", str(run)).returncode == 0
    for name in ("start.png", "end.png", "start_photo.png", "end_photo.png"):
        assert (run / name).stat().st_size > 10000, name
    result = khepera("render", str(run), "--time", "0", "3.5", "--view", "photo")
    assert result.returncode == 0, result.stderr
    assert (run / "render" / "t3_5s_photo.png").stat().st_size > 10000
    result = khepera("render", str(run), "--video", "--speed", "2", "--fps", "10", "--out", str(tmp_path / "video"))
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "video" / "video_r0.mp4").stat().st_size > 10000
    assert_one_sentence(khepera("render", str(run), "--time", "60"))  # beyond the run
    assert_one_sentence(khepera("render", str(run), "--replication", "4"))
    result = khepera("measure", str(run), "--from-images", "--every", "2")
    assert result.returncode == 0, result.stderr
    lines = (run / "timeseries_vision.csv").read_text().splitlines()
    assert lines[0] == ("replication,time_s,seeds_seen,clusters_seen,mean_cluster_size_seen,seeds_on_floor,"
                        "seeds_hidden,mean_cluster_size")
    assert len(lines) == 1 + 4
    assert (run / "vision.png").stat().st_size > 1000
    summary = json.loads((run / "vision.json").read_text())
    assert summary["moments"] == 4 and 0.0 <= summary["count_right"] <= 1.0
    pfsm = tmp_path / "pfsm"
    assert khepera("pfsm", "--duration", "10", "--out", str(pfsm)).returncode == 0
    assert_one_sentence(khepera("render", str(pfsm)))
    assert_one_sentence(khepera("measure", str(pfsm), "--from-images"))
