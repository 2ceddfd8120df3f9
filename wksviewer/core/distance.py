"""Distances between point descriptors, and best-k matches.

* :func:`wks_distance` is eq. (11): ``d(x, y) = Σ_e |(a − b)/(a + b)|·δ`` over the energies of
  a band, with 0/0 read as 0 (both signatures zero: no difference).
* :func:`l2_distance` is the Euclidean distance over the same band (used for the HKS, as in
  Sun et al.).

Both take the descriptor of one query point and a matrix of descriptors and run in parallel
(numba); a float32 matrix is computed in float32 (the pick path in the app passes one).
:func:`rank_of` is the project's one rank convention: the number of vertices ahead of a vertex
in (distance, index) order, 0 for the best match (the app shows rank + 1).
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["wks_distance", "l2_distance", "feature_distance", "best_matches", "rank_of",
           "band_slice", "METRICS"]

METRICS = ("wks", "l2")

# Descriptors are non-negative and finite, so fastmath is safe, and adding a tiny to the
# denominator instead of branching on a + b > 0 gives 0 for 0/0 while letting the loop
# vectorize. The accumulator takes the input's precision (query[start] - query[start] is a
# typed zero): float32 in, float32 sums.
@numba.njit(parallel=True, fastmath=True, cache=True)
def _wks_kernel(query, descriptors, start, stop, delta, out):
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
def _l2_kernel(query, descriptors, start, stop, out):
    n = descriptors.shape[0]
    for i in numba.prange(n):
        total = query[start] - query[start]
        for j in range(start, stop):
            d = query[j] - descriptors[i, j]
            total += d * d
        out[i] = np.sqrt(total)


def band_slice(n: int, band: slice | tuple[int, int] | None) -> tuple[int, int]:
    """Normalize a band (a slice or a (start, stop) pair of column indices) to (start, stop)."""
    if band is None:
        return 0, n
    if isinstance(band, slice):
        start, stop, step = band.indices(n)
        if step != 1:
            raise ValueError("a band is a contiguous range of columns")
    else:
        start, stop = int(band[0]), int(band[1])
    if not 0 <= start < stop <= n:
        raise ValueError(f"band ({start}, {stop}) must satisfy 0 <= start < stop <= {n}")
    return start, stop


def _prepare(query, descriptors):
    descriptors = np.asarray(descriptors)
    if descriptors.ndim != 2:
        raise ValueError(f"descriptors must be (n, M), got shape {descriptors.shape}")
    if descriptors.dtype not in (np.float32, np.float64):
        descriptors = descriptors.astype(np.float64)
    descriptors = np.ascontiguousarray(descriptors)
    query = np.ascontiguousarray(query, dtype=descriptors.dtype).ravel()
    if query.shape[0] != descriptors.shape[1]:
        raise ValueError(f"query has {query.shape[0]} values, descriptors have "
                         f"{descriptors.shape[1]} columns")
    return query, descriptors


def wks_distance(query: np.ndarray, descriptors: np.ndarray, delta: float = 1.0,
                 band=None) -> np.ndarray:
    """Eq. (11) from one descriptor to many.

    Parameters
    ----------
    query : (M,) float
        WKS of the reference point.
    descriptors : (n, M) float32 or float64
        WKS of the points to compare with.
    delta : float
        Energy spacing δ (the quadrature weight).
    band : slice or (start, stop), optional
        Columns (energies) to integrate over; all by default.

    Returns
    -------
    (n,) float64, non-negative; 0 for identical signatures.
    """
    query, descriptors = _prepare(query, descriptors)
    start, stop = band_slice(descriptors.shape[1], band)
    out = np.empty(descriptors.shape[0], np.float64)
    _wks_kernel(query, descriptors, start, stop, float(delta), out)
    return out


def l2_distance(query: np.ndarray, descriptors: np.ndarray, band=None) -> np.ndarray:
    """Euclidean distance from one descriptor to many over a band of columns. (n,) float64."""
    query, descriptors = _prepare(query, descriptors)
    start, stop = band_slice(descriptors.shape[1], band)
    out = np.empty(descriptors.shape[0], np.float64)
    _l2_kernel(query, descriptors, start, stop, out)
    return out


def feature_distance(metric: str, query, descriptors, delta: float = 1.0, band=None):
    """Dispatch on ``metric`` (``"wks"`` for eq. 11, ``"l2"``)."""
    if metric == "wks":
        return wks_distance(query, descriptors, delta, band)
    if metric == "l2":
        return l2_distance(query, descriptors, band)
    raise ValueError(f"unknown metric {metric!r}; choose from {METRICS}")


def best_matches(distances: np.ndarray, k: int) -> np.ndarray:
    """Indices of the ``k`` smallest distances, nearest first (argpartition, then a sort of k).

    NaN distances never count as matches.
    """
    distances = np.asarray(distances)
    n = distances.shape[0]
    k = int(min(max(k, 0), n))
    if k == 0:
        return np.zeros(0, np.int64)
    if np.isnan(distances).any():
        distances = np.where(np.isnan(distances), np.inf, distances)
    if k < n:
        part = np.argpartition(distances, k - 1)[:k]
    else:
        part = np.arange(n)
    order = np.lexsort((part, distances[part]))  # ties broken by index: deterministic
    return part[order].astype(np.int64)


def rank_of(distances: np.ndarray, vertex: int) -> int:
    """The rank of ``vertex`` among all vertices in (distance, index) order: how many come
    before it, 0 when it is the best match (the order of :func:`best_matches`; NaN distances
    count as +∞)."""
    distances = np.asarray(distances)
    if np.isnan(distances).any():
        distances = np.where(np.isnan(distances), np.inf, distances)
    mine = distances[vertex]
    return int(np.count_nonzero(distances < mine) + np.count_nonzero(distances[:vertex] == mine))
