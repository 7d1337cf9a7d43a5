"""Elementary functions whose last bit does not depend on the CPU that numpy meets.

numpy picks the code of ``np.exp``, ``np.cos``, ``np.arccos``, ``np.arctan2`` and ``**`` by the CPU's SIMD
features (its own AVX-512 loops, Intel's SVML, or the C library), so the same input can give another last
bit on another machine, and a chaotic run turns that bit into another trajectory
(``python -m experiments.diagnostics.variants`` shows it). What feeds a run's dynamics or records goes
through these instead: Python's ``math``, one C library call per element, as MuJoCo's own maths does. They
then depend on the C library and its variants only, like MuJoCo itself. The arrays they serve are small (a
lobe's rays, a world's robots).
"""

from __future__ import annotations

import math

import numpy as np


def _elementwise(function, *arrays) -> np.ndarray:
    arrays = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in arrays))
    flat = [a.ravel().tolist() for a in arrays]
    return np.array([function(*values) for values in zip(*flat)], dtype=float).reshape(arrays[0].shape)


def exp(x) -> np.ndarray:
    """``e ** x`` element by element."""
    return _elementwise(math.exp, x)


def cos(x) -> np.ndarray:
    """The cosine (rad) element by element."""
    return _elementwise(math.cos, x)


def sin(x) -> np.ndarray:
    """The sine (rad) element by element."""
    return _elementwise(math.sin, x)


def arccos(x) -> np.ndarray:
    """The arc cosine (rad) element by element; ``x`` within -1..1."""
    return _elementwise(math.acos, x)


def arctan2(y, x) -> np.ndarray:
    """The angle (rad) of the point (x, y) element by element."""
    return _elementwise(math.atan2, y, x)
