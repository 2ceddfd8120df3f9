"""The numba kernels of :mod:`.distance` (eq. 11 and L2 from one descriptor to many), in a
module of their own so that importing :mod:`.distance` neither imports numba nor loads them:
:func:`.distance.load_kernels` does, once (from numba's cache on disk; compiled on a fresh
install, seconds)."""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["wks_kernel", "l2_kernel", "compile_all"]


# Descriptors are non-negative and finite, so fastmath is safe, and adding a tiny to the
# denominator instead of branching on a + b > 0 gives 0 for 0/0 while letting the loop
# vectorize. The accumulator takes the input's precision (query[start] - query[start] is a
# typed zero): float32 in, float32 sums.
@numba.njit(parallel=True, fastmath=True, cache=True)
def wks_kernel(query, descriptors, start, stop, delta, out):
    n = descriptors.shape[0]
    tiny = np.float32(1e-30)  # float32 keeps float32 input in float32 arithmetic
    for i in numba.prange(n):
        total = query[start] - query[start]
        for j in range(start, stop):
            a = query[j]
            b = descriptors[i, j]
            total += abs(a - b) / (a + b + tiny)
        out[i] = total * delta


@numba.njit(parallel=True, fastmath=True, cache=True)
def l2_kernel(query, descriptors, start, stop, out):
    n = descriptors.shape[0]
    for i in numba.prange(n):
        total = query[start] - query[start]
        for j in range(start, stop):
            d = query[j] - descriptors[i, j]
            total += d * d
        out[i] = np.sqrt(total)


def compile_all() -> None:
    """Load (or compile) both kernels for float32 (the app's) and float64 (the command line's)."""
    for dtype in (np.float32, np.float64):
        query, many, out = np.ones(4, dtype), np.ones((3, 4), dtype), np.empty(3)
        wks_kernel(query, many, 0, 4, 1.0, out)
        l2_kernel(query, many, 0, 4, out)
