"""Solves with a sparse LDLᵀ factorization of ``L − σM``, a block of right-hand sides at once.

SuperLU factorizes (in a fill-reducing order, without off-diagonal pivots). Its triangular
factors are cut into supernodes, runs of columns with one structure, held as dense blocks, and
applied to whole blocks of vectors by numba kernels that hand the wide supernodes to BLAS
(SciPy's own ``SuperLU.solve`` is several times slower per right-hand side on large factors).
The two independent halves of the elimination tree below the top separator are solved on two
cores at once. Without the kernels (``kernels=False``, what the solver asks for on small
problems, see :data:`.fast.KERNELS_MIN`) SuperLU's own solve applies the factors.
"""

from __future__ import annotations

from typing import Optional

import numba
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..progress import CancelFn, check_cancel
from .threads import in_parallel, serial_blas

__all__ = ["Factorization", "superlu", "kernels_loaded", "PARALLEL_SOLVE_MIN"]



@numba.njit(cache=True)
def _supernode_layout(l_ptr, l_idx):
    """Supernodes of a unit lower triangular factor (strict part, CSC, sorted rows):
    runs of columns c0 … c1−1 where each column's rows are the next column's plus that
    column itself. Returns their first columns, the offsets of their dense blocks and of
    their row lists."""
    n = l_ptr.shape[0] - 1
    starts = np.empty(n + 1, np.int64)
    count = 0
    starts[0] = 0
    for j in range(n - 1):
        a0, a1 = l_ptr[j], l_ptr[j + 1]
        b0, b1 = l_ptr[j + 1], l_ptr[j + 2]
        same = (a1 - a0) == (b1 - b0) + 1 and a1 > a0 and l_idx[a0] == j + 1
        if same:
            for t in range(b1 - b0):
                if l_idx[a0 + 1 + t] != l_idx[b0 + t]:
                    same = False
                    break
        if not same:
            count += 1
            starts[count] = j + 1
    count += 1
    starts[count] = n
    starts = starts[:count + 1].copy()
    offsets = np.empty(count + 1, np.int64)
    row_offsets = np.empty(count + 1, np.int64)
    offsets[0] = 0
    row_offsets[0] = 0
    for s in range(count):
        c0, c1 = starts[s], starts[s + 1]
        w = c1 - c0
        r = l_ptr[c1] - l_ptr[c1 - 1]
        offsets[s + 1] = offsets[s] + (w + r) * w
        row_offsets[s + 1] = row_offsets[s] + r
    return starts, offsets, row_offsets


@numba.njit(cache=True)
def _supernode_fill(starts, offsets, row_offsets, ptr, idx, val):
    """One dense (w + r) × w block per supernode of width w with r rows R below it, from a
    strict triangle whose columns (L, CSC) or rows (U, CSR) have that supernode structure:
    entry [a, b] is the factor's entry (c0 + a, c0 + b) of L, or (c0 + b, c0 + a) of U, with
    a ≥ w meaning row R[a − w]. Also returns the rows R of all supernodes, concatenated."""
    count = starts.shape[0] - 1
    blocks = np.zeros(offsets[count])
    rows = np.empty(row_offsets[count], np.int64)
    for s in range(count):
        c0, c1 = starts[s], starts[s + 1]
        w = c1 - c0
        off = offsets[s]
        last = c1 - 1
        p0 = ptr[last]
        r = ptr[last + 1] - p0
        for t in range(r):
            rows[row_offsets[s] + t] = idx[p0 + t]
        for jj in range(w):
            c = c0 + jj
            q0 = ptr[c]
            inside = last - c
            for t in range(ptr[c + 1] - q0):
                a = (c + 1 + t - c0) if t < inside else (w + t - inside)
                blocks[off + a * w + jj] = val[q0 + t]
    return blocks, rows


