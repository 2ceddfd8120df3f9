"""Distances between point descriptors, and best-k matches.

* :func:`wks_distance` is eq. (11): ``d(x, y) = Σ_e |(a − b)/(a + b)|·δ`` over the energies of
  a band, with 0/0 read as 0 (both signatures zero: no difference).
* :func:`l2_distance` is the Euclidean distance over the same band (used for the HKS, as in
  Sun et al.).

Both take the descriptor of one query point and a matrix of descriptors and run in parallel
(numba; numpy while the kernels load, see :func:`defer_kernels`); a float32 matrix is
computed in float32 (the pick path in the app passes one).
:func:`rank_of` is the project's one rank convention: the number of vertices ahead of a vertex
in (distance, index) order, 0 for the best match (the app shows rank + 1).
"""

from __future__ import annotations

import threading

import numpy as np

__all__ = ["wks_distance", "l2_distance", "feature_distance", "best_matches", "rank_of",
           "band_slice", "METRICS", "load_kernels", "load_kernels_in_background",
           "defer_kernels", "kernels_loaded"]

METRICS = ("wks", "l2")

# The numba kernels (:mod:`._distance_kernels`) load on the first call, unless a program that
# must not wait for them (the viewer at start: numba's import and the kernels' load take half
# a second, their compile on a fresh install seconds) calls defer_kernels(): then numpy
# computes the same sums (to float rounding: tests/core/test_distance.py) until
# load_kernels_in_background() has them.
_kernels = None
_lock = threading.Lock()
_deferred = False
#: Rows per block of the numpy path (its temporaries stay a few MB).
_NUMPY_BLOCK = 16384


def load_kernels():
    """Import the numba kernels and load them for float32 and float64 (from numba's cache;
    compiled if it has none). Thread safe; returns the kernels' module."""
    global _kernels
    with _lock:
        if _kernels is None:
            from . import _distance_kernels

            _distance_kernels.compile_all()
            _kernels = _distance_kernels
    return _kernels


def defer_kernels() -> None:
    """Compute with numpy, never waiting for numba, until :func:`load_kernels_in_background`
    (or :func:`load_kernels`) has loaded the kernels."""
    global _deferred
    _deferred = True


def load_kernels_in_background() -> threading.Thread:
    """:func:`load_kernels` in a daemon thread (calls meanwhile are computed with numpy if
    :func:`defer_kernels` was called, else they wait for the same load)."""
    thread = threading.Thread(target=load_kernels, name="wksviewer kernels", daemon=True)
    thread.start()
    return thread


def kernels_loaded() -> bool:
    """Whether distances are computed by the numba kernels now."""
    return _kernels is not None


def _loaded_kernels():
    """The kernels' module, or None when they are deferred and not loaded yet (numpy then)."""
    if _kernels is not None or _deferred:
        return _kernels
    return load_kernels()


def _blocks(n: int):
    for first in range(0, n, _NUMPY_BLOCK):
        yield slice(first, min(first + _NUMPY_BLOCK, n))


def _wks_numpy(query, descriptors, start, stop, delta, out):
    # the kernel's sums in the input's precision, in numpy (another order of summation)
    a = query[start:stop]
    tiny = descriptors.dtype.type(1e-30)
    for rows in _blocks(descriptors.shape[0]):
        b = descriptors[rows, start:stop]
        terms = np.abs(a - b)
        terms /= a + b + tiny
        out[rows] = terms.sum(axis=1)
    out *= delta


def _l2_numpy(query, descriptors, start, stop, out):
    a = query[start:stop]
    for rows in _blocks(descriptors.shape[0]):
        d = a - descriptors[rows, start:stop]
        d *= d
        out[rows] = np.sqrt(d.sum(axis=1))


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
    kernels = _loaded_kernels()
    if kernels is None:
        _wks_numpy(query, descriptors, start, stop, float(delta), out)
    else:
        kernels.wks_kernel(query, descriptors, start, stop, float(delta), out)
    return out


def l2_distance(query: np.ndarray, descriptors: np.ndarray, band=None) -> np.ndarray:
    """Euclidean distance from one descriptor to many over a band of columns. (n,) float64."""
    query, descriptors = _prepare(query, descriptors)
    start, stop = band_slice(descriptors.shape[1], band)
    out = np.empty(descriptors.shape[0], np.float64)
    kernels = _loaded_kernels()
    if kernels is None:
        _l2_numpy(query, descriptors, start, stop, out)
    else:
        kernels.l2_kernel(query, descriptors, start, stop, out)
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
