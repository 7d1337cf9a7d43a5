"""The PFSM: the paper's tables and rules applied, checked statistically over many replications."""

import math

import numpy as np
import pytest

from experiments.records import RunFolder
from pfsm import PFSM, Geometry, Table, paper_tables

GEOMETRY = Geometry(seed_radius=0.008, robot_radius=0.0275, detection_range=0.024)


def model(robots=3, seeds=20, arena=0.8, construction=None, destruction=None, **options):
    b, d = paper_tables()
    return PFSM(robots=robots, seeds=seeds, arena=arena, construction=construction or b,
                destruction=destruction or d, geometry=GEOMETRY, **options)


def flat(name, value):
    """A table with P(n) = value for every size."""
    return Table.from_values(name, [0.0] + [value] * 4)


def binomial_bound(p, n, sigmas=4.0):
    return sigmas * math.sqrt(p * (1 - p) / n)


def test_the_paper_tables_are_kept_and_extended_by_their_fit():
    construction, destruction = paper_tables()
    values = construction.values(12)
    assert values[1] == 0.51 and values[9] == 0.21
    assert 0.19 < values[10] < 0.21  # the size our copy of the paper lost
    assert np.all(np.diff(values[1:]) < 0)
    for table, given in ((construction, construction.given), (destruction, destruction.given)):
        fitted = table.fit(np.arange(2, len(given)))
        assert np.max(np.abs(fitted - np.array(given[2:]))) < 0.012, "the fit should follow the table closely"
    assert destruction.values(10)[1] == 1.0


def test_a_robot_that_always_finds_a_cluster_takes_and_builds_with_the_tables_probabilities():
    # A tiny arena: the detection areas cover it, so every robot finds a cluster every iteration, and a
    # change happens with the table's probability alone.
    n, m = 20000, 4
    p_take, p_build = 0.3, 0.2
    small = model(robots=1, seeds=5, arena=0.15, construction=flat("construction", p_build),
                  destruction=flat("destruction", p_take))
    tau = small.iteration_time()
    records = small.simulate((m + 0.5) * tau, n, seed=7, record_every=100.0)
    untouched = np.mean(records.pickups[:, -1] == 0)
    assert abs(untouched - (1 - p_take) ** m) < binomial_bound((1 - p_take) ** m, n)
    always_takes = model(robots=1, seeds=5, arena=0.15, construction=flat("construction", p_build),
                         destruction=flat("destruction", 1.0))
    records = always_takes.simulate((1 + m + 0.5) * tau, n, seed=8, record_every=100.0)
    assert np.all(records.pickups[:, -1] >= 1)  # taken at the first iteration
    not_dropped = np.mean(records.drops[:, -1] == 0)
    assert abs(not_dropped - (1 - p_build) ** m) < binomial_bound((1 - p_build) ** m, n)


def test_a_robot_finds_a_cluster_in_proportion_to_the_detection_area():
    n, m, p_take = 20000, 6, 0.5
    wide = model(robots=1, seeds=10, arena=2.0, destruction=flat("destruction", p_take))
    p = 10 * float(GEOMETRY.detection_area(1)) / wide.surface * p_take
    records = wide.simulate((m + 0.5) * wide.iteration_time(), n, seed=3, record_every=1000.0)
    untouched = np.mean(records.pickups[:, -1] == 0)
    assert abs(untouched - (1 - p) ** m) < binomial_bound((1 - p) ** m, n)  # iterations 0 .. m - 1 end by then


def test_an_encounter_rate_replaces_the_papers_rule():
    n, m, p_take, rate = 20000, 6, 0.5, 0.3
    wide = model(robots=1, seeds=10, arena=2.0, destruction=flat("destruction", p_take), encounter_rate=(rate, 0.0))
    tau = wide.iteration_time()
    p = rate * tau * 10 * float(GEOMETRY.detection_area(1)) / wide.surface * p_take
    records = wide.simulate((m + 0.5) * tau, n, seed=4, record_every=1000.0)
    untouched = np.mean(records.pickups[:, -1] == 0)
    assert abs(untouched - (1 - p) ** m) < binomial_bound((1 - p) ** m, n)  # iterations 0 .. m - 1 end by then


def test_seeds_are_conserved_and_a_robot_changes_a_cluster_by_one_seed_an_iteration():
    for robots in (1, 4):
        m = model(robots=robots, seeds=20)
        tau = m.iteration_time()
        # records less than an iteration apart, never on an iteration's end: one iteration's changes at most
        records = m.simulate(3000 * tau, 50, seed=robots, record_every=tau / math.sqrt(2))
        floor = records.mean_cluster_size * records.n_clusters
        assert np.allclose(floor + records.carried, 20)
        assert np.array_equal(records.pickups - records.drops, records.carried)
        changes = np.diff(records.pickups + records.drops, axis=1)
        assert changes.max() <= robots and changes.min() >= 0
        assert np.abs(np.diff(records.n_clusters, axis=1)).max() <= robots
        # a cluster of n + 1 seeds is made only from one of n: the largest grows one seed per change at most
        assert np.diff(records.largest_cluster, axis=1).max() <= robots
        assert records.carried.max() <= robots


def test_a_long_run_tends_to_one_cluster():
    records = model().simulate(7 * 86400, 20, seed=1, record_every=3600)
    assert records.n_clusters[:, -1].mean() <= 1.5
    assert records.largest_cluster[:, -1].mean() >= 18


