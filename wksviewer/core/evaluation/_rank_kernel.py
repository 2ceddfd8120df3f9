"""The numba kernel of :func:`.ranks.match_ranks`, in a module of its own so that importing the
evaluation package (the viewer's Match dock does) neither imports numba nor loads it."""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["rank_kernel"]


@numba.njit(inline="always")
def _distance(query, row, is_wks, start, stop, delta):
    # the same arithmetic, in the same order, as the kernels of distance.py
    total = 0.0
    if is_wks:
        for j in range(start, stop):
            a = query[j]
            b = row[j]
            s = a + b
            if s > 0:
                total += abs(a - b) / s
        return total * delta
    for j in range(start, stop):
        d = query[j] - row[j]
        total += d * d
    return np.sqrt(total)


@numba.njit(parallel=True, cache=True)
def rank_kernel(values_a, values_b, references, target_start, targets, usable, is_wks,
                 start, stop, delta, ranks, best):
    n = values_b.shape[0]
    for r in numba.prange(references.shape[0]):
        query = values_a[references[r]]
        # the true counterpart that comes first in (distance, index) order
        dt = np.inf
        t = n
        for p in range(target_start[r], target_start[r + 1]):
            j = targets[p]
            d = _distance(query, values_b[j], is_wks, start, stop, delta) if usable[j] \
                else np.inf
            if d < dt or (d == dt and j < t):
                dt = d
                t = j
        ahead = 0
        nearest = np.inf
        nearest_index = 0
        for j in range(n):
            d = _distance(query, values_b[j], is_wks, start, stop, delta) if usable[j] \
                else np.inf
            if d < dt or (d == dt and j < t):
                ahead += 1
            if d < nearest:
                nearest = d
                nearest_index = j
        ranks[r] = ahead
        best[r] = nearest_index
