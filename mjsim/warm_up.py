"""Compiling, in a second process, the kernels that a clone's first run would compile one after another.

numba compiles this package's kernels at their first call and keeps them in its cache (``cache=True``), so
a fresh clone's first run compiles them in turn on one core: the hand-off's polls, then the IR read (its
ray-geom test and distance bound compiled deep inside it), then the clusters' measure.
``start`` spawns a process that compiles into the same cache the kernels the run reaches late: the ray-geom
test and the distance bound, the sum of the rays into irradiances, the counts, and the clusters'. Where the
run gets to them, it loads them from the cache instead. Two processes that race for a kernel do no harm:
the run compiles whatever it does not find, as it would alone, and numba writes each cache file whole.
Where every one is cached already (``cached``), no process is started. What it saves a first run is in
benchmarks/README.md.

``python -m mjsim.warm_up`` compiles them in the calling process.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np

FINISH_SECONDS = 10.0  # how long ``finish`` waits for a process still compiling before it stops it


def kernels() -> tuple:
    """The kernels ``compile_kernels`` compiles."""
    from mjsim import clusters, raycast

    return raycast._hit, raycast._distance_bound, raycast.irradiance, raycast.counts, clusters._floor_clusters


def cached() -> bool:
    """Whether numba's cache holds every one of ``kernels`` for their source as it is now (False where that
    cannot be told: the cache's index is numba's own)."""
    try:
        return all(kernel._cache._cache_file._load_index() for kernel in kernels())
    except Exception:  # another numba, say, which keeps its cache otherwise
        return False


def start() -> subprocess.Popen | None:
    """Spawn the process that compiles the kernels, unless they are ``cached``; None where none was
    started."""
    if cached():
        return None
    try:
        return subprocess.Popen([sys.executable, "-m", "mjsim.warm_up"], stdin=subprocess.DEVNULL,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    except OSError:
        return None


def finish(process: subprocess.Popen | None) -> None:
    """Wait for a process from ``start`` to end (stopping it after ``FINISH_SECONDS``), so none outlives its
    caller."""
    if process is None:
        return
    try:
        process.wait(FINISH_SECONDS)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()


def stop(process: subprocess.Popen | None) -> None:
    """End a process from ``start`` now (the run was interrupted); numba writes each cache file whole."""
    if process is not None and process.poll() is None:
        process.kill()
        process.wait()


def compile_kernels() -> None:
    """Compile (or load from numba's cache) the kernels named in the module's docstring, with the argument
    types that ``mjsim.ir.IRSensors.read`` and ``mjsim.clusters.measure`` give them."""
    from mjsim import clusters, raycast

    raycast._hit(raycast.BOX, 0.1, 0.1, 0.1, 1.0, 0.0, 0.0, -1.0, 0.0, 0.0)
    raycast._distance_bound(raycast.BOX, 0.1, 0.1, 0.1, 0.2, 1.0, 0.0, 0.0, np.eye(3).reshape(-1))
    hit_geom, hit_distance, hit_cosine = np.full((1, 1), -1), np.zeros((1, 1)), np.zeros((1, 1))
    irradiances = np.zeros(1)
    raycast.irradiance(hit_geom, hit_distance, hit_cosine, np.ones((1, 1)), np.ones(1), 1.0, irradiances)
    raycast.counts(irradiances, np.ones(1), 1.0, 0.0, np.zeros(0), np.zeros(1, dtype=np.int64))
    clusters.measure(np.zeros((2, 3)))


if __name__ == "__main__":
    compile_kernels()
