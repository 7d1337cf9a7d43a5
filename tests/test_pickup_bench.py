"""The pick-up bench: a robot taking a seed out of a cluster of three, in contact dynamics."""

import dataclasses

import numpy as np

from controllers.clustering import ClusteringParameters
from experiments.studies.pickup_bench import main, pickup_trial


def test_the_controller_picks_seeds_out_of_a_cluster_and_the_bench_repeats_itself():
    trials = [pickup_trial(ClusteringParameters(), np.random.default_rng(s)) for s in range(4)]
    assert sum(t.picked for t in trials) >= 2
    assert all(0 <= t.lying <= 3 for t in trials)
    assert pickup_trial(ClusteringParameters(), np.random.default_rng(2)) == trials[2]


def test_the_bench_refuses_bad_input(capsys):
    assert main(["no_such_experiment.toml"]) == 2
    assert "no experiment file" in capsys.readouterr().err
    assert main(["--trials", "0"]) == 2
    assert "at least 1" in capsys.readouterr().err


def test_backing_off_before_lowering_the_fingers_spares_the_neighbours():
    """Four of the bench's layouts (``--seed 0``, trials 5, 11, 13, 25; with model 0.1.5, 5, 11, 17 and 18) in
    which lowering the open fingers after backing off only 15 mm knocks a neighbour of the seed over; backed
    off as by default, none (of the first 40 layouts, 8 such, and none the other way round)."""
    default = ClusteringParameters()
    short = dataclasses.replace(default, pickup_back_mm=15.0, pickup_forward_limit_mm=35.0)
    streams = np.random.SeedSequence(0).spawn(26)
    for trial in (5, 11, 13, 25):
        assert pickup_trial(short, np.random.default_rng(streams[trial])).lying > 0
        assert pickup_trial(default, np.random.default_rng(streams[trial])).lying == 0
