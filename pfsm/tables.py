"""The construction and destruction tables (the paper's Tables 1 and 2) and their extension to any size.

``Table`` gives P(n), the probability that a robot that has found a cluster of n seeds adds the seed it
carries to it (construction) or takes a seed out of it (destruction). It holds the values it is given
for some sizes and, for every other size, the fitted form

    P(n) = 1 / (a + b (n - 1))

which both of the paper's tables follow closely from size 2 on: 1/P grows by about 0.35 (Table 1) and
0.5 (Table 2) a seed. The rule, the same for the paper's tables and for tables measured in 3D runs:

- a size whose value is given keeps it;
- (a, b) are fitted by least squares on P itself over the given sizes from ``FIT_FROM_SIZE`` (2) up,
  weighted by how many encounters each value rests on (equal weights for the paper's tables);
- every other size, those beyond the table among them, takes the fitted P(n).

Size 1 stays out of the fit: a lone seed is a case of its own (the whole seed is taken, Table 2 gives 1),
and it is always given. Our copy of the paper lost Table 1's value for size 10 (ten numbers for sizes 0
to 9): the rule extrapolates it, 0.20.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Table 1, construction, by cluster size 0, 1, ..., 9 (size 10 is lost in our copy).
PAPER_CONSTRUCTION = (0.0, 0.51, 0.44, 0.38, 0.34, 0.30, 0.27, 0.25, 0.23, 0.21)
#: Table 2, destruction, by cluster size 0, 1, ..., 10.
PAPER_DESTRUCTION = (0.0, 1.0, 0.37, 0.31, 0.27, 0.24, 0.22, 0.20, 0.18, 0.17, 0.15)
FIT_FROM_SIZE = 2


@dataclass(frozen=True)
class InverseLinear:
    """P(n) = 1 / (a + b (n - 1)), with a + b >= 1 and b >= 0 so that P(n) <= 1 and falls with n from n = 2."""

    a: float
    b: float

    def __call__(self, n) -> np.ndarray:
        with np.errstate(divide="ignore"):  # a = 0 gives P(1) = inf: the fit holds from size 2 (Table.values clips)
            return 1.0 / (self.a + self.b * (np.asarray(n, float) - 1.0))

    @classmethod
    def fit(cls, sizes, shares, weights=None) -> "InverseLinear":
        """Least squares on P, weighted, over a grid refined three times (deterministic, a few ms).

        Raises:
          ValueError: with fewer than two sizes of positive weight to fit.
        """
        sizes, shares = np.asarray(sizes, float), np.asarray(shares, float)
        weights = np.ones_like(sizes) if weights is None else np.asarray(weights, float)
        keep = weights > 0
        if np.count_nonzero(keep) < 2:
            raise ValueError("fitting P(n) = 1 / (a + b (n - 1)) needs values for at least two sizes")
        sizes, shares, weights = sizes[keep], shares[keep], weights[keep]

        def loss(a, b):
            inverse = a[:, None] + b[:, None] * (sizes[None, :] - 1.0)
            return np.sum(weights * (1.0 / np.maximum(inverse, 1.0) - shares) ** 2, axis=1)

        a_lo, a_hi, b_lo, b_hi = 0.0, 40.0, 0.0, 10.0
        best = (1.0, 0.0)
        for _ in range(4):
            aa, bb = np.meshgrid(np.linspace(a_lo, a_hi, 161), np.linspace(b_lo, b_hi, 161))
            aa, bb = aa.ravel(), bb.ravel()
            valid = aa + bb * (FIT_FROM_SIZE - 1) >= 1.0
            values = np.where(valid, loss(aa, bb), np.inf)
            i = int(np.argmin(values))
            best = (float(aa[i]), float(bb[i]))
            a_step, b_step = (a_hi - a_lo) / 160 * 4, (b_hi - b_lo) / 160 * 4
            a_lo, a_hi = max(0.0, best[0] - a_step), best[0] + a_step
            b_lo, b_hi = max(0.0, best[1] - b_step), best[1] + b_step
        return cls(*best)


@dataclass(frozen=True)
class Table:
    """P(n) by cluster size: the given values (NaN where none) and the fit that fills the rest."""

    name: str
    given: tuple[float, ...]  # by size from 0; size 0 is unused (see pfsm.model: the single-seed option)
    fit: InverseLinear

    def values(self, max_size: int) -> np.ndarray:
        """P(n) for n = 0 .. max_size (P(0) = 0): given values where known, the fit elsewhere."""
        sizes = np.arange(max_size + 1)
        out = self.fit(np.maximum(sizes, 1))
        given = np.full(max_size + 1, np.nan)
        known = min(len(self.given), max_size + 1)
        given[:known] = self.given[:known]
        out = np.where(np.isnan(given), out, given)
        out[0] = 0.0
        return np.clip(out, 0.0, 1.0)

    @classmethod
    def from_values(cls, name: str, values, weights=None) -> "Table":
        """A table from values by size 0, 1, ... (NaN where unknown), fitted by the module's rule.

        Raises:
          ValueError: when size 1 is unknown, or fewer than two sizes from 2 up are known.
        """
        values = np.asarray(values, float)
        if len(values) < 2 or math.isnan(values[1]):
            raise ValueError(f"the {name} table needs a value for lone seeds (size 1)")
        if np.any((values[~np.isnan(values)] < 0) | (values[~np.isnan(values)] > 1)):
            raise ValueError(f"the {name} table's values must be probabilities between 0 and 1")
        weights = np.ones_like(values) if weights is None else np.asarray(weights, float)
        sizes = np.arange(len(values))
        use = (sizes >= FIT_FROM_SIZE) & ~np.isnan(values)
        fit = InverseLinear.fit(sizes[use], values[use], weights[use])
        return cls(name=name, given=tuple(float(v) for v in values), fit=fit)


def paper_tables() -> tuple[Table, Table]:
    """Tables 1 (construction) and 2 (destruction) of the paper, extended by the module's rule."""
    return (Table.from_values("construction", PAPER_CONSTRUCTION),
            Table.from_values("destruction", PAPER_DESTRUCTION))