@numba.njit(cache=True, nogil=True)
def _forward_kernel(starts, offsets, row_offsets, rows, lower, y, first, stop, split,
                    spill, wide):
    # L y = y in place over supernodes first … stop − 1. Updates of rows at or after
    # `split` are added to spill[row − split] instead (to be subtracted from y later), so
    # that two independent subtrees can be eliminated at once. The factor is held as
    # dense supernode blocks: for a supernode of width at least `wide` the update of the
    # rows below it is a matrix product in BLAS, one random access per row and supernode
    # instead of one per nonzero.
    b = y.shape[1]
    acc = np.empty(b)
    for s in range(first, stop):
        c0 = starts[s]
        w = starts[s + 1] - c0
        off = offsets[s]
        r0 = row_offsets[s]
        r = row_offsets[s + 1] - r0
        for jj in range(w):
            for ii in range(jj + 1, w):
                v = lower[off + ii * w + jj]
                for q in range(b):
                    y[c0 + ii, q] -= v * y[c0 + jj, q]
        if w >= wide and r > 0:
            block = lower[off + w * w:off + (w + r) * w].reshape((r, w))
            update = np.dot(block, y[c0:c0 + w])
            for p in range(r):
                row = rows[r0 + p]
                if row >= split:
                    for q in range(b):
                        spill[row - split, q] += update[p, q]
                else:
                    for q in range(b):
                        y[row, q] -= update[p, q]
        else:
            for p in range(r):
                base = off + (w + p) * w
                for q in range(b):
                    acc[q] = 0.0
                for jj in range(w):
                    v = lower[base + jj]
                    for q in range(b):
                        acc[q] += v * y[c0 + jj, q]
                row = rows[r0 + p]
                if row >= split:
                    for q in range(b):
                        spill[row - split, q] += acc[q]
                else:
                    for q in range(b):
                        y[row, q] -= acc[q]


@numba.njit(cache=True, nogil=True)
def _backward_kernel(starts, offsets, row_offsets, rows, upper, u_diag, y, first, stop,
                     wide):
    # U y = y in place over supernodes stop − 1 … first; reads only rows of later
    # supernodes (their ancestors), so independent subtrees may run at once
    b = y.shape[1]
    acc = np.empty(b)
    for s in range(stop - 1, first - 1, -1):
        c0 = starts[s]
        w = starts[s + 1] - c0
        off = offsets[s]
        r0 = row_offsets[s]
        r = row_offsets[s + 1] - r0
        if w >= wide and r > 0:
            gathered = np.empty((r, b))
            for p in range(r):
                row = rows[r0 + p]
                for q in range(b):
                    gathered[p, q] = y[row, q]
            block = upper[off + w * w:off + (w + r) * w].reshape((r, w))
            update = np.dot(block.T, gathered)
            for jj in range(w):
                for q in range(b):
                    y[c0 + jj, q] -= update[jj, q]
        else:
            for p in range(r):
                base = off + (w + p) * w
                row = rows[r0 + p]
                for q in range(b):
                    acc[q] = y[row, q]
                for jj in range(w):
                    v = upper[base + jj]
                    for q in range(b):
                        y[c0 + jj, q] -= v * acc[q]
        for jj in range(w - 1, -1, -1):
            inverse = 1.0 / u_diag[c0 + jj]
            for q in range(b):
                y[c0 + jj, q] *= inverse
            for ii in range(jj):
                v = upper[off + jj * w + ii]
                for q in range(b):
                    y[c0 + ii, q] -= v * y[c0 + jj, q]


def kernels_loaded() -> bool:
    """Whether this process has the solve kernels loaded (compiled or read from numba's cache)."""
    return bool(_forward_kernel.signatures)


def superlu(matrix: sp.csc_matrix, order: Optional[np.ndarray] = None):
    # Symmetric mode: one fill-reducing ordering for rows and columns and the diagonal always
    # taken as pivot (threshold 0), i.e. A = P L D Lᵀ Pᵀ with U = D Lᵀ. Where a zero pivot
    # forces an off-diagonal one, perm_r differs from perm_c. With `order`, SuperLU factorizes
    # matrix[order][:, order] as it stands.
    if order is not None:
        return spla.splu(sp.csc_matrix(matrix[order][:, order]), permc_spec="NATURAL",
                         diag_pivot_thresh=0.0, options={"SymmetricMode": True})
    return spla.splu(matrix, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                     options={"SymmetricMode": True})


