"""Shifted geometric mean, as qpbenchmark ranks solve times."""

from __future__ import annotations

import numpy as np

#: Shift [s] added to solve times before the geometric mean, of the order of the fastest
#: methods' own times, so that sub-microsecond noise does not dominate the ranking.
TIME_SHIFT = 1e-5


def shifted_geometric_mean(values, shift: float = TIME_SHIFT) -> float:
    """``exp(mean(log(v + shift))) - shift`` over the finite values (NaN if none)."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return float("nan")
    return float(np.exp(np.mean(np.log(v + shift))) - shift)
