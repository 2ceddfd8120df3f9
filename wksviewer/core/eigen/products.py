"""A sparse matrix times a block of vectors, on both cores.

SciPy's sparse × dense product runs in one thread at about one flop per nanosecond here; the
solver forms ``L X`` for every basis vector (the projected matrix ``Vᵀ L V``), for residual
estimates and for the certificate's residuals. This kernel walks the rows of a CSR matrix once
for the whole block (the block's rows are contiguous), in two halves at once. Without the
kernel (``kernels=False``, small problems) SciPy's product serves.
"""

from __future__ import annotations

import numba
import numpy as np
import scipy.sparse as sp

from .threads import in_parallel

__all__ = ["BlockProduct"]

#: Below this many nonzeros times columns one thread does the product (two cost more).
PARALLEL_PRODUCT_MIN = 2_000_000


@numba.njit(cache=True, nogil=True)
def _csr_times_block(indptr, indices, data, X, out, first, stop):
    b = X.shape[1]
    for i in range(first, stop):
        for q in range(b):
            out[i, q] = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            v = data[p]
            for q in range(b):
                out[i, q] += v * X[j, q]


class BlockProduct:
    """``matrix @ X`` for dense blocks ``X`` (n, b): C-ordered (n, b) float64 results, by the
    kernel or, with ``kernels=False``, by SciPy (no numba kernel is loaded or compiled)."""

    def __init__(self, matrix: sp.spmatrix, parallel: bool = True, kernels: bool = True):
        self.parallel = parallel
        matrix = sp.csr_matrix(matrix, dtype=np.float64)
        matrix.sort_indices()
        self.shape = matrix.shape
        self._matrix = None if kernels else matrix
        self._indptr = matrix.indptr.astype(np.int64)
        self._indices = matrix.indices.astype(np.int64)
        self._data = matrix.data
        self._middle = int(np.searchsorted(self._indptr, self._indptr[-1] // 2))

    def __matmul__(self, X: np.ndarray) -> np.ndarray:
        X = np.ascontiguousarray(X, dtype=np.float64)
        one = X.ndim == 1
        if one:
            X = X[:, None]
        rows = self.shape[0]
        if self._matrix is not None:
            out = np.ascontiguousarray(self._matrix @ X)
            return out[:, 0] if one else out
        out = np.empty((rows, X.shape[1]))
        arrays = (self._indptr, self._indices, self._data, X, out)
        middle = min(max(self._middle, 0), rows)
        if (not self.parallel or self._data.size * X.shape[1] < PARALLEL_PRODUCT_MIN
                or not 0 < middle < rows):
            _csr_times_block(*arrays, 0, rows)
        else:
            in_parallel(lambda: _csr_times_block(*arrays, 0, middle),
                        lambda: _csr_times_block(*arrays, middle, rows))
        return out[:, 0] if one else out