class Factorization:
    """``(L − σM)⁻¹`` applied to blocks, from SuperLU's factors (of ``matrix[order][:, order]``
    with an ``order``): by the supernodal kernels, or with ``kernels=False`` by SuperLU's own
    solve (no numba kernel is loaded or compiled)."""

    def __init__(self, matrix: sp.csc_matrix, order: Optional[np.ndarray] = None,
                 parallel: bool = True, kernels: bool = True):
        lu = superlu(matrix, order)
        #: solve the two independent halves at once (where the factor splits)
        self.parallel = parallel
        self.n = matrix.shape[0]
        self._order = order
        self._supernodes = None
        self._lu = lu
        self._split = None
        if not kernels:
            return
        lower = sp.tril(lu.L, -1, format="csc")
        upper = sp.triu(lu.U, 1, format="csr")
        lower.sort_indices()
        upper.sort_indices()
        if (np.array_equal(lower.indptr, upper.indptr)
                and np.array_equal(lower.indices, upper.indices)):
            # the rows of U have the structure of the columns of L (a symmetric
            # factorization, always so for L − σ₀M): supernodes of one serve the other.
            # Otherwise (an off-diagonal pivot changed the structure) SuperLU solves.
            ptr = lower.indptr.astype(np.int64)
            idx = lower.indices.astype(np.int64)
            starts, offsets, row_offsets = _supernode_layout(ptr, idx)
            l_blocks, rows = _supernode_fill(starts, offsets, row_offsets, ptr, idx,
                                             lower.data)
            u_blocks, _ = _supernode_fill(starts, offsets, row_offsets, ptr,
                                          upper.indices.astype(np.int64), upper.data)
            row_perm = np.asarray(lu.perm_r, dtype=np.int64)
            col_perm = np.asarray(lu.perm_c, dtype=np.int64)
            if order is not None:
                # the kernel reads row i of the right-hand side into row_perm[i] and
                # writes row i of the solution from col_perm[i]: compose with `order`
                inverse = np.empty_like(order)
                inverse[order] = np.arange(order.size)
                row_perm, col_perm = row_perm[inverse], col_perm[inverse]
            self._supernodes = (starts, offsets, row_offsets, rows, l_blocks, u_blocks,
                                np.ascontiguousarray(lu.U.diagonal()),
                                np.ascontiguousarray(row_perm),
                                np.ascontiguousarray(col_perm))
            self._split = _independent_halves(starts, offsets, row_offsets, rows)
            self._lu = None  # SuperLU's own copy of the factors is freed

    def backward_error(self, matrix: sp.spmatrix, rng: np.random.Generator) -> float:
        """Normwise backward error ``‖A y − b‖∞ / (‖A‖∞ ‖y‖∞ + ‖b‖∞)`` of a solve with a random
        right-hand side: without pivoting, an indefinite ``L − σM`` can meet a small pivot,
        and then this is large."""
        x = rng.standard_normal((self.n, 1))
        b = matrix @ x
        y = self.solve(b, None)
        scale = abs(matrix).sum(axis=1).max() * np.abs(y).max() + np.abs(b).max()
        return float(np.abs(matrix @ y - b).max() / scale)

    def solve(self, rhs: np.ndarray, cancel: Optional[CancelFn]) -> np.ndarray:
        """``(n, b)`` solutions, Fortran-ordered (see orthogonalization.subtract_product);
        cancel is checked between groups of at most 16 vectors."""
        rhs = np.ascontiguousarray(rhs, dtype=np.float64)
        out = np.empty(rhs.shape, order="F")
        b = rhs.shape[1]
        for start in range(0, b, 16):
            check_cancel(cancel)
            stop = min(b, start + 16)
            if self._supernodes is not None:
                out[:, start:stop] = self._supernodal_solve(rhs[:, start:stop])
            elif self._order is not None:
                out[self._order, start:stop] = self._lu.solve(
                    np.ascontiguousarray(rhs[self._order, start:stop]))
            else:
                out[:, start:stop] = self._lu.solve(rhs[:, start:stop])
        return out

    def _supernodal_solve(self, rhs: np.ndarray) -> np.ndarray:
        starts, offsets, row_offsets, rows, lower, upper, diagonal, row_perm, col_perm = \
            self._supernodes
        n, b = rhs.shape
        count = starts.size - 1
        y = np.empty((n, b))
        y[row_perm] = rhs
        structure = (starts, offsets, row_offsets, rows)
        with serial_blas():
            if self._split is None or not self.parallel:
                _forward_kernel(*structure, lower, y, 0, count, n, np.empty((0, b)), 4)
                _backward_kernel(*structure, upper, diagonal, y, 0, count, 4)
            else:
                # two independent subtrees at once (one per core), then their common
                # ancestors, the top separator, alone; backwards in the opposite order
                middle, top = self._split
                row = starts[top]
                spills = [np.zeros((n - row, b)), np.zeros((n - row, b))]
                in_parallel(
                    lambda: _forward_kernel(*structure, lower, y, 0, middle, row, spills[0], 4),
                    lambda: _forward_kernel(*structure, lower, y, middle, top, row, spills[1],
                                            4))
                y[row:] -= spills[0]
                y[row:] -= spills[1]
                _forward_kernel(*structure, lower, y, top, count, n, np.empty((0, b)), 4)
                _backward_kernel(*structure, upper, diagonal, y, top, count, 4)
                in_parallel(
                    lambda: _backward_kernel(*structure, upper, diagonal, y, 0, middle, 4),
                    lambda: _backward_kernel(*structure, upper, diagonal, y, middle, top, 4))
        return y[col_perm]


