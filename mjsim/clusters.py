"""Measuring the experiment as the paper does: clusters of seeds and their mean size.

A seed is *carried* when its centre is more than ``CARRIED_HEIGHT`` above the floor (a gripper holds
it up); the others are *on the floor*, standing or lying. Seeds on the floor whose centres lie within
``distance`` of one another, transitively, form a cluster; a lone seed is a cluster of one. The mean
cluster size is the number of seeds on the floor divided by the number of clusters.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DEFAULT_CLUSTER_DISTANCE = 0.03  # m between centres: a gap of 14 mm between 16 mm seeds, under one diameter
CARRIED_HEIGHT = 0.02  # m: a standing seed's centre is at 12.5 mm, a lying one's at 8 mm


@dataclass(frozen=True)
class ClusterStats:
    mean_cluster_size: float
    n_clusters: int
    largest_cluster: int
    carried: int
    labels: np.ndarray  # cluster index per seed, -1 for carried seeds


def cluster_labels(xy: np.ndarray, distance: float) -> np.ndarray:
    """Connected components of the graph linking points closer than ``distance`` (single linkage)."""
    n = len(xy)
    parent = np.arange(n)

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    if n:
        close = np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=2) <= distance
        for i, j in zip(*np.nonzero(np.triu(close, 1))):
            parent[find(i)] = find(j)
    roots = np.array([find(i) for i in range(n)], dtype=int)
    _, labels = np.unique(roots, return_inverse=True)
    return labels


def seed_centres(world, frame=None) -> np.ndarray:
    """World positions (n, 3) of the seeds' centres, in ``frame`` (anything with ``MjData``'s ``geom_xpos``:
    a frozen copy, say) or by default in the world's data as it is now."""
    frame = world.data if frame is None else frame
    return frame.geom_xpos[world.seed_geom_ids]  # indexing with an array copies


def seed_tilts(world) -> np.ndarray:
    """Angles (degrees) between each seed's axis and the vertical: 0 standing, 90 lying on its side."""
    axis_z = world.data.geom_xmat[world.seed_geom_ids].reshape(-1, 3, 3)[:, 2, 2]
    return np.degrees(np.arccos(np.clip(np.abs(axis_z), 0.0, 1.0)))


def held_up(centres: np.ndarray) -> np.ndarray:
    """For each seed centre (n, 3): whether it is carried, more than ``CARRIED_HEIGHT`` above the floor."""
    return centres[:, 2] > CARRIED_HEIGHT


def measure(centres: np.ndarray, distance: float = DEFAULT_CLUSTER_DISTANCE) -> ClusterStats:
    """Cluster statistics from the seeds' centres (n, 3)."""
    if distance <= 0:
        raise ValueError(f"the cluster distance must be positive, not {distance}")
    carried = held_up(centres)
    labels = np.full(len(centres), -1, dtype=int)
    floor = np.flatnonzero(~carried)
    if len(floor) == 0:
        return ClusterStats(float("nan"), 0, 0, int(carried.sum()), labels)
    labels[floor] = cluster_labels(centres[floor, :2], distance)
    sizes = np.bincount(labels[floor])
    return ClusterStats(mean_cluster_size=len(floor) / len(sizes), n_clusters=len(sizes),
                        largest_cluster=int(sizes.max()), carried=int(carried.sum()), labels=labels)
