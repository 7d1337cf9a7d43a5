"""Compiling ahead: a run finds in numba's cache every kernel compiled ahead, of the types it gives them."""

import os
import subprocess
import sys

from mjsim import warm_up

A_RUN = """
from mjsim import WorldConfig, build_world, clusters, warm_up
from mjsim.simulation import Simulation
import numpy as np

rng = np.random.default_rng(1)
world = build_world(WorldConfig(arena=0.8, robots=2, seeds=5, seed=3), rng)
Simulation(world, rng, threaded=True).run(0.1)
clusters.measure(clusters.seed_centres(world))
for kernel in warm_up.kernels():
    stats = kernel.stats
    print(kernel.__name__, sum(stats.cache_hits.values()), sum(stats.cache_misses.values()))
"""


def test_a_run_loads_from_the_cache_what_was_compiled_ahead(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))  # an empty cache
    subprocess.run([sys.executable, "-m", "mjsim.warm_up"], env=env, check=True)
    run = subprocess.run([sys.executable, "-c", A_RUN], env=env, check=True, capture_output=True, text=True)
    loaded = {name: (int(hits), int(misses)) for name, hits, misses in map(str.split, run.stdout.splitlines())}
    assert loaded == {kernel.__name__: (1, 0) for kernel in warm_up.kernels()}  # each loaded once, none compiled


def test_a_process_is_started_only_where_something_is_not_cached(monkeypatch):
    warm_up.compile_kernels()  # compiled, or loaded from the cache: cached either way
    assert warm_up.cached()
    assert warm_up.start() is None
    monkeypatch.setattr(warm_up, "cached", lambda: False)
    process = warm_up.start()
    assert process is not None
    warm_up.finish(process)
    assert process.returncode == 0
