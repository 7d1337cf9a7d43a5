"""Measuring clusters: single linkage within the cluster distance, carried seeds apart."""

import math

import numpy as np
import pytest

from mjsim.clusters import cluster_labels, measure


def components(xy, distance):
    """The partition by a plain search from each point: a set of frozensets of indices."""
    unseen, parts = set(range(len(xy))), set()
    while unseen:
        todo, part = [unseen.pop()], set()
        while todo:
            i = todo.pop()
            part.add(i)
            near = {j for j in unseen if np.hypot(*(xy[i] - xy[j])) <= distance}
            unseen -= near
            todo.extend(near)
        parts.add(frozenset(part))
    return parts


def test_labels_are_the_connected_components_numbered_from_zero():
    rng = np.random.default_rng(5)
    for _ in range(200):
        xy = rng.uniform(-0.2, 0.2, size=(int(rng.integers(0, 30)), 2))
        labels = cluster_labels(xy, 0.03)
        parts = {frozenset(np.flatnonzero(labels == k).tolist()) for k in set(labels.tolist())}
        assert parts == components(xy, 0.03)
        assert sorted(set(labels.tolist())) == list(range(len(parts)))


def test_a_chain_is_one_cluster_and_carried_seeds_are_left_out():
    standing, carried = 0.0125, 0.05
    centres = np.array([[0.0, 0.0, standing], [0.025, 0.0, standing], [0.05, 0.0, standing],  # a chain
                        [0.3, 0.0, standing], [0.331, 0.0, standing],  # a gap of 31 mm: two clusters
                        [0.0, 0.01, carried]])
    stats = measure(centres, 0.03)
    assert (stats.n_clusters, stats.largest_cluster, stats.carried) == (3, 3, 1)
    assert stats.mean_cluster_size == pytest.approx(5 / 3)
    assert stats.labels[5] == -1 and len(set(stats.labels[:3].tolist())) == 1
    assert stats.labels[3] != stats.labels[4]


def test_no_seed_on_the_floor_has_no_mean_and_a_bad_distance_is_refused():
    stats = measure(np.array([[0.0, 0.0, 0.05]]), 0.03)
    assert math.isnan(stats.mean_cluster_size) and (stats.n_clusters, stats.carried) == (0, 1)
    assert measure(np.zeros((0, 3))).n_clusters == 0
    with pytest.raises(ValueError, match="positive"):
        measure(np.zeros((1, 3)), 0.0)