def test_single_seed_clusters_keep_the_clusters_small():
    without = model().simulate(7 * 86400, 10, seed=2, record_every=3600)
    with_single = model(single_seed=0.11).simulate(7 * 86400, 10, seed=2, record_every=3600)
    assert np.nanmean(with_single.mean_cluster_size[:, -24:]) < 5 < np.nanmean(without.mean_cluster_size[:, -24:])


def test_doubling_robots_seeds_and_surface_gives_the_same_curve():
    small = model(robots=3, seeds=20, arena=0.8).simulate(1200, 100, seed=5, record_every=60)
    large = model(robots=6, seeds=40, arena=0.8 * math.sqrt(2)).simulate(1200, 100, seed=6, record_every=60)
    a, b = small.mean_cluster_size, large.mean_cluster_size
    spread = np.sqrt((a.var(axis=0, ddof=1) + b.var(axis=0, ddof=1)) / 2)  # one replication's spread
    assert np.all(np.abs(a.mean(axis=0) - b.mean(axis=0)) <= spread)
    # and it is a real test: halving the surface alone does change the curve
    dense = model(robots=6, seeds=40, arena=0.8).simulate(1200, 100, seed=6, record_every=60)
    assert np.any(np.abs(dense.mean_cluster_size.mean(axis=0) - b.mean(axis=0)) > spread)


def test_the_same_seed_gives_the_same_records_whatever_the_threads():
    m = model()
    one = m.simulate(600, 8, seed=9, threads=1)
    two = m.simulate(600, 8, seed=9, threads=2)
    other = m.simulate(600, 8, seed=10, threads=2)
    assert np.array_equal(one.mean_cluster_size, two.mean_cluster_size, equal_nan=True)
    assert np.array_equal(one.pickups, two.pickups)
    assert not np.array_equal(one.pickups, other.pickups)


def test_iterations_following_the_clusters_lengthen_as_they_merge():
    fixed = model()
    following = model(time_step="following")
    assert following.iteration_time(5) == pytest.approx(2 * fixed.iteration_time(20))
    a = fixed.simulate(1200, 100, seed=1, record_every=1200).mean_cluster_size[:, -1].mean()
    b = following.simulate(1200, 100, seed=1, record_every=1200).mean_cluster_size[:, -1].mean()
    assert b < a


def test_the_detection_area_is_a_stadium_round_a_row_of_seeds():
    reach = 0.008 + 0.0275 + 0.024
    assert GEOMETRY.reach == pytest.approx(reach)
    assert float(GEOMETRY.detection_area(1)) == pytest.approx(math.pi * reach ** 2)
    assert float(GEOMETRY.detection_area(3)) == pytest.approx(math.pi * reach ** 2 + 2 * reach * 2 * 0.016)
    sizes = np.array([1, 4, 2])
    assert float(GEOMETRY.total_area(3, 7)) == pytest.approx(float(np.sum(GEOMETRY.detection_area(sizes))))


@pytest.mark.parametrize("options", [dict(robots=0), dict(seeds=-1), dict(arena=0.0), dict(single_seed=1.5),
                                     dict(time_step="sometimes"), dict(encounter_rate=(0.1,)),
                                     dict(lone_drop_rate=0.1), dict(encounter_rate=(0.1, 0.1), single_seed=0.1)])
def test_bad_parameters_are_refused(options):
    with pytest.raises(ValueError):
        model(**options)


def test_no_seeds_records_nothing_but_time():
    records = model(seeds=0).simulate(10, 2, record_every=5)
    assert np.all(np.isnan(records.mean_cluster_size)) and np.all(records.pickups == 0)
    assert list(records.times) == [0, 5, 10]


def test_the_pfsm_command_loads_no_mujoco_once_the_model_sizes_are_cached(tmp_path):
    """A PFSM run's wall time is the PFSM's: importing MuJoCo (about 0.4 s) is not part of it."""
    import os
    import subprocess
    import sys

    env = {**os.environ, "KHEPERA_CACHE": str(tmp_path / "cache")}
    measure = "from experiments.runner.macro import ModelSizes; ModelSizes.measure()"
    subprocess.run([sys.executable, "-c", measure], env=env, check=True, timeout=300)
    run = ("import sys; from experiments.cli import main; "
           f"sys.argv = ['khepera', 'pfsm', '--replications', '2', '--duration', '60', '--out', {str(tmp_path / 'out')!r}]; "
           "main(); print('mujoco loaded:', 'mujoco' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", run], env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == "mujoco loaded: False"


def test_the_pfsm_command_ends_without_teardown_with_its_output_whole(tmp_path):
    """``khepera pfsm`` skips the interpreter's teardown (``experiments.cli.console``): its summary still
    reaches a pipe, its files are whole, and an exit handler still runs."""
    import os
    import subprocess
    import sys

    out = tmp_path / "out"
    run = ("import atexit, sys; from experiments.cli import console; "
           "atexit.register(lambda: print('exit handlers ran', flush=True)); "
           f"sys.argv = ['khepera', 'pfsm', '--replications', '3', '--duration', '120', '--out', {str(out)!r}]; "
           "console(); print('not reached')")
    env = {**os.environ, "KHEPERA_CACHE": str(tmp_path / "cache")}
    done = subprocess.run([sys.executable, "-c", run], env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.strip().splitlines()
    assert lines[-2].startswith(f"  wrote {out}/timeseries.csv") and lines[-1] == "exit handlers ran"
    assert "not reached" not in done.stdout
    assert RunFolder(out).metadata()["status"] == "finished"
    assert len((out / "timeseries.csv").read_text().splitlines()) == 1 + 3 * 121
