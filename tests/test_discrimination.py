"""The discrimination test bench and its counting."""

import numpy as np

from experiments.studies.discrimination import OBJECTS, Trial, arrays_called_seed, confusion, correct_rate, run_trials


def test_counting():
    trials = [Trial("seed", 10, 0, "seed"), Trial("wall", 20, 5, "seed"), Trial("robot", 30, 0, "obstacle"),
              Trial("seed array", 10, 0, "nothing")]
    assert correct_rate(trials) == 0.5
    table = confusion(trials)
    assert table["wall"]["seed"] == 1 and table["seed array"]["nothing"] == 1


def test_arrays_called_a_seed_are_counted_by_size():
    trials = [Trial("seed array", 10, 0, "seed", 2), Trial("seed array", 10, 0, "obstacle", 2),
              Trial("seed array", 10, 0, "seed", 4), Trial("seed", 10, 0, "seed", 1)]
    assert arrays_called_seed(trials) == {2: (1, 2), 4: (1, 1)}


def test_the_controller_tells_seeds_from_obstacles_like_the_paper():
    trials = run_trials(120, np.random.default_rng(99), progress=False)
    assert {t.obj for t in trials} == set(OBJECTS)
    assert correct_rate(trials) >= 0.89