#: Factors with fewer block entries are solved in one thread (two cost more than they gain).
PARALLEL_SOLVE_MIN = 200_000


def _independent_halves(starts, offsets, row_offsets, rows) -> Optional[tuple]:
    """Where the factor's supernodes split into two independent halves and their ancestors.

    SuperLU orders the columns in a postorder of the elimination tree, so every subtree is a
    run of consecutive supernodes. Below the root's chain (the top separator of a nested
    dissection, ``top … count − 1``) lie independent subtrees, one after the other; they are
    cut at ``middle`` into two runs of about equal size. Nothing in one run updates the other;
    both update the top. Returns ``(middle, top)``, or None when the factor is small or does
    not split evenly.
    """
    count = starts.size - 1
    sizes = np.diff(offsets)
    if count < 3 or sizes.sum() < PARALLEL_SOLVE_MIN:
        return None
    column_owner = np.repeat(np.arange(count), np.diff(starts))
    below = np.diff(row_offsets) > 0
    parent = np.full(count, -1, dtype=np.int64)
    parent[below] = column_owner[rows[row_offsets[:-1][below]]]
    children = np.bincount(parent[parent >= 0], minlength=count)
    top = count - 1
    while top > 0 and children[top] == 1 and parent[top - 1] == top:
        top -= 1
    roots = np.flatnonzero((parent[:top] >= top) | (parent[:top] < 0))
    if roots.size < 2:
        return None
    first = np.arange(count)
    for s in range(top):  # parents come after their children
        if parent[s] >= 0 and first[s] < first[parent[s]]:
            first[parent[s]] = first[s]
    # the subtrees must tile 0 … top − 1 (a postorder); otherwise no split is trusted
    if first[roots[0]] != 0 or roots[-1] != top - 1 or \
            not np.array_equal(first[roots[1:]], roots[:-1] + 1):
        return None
    weight = np.cumsum(sizes)
    ends = roots + 1
    middle = int(ends[np.argmin(np.abs(weight[roots] - 0.5 * weight[top - 1]))])
    halves = weight[middle - 1], weight[top - 1] - weight[middle - 1]
    if middle >= top or min(halves) < 0.2 * weight[-1]:
        return None
    return middle, top
