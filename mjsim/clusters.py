"""Measuring the experiment as the paper does: clusters of seeds and their mean size.

A seed is *carried* when its centre is more than ``CARRIED_HEIGHT`` above the floor (a gripper holds
it up); the others are *on the floor*, standing or lying. Seeds on the floor whose centres lie within
``distance`` of one another, transitively, form a cluster; a lone seed is a cluster of one. The mean
cluster size is the number of seeds on the floor divided by the number of clusters.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from mjsim import portable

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
    """Connected components of the graph linking points (n, 2) closer than ``distance`` (single linkage):
    a label per point, 0 to the number of components less one.

    Compiled: the runner measures on the thread that senses, once a simulated second and at decisions,
    where interpreted code runs cold each time (benchmarks/README.md).
    """
    xy = np.ascontiguousarray(xy, dtype=np.float64)
    if xy.ndim != 2 or xy.shape[1] != 2:
        raise ValueError(f"cluster_labels wants points (n, 2), not an array of shape {xy.shape}")
    return _components(xy, float(distance))


@numba.njit(cache=True, nogil=True)
def _find(parent, i):
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@numba.njit(cache=True, nogil=True)
def _components(xy, distance):
    """Union-find over the pairs in order, then the roots numbered in increasing order."""
    n = xy.shape[0]
    parent = np.arange(n)
    for i in range(n):
        for j in range(i + 1, n):
            dx, dy = xy[i, 0] - xy[j, 0], xy[i, 1] - xy[j, 1]
            if np.sqrt(dx * dx + dy * dy) <= distance:
                root = _find(parent, j)
                parent[_find(parent, i)] = root
    roots = np.empty(n, np.int64)
    number = np.empty(n, np.int64)
    number[:] = -1
    for i in range(n):
        roots[i] = _find(parent, i)
        number[roots[i]] = 0
    count = 0
    for r in range(n):
        if number[r] == 0:
            number[r] = count
            count += 1
    labels = np.empty(n, np.int64)
    for i in range(n):
        labels[i] = number[roots[i]]
    return labels


def seed_centres(world, frame=None) -> np.ndarray:
    """World positions (n, 3) of the seeds' centres, in ``frame`` (anything with ``MjData``'s ``geom_xpos``:
    a frozen copy, say) or by default in the world's data as it is now."""
    frame = world.data if frame is None else frame
    return frame.geom_xpos[world.seed_geom_ids]  # indexing with an array copies


def seed_tilts(world) -> np.ndarray:
    """Angles (degrees) between each seed's axis and the vertical: 0 standing, 90 lying on its side."""
    axis_z = world.data.geom_xmat[world.seed_geom_ids].reshape(-1, 3, 3)[:, 2, 2]
    return np.degrees(portable.arccos(np.clip(np.abs(axis_z), 0.0, 1.0)))


def recorded_seed_centres(qpos: np.ndarray, columns, offsets: np.ndarray) -> np.ndarray:
    """(T, seeds, 3) the seeds' geom centres from recorded ``qpos`` (T, nq), as ``seed_centres`` finds them in
    a world: each seed's free joint at ``columns`` (x, y, z, then its quaternion w, x, y, z), its geom at
    ``offsets`` (seeds, 3) in its body."""
    joints = qpos[:, np.add.outer(columns, np.arange(7))]
    w, u = joints[..., 3:4], joints[..., 4:7]
    twice = 2 * np.cross(u, offsets)
    return joints[..., :3] + offsets + w * twice + np.cross(u, twice)


def held_up(centres: np.ndarray) -> np.ndarray:
    """For each seed centre (n, 3): whether it is carried, more than ``CARRIED_HEIGHT`` above the floor."""
    return centres[:, 2] > CARRIED_HEIGHT


def measure(centres: np.ndarray, distance: float = DEFAULT_CLUSTER_DISTANCE) -> ClusterStats:
    """Cluster statistics from the seeds' centres (n, 3)."""
    if distance <= 0:
        raise ValueError(f"the cluster distance must be positive, not {distance}")
    centres = np.ascontiguousarray(centres, dtype=np.float64)
    labels, floor, clusters, largest = _floor_clusters(centres, held_up(centres), float(distance))
    carried = len(centres) - floor
    if floor == 0:
        return ClusterStats(float("nan"), 0, 0, carried, labels)
    return ClusterStats(mean_cluster_size=floor / clusters, n_clusters=clusters, largest_cluster=largest,
                        carried=carried, labels=labels)


@numba.njit(cache=True, nogil=True)
def _floor_clusters(centres, carried, distance):
    """``measure`` compiled (it too runs cold): the labels (-1 for carried seeds), the seeds on the floor, their
    clusters and the largest cluster's size."""
    n = centres.shape[0]
    on_floor = np.empty(n, np.int64)
    floor = 0
    for i in range(n):
        if not carried[i]:
            on_floor[floor] = i
            floor += 1
    xy = np.empty((floor, 2))
    for k in range(floor):
        xy[k, 0], xy[k, 1] = centres[on_floor[k], 0], centres[on_floor[k], 1]
    floor_labels = _components(xy, distance)
    labels = np.empty(n, np.int64)
    labels[:] = -1
    sizes = np.zeros(floor + 1, np.int64)
    clusters, largest = 0, 0
    for k in range(floor):
        label = floor_labels[k]
        labels[on_floor[k]] = label
        sizes[label] += 1
        clusters = max(clusters, label + 1)
        largest = max(largest, sizes[label])
    return labels, floor, clusters, largest
