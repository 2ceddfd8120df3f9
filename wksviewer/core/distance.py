"""Distances between point descriptors, and best-k matches.

* :func:`wks_distance` is eq. (11): ``d(x, y) = Σ_e |(a − b)/(a + b)|·δ`` over the energies of
  a band, with 0/0 read as 0 (both signatures zero: no difference).
* :func:`l2_distance` is the Euclidean distance over the same band (used for the HKS, as in
  Sun et al.).

Both take the descriptor of one query point and a matrix of descriptors, and run in parallel
with numba when it is installed (numpy otherwise). Pass float32 matrices for speed: the pick
path in the app does.
"""

from __future__ import annotations

import numpy as np

__all__ = ["wks_distance", "l2_distance", "feature_distance", "best_matches", "band_slice",
           "METRICS"]

METRICS = ("wks", "l2")

try:  # numba is a dependency, but a broken install must not take the package down
    import numba

    # Descriptors are non-negative and finite, so fastmath is safe, and adding a tiny to the
    # denominator instead of branching on a + b > 0 gives 0 for 0/0 while letting the loop
    # vectorize (1.8× faster here). The accumulator takes the input's precision
    # (query[start] - query[start] is a typed zero): float32 in, float32 sums.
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

    HAVE_NUMBA = True
except Exception:  # pragma: no cover - exercised only without numba
    HAVE_NUMBA = False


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
    if HAVE_NUMBA:
        out = np.empty(descriptors.shape[0], np.float64)
        _wks_kernel(query, descriptors, start, stop, float(delta), out)
        return out
    a = query[start:stop][None, :]
    b = descriptors[:, start:stop]
    s = a + b
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(s > 0, np.abs(a - b) / np.where(s > 0, s, 1), 0)
    return ratio.sum(axis=1, dtype=np.float64) * float(delta)


def l2_distance(query: np.ndarray, descriptors: np.ndarray, band=None) -> np.ndarray:
    """Euclidean distance from one descriptor to many over a band of columns. (n,) float64."""
    query, descriptors = _prepare(query, descriptors)
    start, stop = band_slice(descriptors.shape[1], band)
    if HAVE_NUMBA:
        out = np.empty(descriptors.shape[0], np.float64)
        _l2_kernel(query, descriptors, start, stop, out)
        return out
    d = descriptors[:, start:stop] - query[start:stop][None, :]
    return np.sqrt(np.einsum("ij,ij->i", d, d, dtype=np.float64))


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
