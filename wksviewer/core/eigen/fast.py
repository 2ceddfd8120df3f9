"""A fast, certified solver for the lowest eigenpairs of ``L φ = λ M φ``.

Block shift-invert Krylov with full M-orthogonalization in level-3 BLAS, Rayleigh–Ritz on the
projected operator, and a certificate at the end:

1. One sparse factorization of ``L − σ₀M`` (σ₀ slightly negative, so it is positive definite)
   with SuperLU, in a nested-dissection order (METIS, when pymetis is installed). Its
   triangular factors, cut into supernodes (runs of columns with one structure, dense
   blocks), are applied to whole blocks of vectors by numba kernels that hand the wide
   supernodes to BLAS (SciPy's own ``SuperLU.solve`` is several times slower per right-hand
   side); the two independent halves below the top separator are solved on two cores at once.
2. The block Krylov basis ``V`` of ``OP = (L − σ₀M)⁻¹M`` grows block by block; every new block
   is M-orthogonalized against the two blocks before it twice, then against all of ``V``
   (classical Gram–Schmidt; a pass that finds only rounding is not applied, one that removes
   more than half of a column is repeated, and the block after one that removed something is
   first only probed, see :class:`_Sweeps`), and then within itself (SVQB, Stathopoulos & Wu
   2002). This replaces ARPACK's level-2 re-orthogonalization of a 2k+1-vector basis by
   matrix–matrix products.
3. The Gram–Schmidt coefficients are ``T = Vᵀ M OP V``; its largest eigenvalues θ give Ritz
   values ``λ = σ₀ + 1/θ`` and cheap residual estimates from the Krylov relation.
4. Certificate, computed explicitly on the returned vectors ``X``:

   - residuals ``η_i = ‖L x_i − ρ_i M x_i‖_{M⁻¹}`` with Rayleigh quotients ``ρ_i`` and
     ``‖x_i‖_M = 1``, each at most RESIDUAL_LIMIT·ρ_i; every interval ``[ρ_i − η_i, ρ_i + η_i]``
     holds an eigenvalue;
   - ``‖XᵀMX − I‖_∞`` small, so the ``j`` pairs are ``j`` distinct eigenpairs;
   - Sylvester's law of inertia: the number of negative pivots of an LDLᵀ factorization of
     ``L − σ_c M``, with σ_c in a clear gap just above the returned eigenvalues, is the number
     of eigenvalues below σ_c; it must equal ``j``. So none is missing or doubled, even when
     the k-th eigenvalue sits inside a degenerate cluster (the gap is then searched above the
     whole cluster);
   - the eigenvalue error: with one eigenvalue per interval, the i-th is the only one between
     its neighbours' intervals, and Kato–Temple bounds ``|λ_i − ρ_i|`` by ``η_i² / g_i`` (g_i
     the distance to them); where intervals overlap (clusters) the bound is η_i. Every bound
     must be at most ``tolerance · ρ_i``.

Whatever cannot be certified raises :class:`CertificationError`;
:func:`wksviewer.core.eigensolvers.solve_lowest` then falls back to SciPy's ``eigsh`` with a
:class:`CertificationWarning`.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import math
import os
import subprocess
import sys
import tempfile
import threading
from dataclasses import dataclass
from typing import Optional

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..progress import CancelFn, ProgressFn, check_cancel, no_progress

try:  # optional: a better fill-reducing ordering than SuperLU's own
    import pymetis
except ImportError:  # pragma: no cover - exercised only without pymetis
    pymetis = None

try:
    from threadpoolctl import ThreadpoolController
except ImportError:  # pragma: no cover - threadpoolctl is a dependency
    ThreadpoolController = None

__all__ = ["fast_lowest", "CertificationError", "CertificationWarning", "Certificate",
           "HAVE_NUMBA"]


class CertificationError(RuntimeError):
    """The fast solver could not prove its result; ``reason`` says why in a few words."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


class CertificationWarning(UserWarning):
    """The fast eigensolver could not certify its result and SciPy's eigsh was used instead."""


@dataclass(frozen=True)
class Certificate:
    """What :func:`fast_lowest` proved about its result (``info`` of the last call).

    Attributes
    ----------
    count_shift : float
        σ_c of the inertia count.
    count_below : int
        Eigenvalues below σ_c according to the inertia of ``L − σ_c M``.
    returned_below : int
        Computed eigenpairs below σ_c (at least ``k``); equal to ``count_below``.
    max_relative_residual : float
        ``max_i η_i / ρ_i`` (M⁻¹-norm residual over Rayleigh quotient).
    orthogonality : float
        ``‖XᵀMX − I‖_∞`` of the computed eigenvectors.
    basis_size : int
        Krylov basis dimension used.
    solves : int
        Linear solves with the factorization of ``L − σ₀M`` (one per vector).
    max_relative_error : float
        Largest certified bound on ``|λ_i − ρ_i| / ρ_i`` (see :func:`_error_bounds`).
    """

    count_shift: float
    count_below: int
    returned_below: int
    max_relative_residual: float
    orthogonality: float
    basis_size: int
    solves: int
    max_relative_error: float = 0.0


#: Relative M⁻¹-norm residual every returned pair must reach; it bounds the relative
#: eigenvalue error (a rigorous bound, usually pessimistic by many orders of magnitude:
#: measured errors are 1e-13). Rounding puts a floor of about eps·λ_max/λ under it, which
#: reached 1.1e-9 for λ₁ of a 50k-vertex torus, so 1e-9 would refuse good results there.
TOLERANCE = 1e-8
#: Largest relative residual η_i / ρ_i a returned pair may have. The eigenvalue error is
#: certified separately (``tolerance``): by η_i itself or, where the neighbouring eigenvalues
#: are known to keep a gap g_i, by the Kato–Temple bound η_i² / g_i, which is far smaller.
RESIDUAL_LIMIT = 1e-6
#: A full Gram–Schmidt pass whose coefficients are all below this share of the block's norm
#: is not applied: after the local passes what is left in span(V) is rounding (measured
#: 5e-14 at 20k vertices), and the update is half the cost of the pass. The residuals this
#: leaves (1.6e-8 at 50k vertices, k = 300) are certified like any others.
NEGLIGIBLE = 1e-12
#: Relative gap between consecutive eigenvalues that may hold the inertia shift σ_c.
GAP = 1e-5
#: Largest tolerated ‖XᵀMX − I‖_∞.
ORTHOGONALITY = 1e-8
#: Largest tolerated backward error of the inertia factorization.
BACKWARD_ERROR = 1e-10

try:  # numba is a dependency; without it SciPy's slower SuperLU.solve is used
    import numba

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

    HAVE_NUMBA = True
except Exception:  # pragma: no cover - exercised only without numba
    HAVE_NUMBA = False


_controller = None


def _serial_blas():
    """A context with one BLAS thread, for the many small dense operations.

    Measured here (2 cores shared with other jobs): a 16-column SVQB took 0.4 s with two
    OpenBLAS threads and 2 ms with one, and the whole solve went from 66 s to 3 s, because
    threads that wait for each other on tiny products lose their time slices. Large
    products (the basis against a block) keep the default thread count.
    """
    global _controller
    if ThreadpoolController is None:  # pragma: no cover
        return contextlib.nullcontext()
    if _controller is None:
        _controller = ThreadpoolController()
    return _controller.limit(limits=1, user_api="blas")


#: Graphs with at least this many vertices are ordered in a child process when a cancel is
#: asked for: METIS holds the GIL (about 1 s at 150k vertices), so in this process no cancel
#: could be seen meanwhile. Starting the child costs about 0.2 s.
ORDER_IN_CHILD_MIN = 80_000

_ORDER_CHILD = """
import sys
import numpy as np
import pymetis
graph = np.load(sys.argv[1])
order, _ = pymetis.nested_dissection(
    pymetis.CSRAdjacency(graph["indptr"], graph["indices"]), options=pymetis.Options(seed=0))
np.save(sys.argv[2], np.asarray(order, dtype=np.int64))
"""


def fill_reducing_order(matrix: sp.spmatrix, cancel: Optional[CancelFn] = None
                        ) -> Optional[np.ndarray]:
    """A nested-dissection ordering (METIS) of the graph of a symmetric sparse matrix.

    Returns ``order`` with ``matrix[order][:, order]`` the matrix to factorize, or None
    without pymetis (SuperLU then orders by minimum degree). On a mesh Laplacian it leaves a
    quarter less fill than SuperLU's minimum degree of AᵀA (measured at 50k vertices:
    2.2 against 2.9 million nonzeros in L), so the factorization is about twice as fast and
    every solve faster; one ordering serves every shift. With ``cancel``, large graphs are
    ordered in a child process that a cancel stops (see ORDER_IN_CHILD_MIN).
    """
    if pymetis is None or matrix.shape[0] < 2:
        return None
    graph = sp.csr_matrix(matrix, copy=True)
    graph.setdiag(0)
    graph.eliminate_zeros()
    if graph.nnz == 0:
        return None
    indptr, indices = graph.indptr.astype(np.int32), graph.indices.astype(np.int32)
    if cancel is not None and matrix.shape[0] >= ORDER_IN_CHILD_MIN:
        order = _order_in_child(indptr, indices, cancel)
        if order is not None:
            return order
    order, _ = pymetis.nested_dissection(pymetis.CSRAdjacency(indptr, indices),
                                         options=pymetis.Options(seed=0))
    return np.asarray(order, dtype=np.int64)


def _order_in_child(indptr, indices, cancel: CancelFn) -> Optional[np.ndarray]:
    """METIS in a child Python, polled for ``cancel`` (killed on it); None if the child
    cannot run or fails, so that the caller orders in this process instead."""
    with tempfile.TemporaryDirectory(prefix="wksviewer-order-") as folder:
        graph, result = os.path.join(folder, "graph.npz"), os.path.join(folder, "order.npy")
        np.savez(graph, indptr=indptr, indices=indices)
        try:
            child = subprocess.Popen([sys.executable, "-c", _ORDER_CHILD, graph, result],
                                     stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL)
        except OSError:
            return None
        try:
            while child.poll() is None:
                check_cancel(cancel)
                try:
                    child.wait(timeout=0.05)
                except subprocess.TimeoutExpired:
                    pass
        finally:
            if child.poll() is None:
                child.kill()
                child.wait()
        if child.returncode != 0 or not os.path.exists(result):
            return None
        order = np.load(result)
    if order.shape != (indptr.size - 1,):
        return None
    return order


def _superlu(matrix: sp.csc_matrix, order: Optional[np.ndarray] = None):
    # Symmetric mode: one fill-reducing ordering for rows and columns and the diagonal always
    # taken as pivot (threshold 0), i.e. A = P L D Lᵀ Pᵀ with U = D Lᵀ. Where a zero pivot
    # forces an off-diagonal one, perm_r differs from perm_c. With `order`, SuperLU factorizes
    # matrix[order][:, order] as it stands.
    if order is not None:
        return spla.splu(sp.csc_matrix(matrix[order][:, order]), permc_spec="NATURAL",
                         diag_pivot_thresh=0.0, options={"SymmetricMode": True})
    return spla.splu(matrix, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                     options={"SymmetricMode": True})


class _Factorization:
    """``(L − σM)⁻¹`` applied to blocks, from SuperLU's factors (of ``matrix[order][:, order]``
    with an ``order``)."""

    def __init__(self, matrix: sp.csc_matrix, order: Optional[np.ndarray] = None):
        lu = _superlu(matrix, order)
        self.n = matrix.shape[0]
        self._order = order
        self._supernodes = None
        self._lu = lu
        if HAVE_NUMBA:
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

    def solve(self, rhs: np.ndarray, cancel: Optional[CancelFn]) -> np.ndarray:
        """``(n, b)`` solutions, Fortran-ordered (see _subtract_product); cancel is checked
        between groups of at most 16 vectors."""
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
        with _serial_blas():
            if self._split is None:
                _forward_kernel(*structure, lower, y, 0, count, n, np.empty((0, b)), 4)
                _backward_kernel(*structure, upper, diagonal, y, 0, count, 4)
            else:
                # two independent subtrees at once (one per core), then their common
                # ancestors, the top separator, alone; backwards in the opposite order
                middle, top = self._split
                row = starts[top]
                spills = [np.zeros((n - row, b)), np.zeros((n - row, b))]
                _in_parallel(
                    lambda: _forward_kernel(*structure, lower, y, 0, middle, row, spills[0], 4),
                    lambda: _forward_kernel(*structure, lower, y, middle, top, row, spills[1],
                                            4))
                y[row:] -= spills[0]
                y[row:] -= spills[1]
                _forward_kernel(*structure, lower, y, top, count, n, np.empty((0, b)), 4)
                _backward_kernel(*structure, upper, diagonal, y, top, count, 4)
                _in_parallel(
                    lambda: _backward_kernel(*structure, upper, diagonal, y, 0, middle, 4),
                    lambda: _backward_kernel(*structure, upper, diagonal, y, middle, top, 4))
        return y[col_perm]


#: Factors with fewer block entries are solved in one thread (two cost more than they gain).
PARALLEL_SOLVE_MIN = 200_000

_helper = None


def _in_parallel(first, second):
    """Run ``first()`` in a helper thread and ``second()`` here (both release the GIL)."""
    global _helper
    if _helper is None:
        _helper = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="wksviewer-solve")
    future = _helper.submit(first)
    try:
        second()
    finally:
        error = future.exception()
    if error is not None:
        raise error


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


def count_below(stiffness: sp.spmatrix, mass: np.ndarray, shift: float,
                rng: Optional[np.random.Generator] = None,
                order: Optional[np.ndarray] = None) -> int:
    """Number of eigenvalues of ``L φ = λ M φ`` below ``shift`` (Sylvester's law of inertia).

    Counts the negative pivots of a symmetric (diagonal-pivot) factorization of ``L − σM``.

    Raises
    ------
    CertificationError
        If the factorization had to pivot off the diagonal (then it is no congruence) or its
        backward error on a random system is too large to trust the signs.
    """
    matrix = (stiffness - shift * sp.diags(mass)).tocsc()
    lu = _superlu(matrix, order)  # with an order, of a congruent matrix: the same inertia
    if not np.array_equal(lu.perm_r, lu.perm_c):
        raise CertificationError(f"the factorization of L - {shift:.6g} M pivoted off the "
                                 "diagonal, so its inertia is unknown")
    rng = rng or np.random.default_rng(0)
    x = rng.standard_normal(matrix.shape[0])
    b = matrix @ x
    if order is None:
        y = lu.solve(b)
    else:
        y = np.empty_like(b)
        y[order] = lu.solve(b[order])
    scale = abs(matrix).sum(axis=1).max() * np.abs(y).max() + np.abs(b).max()
    error = np.abs(matrix @ y - b).max() / scale
    if not error <= BACKWARD_ERROR:
        raise CertificationError(f"the inertia factorization is unstable (backward error "
                                 f"{error:.1e})")
    return int((lu.U.diagonal() < 0).sum())


def _svqb(W: np.ndarray, mass: np.ndarray, with_condition: bool = False):
    """M-orthonormalize the columns of W within themselves: ``W ≈ Q R``.

    Returns ``Q`` (n, r) and ``R`` (r, b) with r ≤ b; directions whose share of the
    column-normalized Gram matrix is below 1e-12 are dropped (they are numerically in the
    span of the others).
    """
    if W.shape[1] == 0:
        return (W, np.zeros((0, 0)), 1.0) if with_condition else (W, np.zeros((0, 0)))
    gram = W.T @ (mass[:, None] * W)
    gram = 0.5 * (gram + gram.T)
    norms = np.sqrt(np.maximum(np.diag(gram), 0.0))
    live = norms > 0
    scale = np.where(live, 1.0 / np.where(live, norms, 1.0), 0.0)
    s, U = np.linalg.eigh(gram * scale[:, None] * scale[None, :])
    keep = s > 1e-12 * max(s.max(), np.finfo(float).tiny)
    s, U = s[keep], U[:, keep]
    Q = np.empty((W.shape[0], s.size), order="F")  # see _subtract_product
    np.matmul(W, scale[:, None] * U / np.sqrt(s)[None, :], out=Q)
    R = (np.sqrt(s)[:, None] * U.T) * norms[None, :]
    if with_condition:
        return Q, R, float(s.min() / s.max()) if s.size else 1.0
    return Q, R


class _Sweeps:
    """What the full Gram–Schmidt pass of the previous block did.

    Rounding left in a block is amplified by the operator along the converged Ritz vectors,
    the longest converged (the basis's first columns) the most. The full passes therefore
    alternate: a block whose pass removed something is followed by one whose pass finds only
    rounding (measured at 50k vertices, k = 300: at most 4e-13 of the column, against 1e-9 in
    the block after it, every second block from the 20th on). After a pass that removed
    something, the next block is first probed against the basis's first tenth, where any
    amplified error shows first and largest; only if the probe finds something is the rest
    of the basis projected too.
    """

    def __init__(self):
        self.removed_last = False


def _subtract_product(W: np.ndarray, A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``W − A B`` with the product written in Fortran order.

    numpy's OpenBLAS writes a tall n × b product a third faster in Fortran order than in
    numpy's default C order (measured at 50k × 800 × 16: 49 against 71 ms). SciPy's dgemm
    would do it in place, but it is another OpenBLAS whose threads then contend with numpy's.
    """
    product = np.empty(W.shape, order="F")
    np.matmul(A, B, out=product)
    W -= product
    return W


def _orthonormalize(V: np.ndarray, m: int, W: np.ndarray, mass: np.ndarray, recent: int = 0,
                    sweeps: Optional[_Sweeps] = None):
    """M-orthonormalize ``W`` against ``V[:, :m]`` and within itself.

    The last ``recent`` columns of V are projected out first, twice: in a Krylov basis they
    hold almost all of ``W``'s component in span(V) (the block three-term recurrence), so
    one full pass usually suffices after that; a column that still loses more than half of
    its norm in a full pass gets another ("twice is enough"). With ``sweeps``, a block that
    follows a full pass that removed something is only probed (see :class:`_Sweeps`).

    Returns ``Q`` (n, r), ``C`` (m, b), ``R`` (r, b) with ``W ≈ V C + Q R``. Columns that lose
    all but 1e-10 of their norm lie in span(V) to working precision and are dropped. A
    Fortran-ordered float ``W`` is overwritten.
    """
    b = W.shape[1]
    C = np.zeros((m, b))

    def norms(A):
        return np.sqrt(np.einsum("ij,ij,i->j", A, A, mass))

    W = np.asfortranarray(W, dtype=np.float64)  # see _subtract_product
    first = norms(W)
    if m:
        recent = min(recent, m)
        if recent:
            # long and thin (n × 2b): both BLAS threads pay here (1.4 → 1.0 s at 50k, k = 300)
            local = V[:, m - recent:m]
            for _ in range(2):
                step = local.T @ (mass[:, None] * W)
                W = _subtract_product(W, local, step)
                C[m - recent:] += step
        basis = V[:, :m]
        removed_any = False
        for sweep in range(3):
            before = norms(W)
            MW = mass[:, None] * W
            probe = max(2 * b, m // 10)
            if sweep == 0 and sweeps is not None and sweeps.removed_last and probe < m:
                step = basis[:, :probe].T @ MW
                removed = np.sqrt(np.einsum("ij,ij->j", step, step))
                if (removed <= NEGLIGIBLE * before).all():
                    break
                step = np.vstack([step, basis[:, probe:].T @ MW])
            else:
                step = basis.T @ MW
            del MW
            removed = np.sqrt(np.einsum("ij,ij->j", step, step))
            if (removed <= NEGLIGIBLE * before).all():
                break
            removed_any = True
            # what rounding leaves lies mostly along the first columns (the longest
            # converged Ritz directions, as Paige's theory says), so the update stops after
            # the last coefficient above 1e-14 of the column
            significant = np.flatnonzero((np.abs(step) > 1e-14 * before[None, :]).any(axis=1))
            reach = int(significant[-1]) + 1 if significant.size else 0
            W = _subtract_product(W, basis[:, :reach], step[:reach])
            C[:reach] += step[:reach]
            if (norms(W) > 0.5 * before).all():
                break
        if sweeps is not None:
            sweeps.removed_last = removed_any
    after = norms(W)
    alive = after > 1e-10 * np.maximum(first, np.finfo(float).tiny)
    with _serial_blas():
        Q, R_alive, condition = _svqb(W[:, alive], mass, with_condition=True)
        if condition < 1e-4:
            # a second pass repairs the orthonormality lost to an ill-conditioned block
            # (the first leaves errors of about eps/condition)
            Q, R2 = _svqb(Q, mass)
            R_alive = R2 @ R_alive
    R = np.zeros((Q.shape[1], b))
    R[:, alive] = R_alive
    return Q, C, R


def _residuals(stiffness, mass, X, chunk=64, cancel: Optional[CancelFn] = None):
    """Rayleigh quotients and residual norms of the columns of X, a chunk at a time.

    Returns
    -------
    rho : (j,) Rayleigh quotients ``xᵀLx / xᵀMx``
    eta : (j,) ``‖Lx − ρMx‖_{M⁻¹} / ‖x‖_M``
    """
    j = X.shape[1]
    rho, eta = np.empty(j), np.empty(j)
    for start in range(0, j, chunk):
        check_cancel(cancel)  # (1.3 s in all at 150k vertices, k = 300)
        block = X[:, start:start + chunk]
        LX = stiffness @ block
        MX = mass[:, None] * block
        xmx = np.einsum("ij,ij->j", block, MX)
        r = np.einsum("ij,ij->j", block, LX) / xmx
        Rm = LX - MX * r[None, :]
        sl = slice(start, start + block.shape[1])
        rho[sl] = r
        eta[sl] = np.sqrt(np.einsum("ij,ij,i->j", Rm, Rm, 1.0 / mass) / xmx)
    return rho, eta


#: the certificate of the last successful call, for benchmarks and the curious
last_certificate: Optional[Certificate] = None


def _error_bounds(rho: np.ndarray, eta: np.ndarray, top: float) -> np.ndarray:
    """Bounds on ``|λ_i − ρ_i|`` for ascending Rayleigh quotients ρ with residuals η.

    The ρ_i are Ritz values (of orthonormal Ritz vectors) and all eigenvalues below ``top``
    are as many as the ρ_i (the inertia count). The ρ are grouped into clusters whose
    intervals ``[ρ_min − η_C, ρ_max + η_C]``, with ``η_C = (Σ_C η_i²)^½`` bounding the norm of
    the cluster's residual block, are disjoint. Each interval then holds exactly as many
    eigenvalues as its cluster has Ritz values (Kahan), and so the cluster is separated from
    the rest of the spectrum by ``g = min(ρ_min − a, b − ρ_max)``, a and b the neighbouring
    intervals' ends (``b = top`` for the last). Kato–Temple for subspaces gives
    ``|λ_i − ρ_i| ≤ η_C² / g`` where ``g > η_C``; the bound is never above η_C.
    """
    j = rho.size
    # start from single pairs and merge neighbours while their intervals overlap
    starts = list(range(j))
    while True:
        bounds = []
        for s, e in zip(starts, starts[1:] + [j]):
            bounds.append(float(np.sqrt((eta[s:e] ** 2).sum())))
        merged = [starts[0]] if j else []
        for c in range(1, len(starts)):
            end_previous = rho[starts[c] - 1] + bounds[c - 1]
            if rho[starts[c]] - bounds[c] <= end_previous:
                continue  # overlaps the cluster before: same cluster
            merged.append(starts[c])
        if merged == starts:
            break
        starts = merged
    result = np.empty(j)
    ends = starts[1:] + [j]
    for c, (s, e) in enumerate(zip(starts, ends)):
        eta_c = bounds[c]
        a = rho[starts[c - 1]:s].max() + bounds[c - 1] if c else -np.inf
        b = rho[e] - bounds[c + 1] if c + 1 < len(starts) else top
        gap = min(rho[s] - a, b - rho[e - 1])
        result[s:e] = min(eta_c, eta_c ** 2 / gap) if gap > eta_c else eta_c
    return result


def fast_lowest(stiffness: sp.spmatrix, mass: np.ndarray, k: int,
                progress: Optional[ProgressFn] = None, cancel: Optional[CancelFn] = None, *,
                block_size: Optional[int] = None, max_basis: Optional[int] = None,
                tolerance: float = TOLERANCE, seed: int = 0):
    """The ``k`` lowest eigenpairs of ``L φ = λ M φ``, certified (see the module docstring).

    Parameters
    ----------
    stiffness : (n, n) sparse, symmetric positive semi-definite
    mass : (n,) float, positive (the lumped mass matrix's diagonal)
    k : int, 0 < k < n
    progress : callable(fraction, message), optional
        The fraction is the share of the k eigenpairs converged so far.
    cancel : callable() -> bool, optional
        Checked between groups of at most 64 linear solves and between basis blocks.
    block_size : int, optional
        Vectors added to the Krylov basis per step (default from k).
    max_basis : int, optional
        Largest Krylov basis; reaching it without a certificate raises CertificationError.
    tolerance : float
        Largest certified bound on the relative eigenvalue error ``|λ_i − ρ_i| / ρ_i``
        (Kato–Temple where the eigenvalues are apart, the residual ``η_i / ρ_i`` where not).
    seed : int
        Seed of the random starting block (results are reproducible).

    Returns
    -------
    evals : (k,) float64 ascending
    evecs : (n, k) float64, M-orthonormal

    Raises
    ------
    CertificationError
        When the result cannot be certified; nothing uncertified is ever returned.
    wksviewer.core.jobs.Cancelled
    """
    global last_certificate
    progress = progress or no_progress
    stiffness = sp.csc_matrix(stiffness, dtype=np.float64)
    mass = np.asarray(mass, dtype=np.float64)
    n = stiffness.shape[0]
    if stiffness.shape != (n, n) or mass.shape != (n,):
        raise ValueError(f"need an (n, n) stiffness and (n,) mass, got {stiffness.shape} and "
                         f"{mass.shape}")
    if not 0 < k < n:
        raise ValueError(f"need 0 < k < n, got k={k} for n={n}")
    if not (mass > 0).all():
        raise ValueError("the mass must be positive on every unknown")
    rng = np.random.default_rng(seed)
    sweeps = _Sweeps()

    # σ₀ below 0 by about the first non-zero eigenvalue of a sphere of the same area (Weyl:
    # λ_j ≈ 4πj / area). A σ₀ much closer to 0 would blow the zero modes up by 1/|σ₀| in
    # every block and leave their rounding errors in all the others.
    shift = -2.0 * math.pi / float(mass.sum())
    # pairs beyond k: the certificate needs a gap above the k-th, and a cluster there
    # widens the band below (measured at 50k, k = 300: guard 12 → basis 960, 30 → 1008)
    guard = max(8, k // 25)
    wanted = min(k + guard, n - 1)
    # Block Krylov converges in fewer vectors with small blocks, BLAS and the solve kernel
    # are faster with big ones; 16 is the measured balance (5k vertices, k = 100: 376, 496
    # and 736 vectors for blocks of 8, 16 and 32).
    b = block_size or int(min(16, max(4, k // 4)))
    b = max(1, min(b, n))
    if max_basis is None:
        # measured need: wanted + (2 … 3)·b·√wanted vectors
        max_basis = int(wanted + 3.5 * b * math.sqrt(wanted)) + 2 * b
    max_basis = max(1, min(int(max_basis), n))

    check_cancel(cancel)
    progress(0.0, "factorizing L - σM")
    order = _cancellable(lambda: fill_reducing_order(stiffness, cancel), cancel)
    factorization = _cancellable(
        lambda: _Factorization((stiffness - shift * sp.diags(mass)).tocsc(), order), cancel)

    V = np.empty((n, max_basis), order="F")
    T = np.zeros((max_basis, max_basis))
    start, _, _ = _orthonormalize(V, 0, rng.standard_normal((n, b)), mass)
    V[:, :start.shape[1]] = start
    m, last = start.shape[1], start.shape[1]  # basis size, size of the newest block
    solves = 0
    estimate_tolerance = tolerance
    failures = []
    converged = 0
    shown = 0.0  # progress never goes back, even when a failed certificate asks for more
    next_check = min(wanted + b, max_basis)
    previous = None  # (m, log estimate of the last wanted pair) at the previous check
    while True:
        check_cancel(cancel)
        block = V[:, m - last:m]
        # C-ordered: the solve kernel reads a row at a time
        W = factorization.solve(np.multiply(mass[:, None], block, order="C"), cancel)
        solves += last
        Q, C, R = _orthonormalize(V, m, W, mass, recent=2 * b, sweeps=sweeps)
        T[:m, m - last:m] = C
        room = max_basis - m
        if Q.shape[1] < b and room > Q.shape[1]:
            # the Krylov space is (nearly) invariant: continue it with random directions
            extra = min(b - Q.shape[1], room - Q.shape[1])
            V[:, m:m + Q.shape[1]] = Q
            filler, _, _ = _orthonormalize(V, m + Q.shape[1], rng.standard_normal((n, extra)),
                                           mass)
            Q = np.hstack([Q, filler])
            R = np.vstack([R, np.zeros((filler.shape[1], R.shape[1]))])
        full = m + Q.shape[1] > max_basis or Q.shape[1] == 0

        # Rayleigh–Ritz on T = Vᵀ M OP V; residual estimate from OP V = V T + Q R E_lastᵀ.
        # The m×m eigenproblem costs about as much as a block of solves, so it is solved
        # where the convergence of the last wanted pair, extrapolated, says it is worth it.
        if m >= next_check or full:
            nw = min(wanted, m)
            Tm = T[:m, :m]
            Tm = 0.5 * (Tm + Tm.T)
            with _serial_blas():
                theta, Y = scipy.linalg.eigh(Tm, subset_by_index=[m - nw, m - 1],
                                             overwrite_a=True, check_finite=False)
            theta, Y = theta[::-1], Y[:, ::-1]
            estimate = np.linalg.norm(R @ Y[m - last:m, :], axis=0) / np.abs(theta)
            ritz = shift + 1.0 / theta
            good = estimate <= estimate_tolerance
            converged = int(np.argmin(good)) if not good.all() else nw
            shown = max(shown, 0.95 * min(converged, k) / k)
            progress(shown,
                     f"block Krylov: {min(converged, k)} of {k} eigenpairs converged "
                     f"(basis {m})")
            edge = _gap_above(ritz, k, converged)
            if edge is None and converged == nw and wanted < n - 1:
                wanted = min(wanted + guard, n - 1)  # a cluster fills the guard band
            if edge is not None:
                result = _certify(stiffness, mass, V, m, Y, ritz, k, edge, tolerance, rng,
                                  cancel, solves, order)
                if isinstance(result, str):
                    failures.append(result)
                    # the estimate was optimistic: ask it for more and keep building
                    estimate_tolerance /= 100.0
                    if len(failures) >= 3:
                        raise CertificationError("; ".join(failures))
                else:
                    evals, evecs, certificate = result
                    last_certificate = certificate
                    progress(1.0, f"{k} eigenpairs certified (basis {m}, {solves} solves)")
                    return evals, evecs
            # the certificate needs pairs up to k + 1 (a gap above the k-th), not the guard
            tail = math.log(max(estimate[min(k, nw - 1)], 1e-300))
            step = max(b, m // 8)
            if previous is not None and tail < previous[1] and edge is None:
                rate = (previous[1] - tail) / (m - previous[0])
                step = int(np.clip((tail - math.log(estimate_tolerance)) / rate, b, m // 4))
            previous = (m, tail)
            next_check = m + step if edge is None else m + b

        if full:
            reason = (f"no certificate within a Krylov basis of {m} vectors "
                      f"({min(converged, k)} of {k} eigenpairs converged")
            reason += f"; {failures[-1]})" if failures else ")"
            raise CertificationError(reason)
        last = Q.shape[1]
        V[:, m:m + last] = Q
        T[m:m + last, m - R.shape[1]:m] = R
        m += last


def _cancellable(work, cancel: Optional[CancelFn], poll: float = 0.05):
    """Run ``work()`` (a sparse factorization, which releases the GIL) in a thread and poll
    ``cancel`` meanwhile, so that a cancel is honoured within ``poll`` seconds. A cancelled
    factorization finishes in the background and is thrown away."""
    if cancel is None:
        return work()
    outcome = {}

    def run():
        try:
            outcome["value"] = work()
        except BaseException as exc:  # handed to the caller below
            outcome["error"] = exc

    thread = threading.Thread(target=run, name="wksviewer-factorization", daemon=True)
    thread.start()
    while thread.is_alive():
        thread.join(poll)
        check_cancel(cancel)
    if "error" in outcome:
        raise outcome["error"]
    return outcome["value"]


def _gap_above(ritz: np.ndarray, k: int, converged: int) -> Optional[int]:
    """Smallest ``j ≥ k`` with a relative gap between converged Ritz values j and j + 1."""
    for j in range(k, converged):
        low, high = ritz[j - 1], ritz[j]
        if high - low > GAP * max(abs(high), abs(low)):
            return j
    return None


def _certify(stiffness, mass, V, m, Y, ritz, k, j, tolerance, rng, cancel, solves, order):
    """Explicit residuals, orthonormality and the inertia count for the lowest ``j`` pairs
    (``order``: the fill-reducing order of the factorizations, or None).

    Returns ``(evals, evecs, Certificate)`` or a string saying what failed.
    """
    check_cancel(cancel)
    # the count first, from the Ritz values: its factorization then never coexists with X
    # (at 150k vertices that peak was 3 GiB)
    count_shift = 0.5 * (ritz[j - 1] + ritz[j])
    below = _cancellable(lambda: count_below(stiffness, mass, count_shift, rng, order), cancel)
    if below != j:
        what = "missing" if below > j else "spurious"
        return (f"inertia counts {below} eigenvalues below {count_shift:.6g}, {j} were "
                f"computed ({what})")
    # the products below take seconds at 150k vertices: in column chunks, so that a cancel
    # is honoured within about a tenth of that
    X = np.empty((V.shape[0], j), order="F")  # see _subtract_product
    for start in range(0, j, 64):
        check_cancel(cancel)
        np.matmul(V[:, :m], Y[:, start:min(j, start + 64)], out=X[:, start:start + 64])
    check_cancel(cancel)
    rho, eta = _residuals(stiffness, mass, X, cancel=cancel)
    check_cancel(cancel)
    # zero modes (one per component) reach only an absolute accuracy of about eps·λ_max;
    # measured against 1e-3 of the top eigenvalue they still sit far below any zero test
    floor = 1e-3 * abs(rho).max()
    relative = eta / np.maximum(np.abs(rho), floor)
    worst = float(relative.max())
    if not worst <= RESIDUAL_LIMIT:
        return f"residual {worst:.1e} above {RESIDUAL_LIMIT:.0e}"
    ascending = np.argsort(rho, kind="stable")
    if not (ascending == np.arange(j)).all():  # (usually they are in order: no copy of X)
        rho, X, eta = rho[ascending], X[:, ascending], eta[ascending]
    orthogonality = 0.0
    for start in range(0, j, 64):
        check_cancel(cancel)
        stop = min(j, start + 64)
        # XᵀMX is symmetric: its columns down to the diagonal block suffice
        gram = X[:, :stop].T @ (mass[:, None] * X[:, start:stop])
        gram[start:stop] -= np.eye(stop - start)
        orthogonality = max(orthogonality, float(np.abs(gram).max()))
    if not orthogonality <= ORTHOGONALITY:
        return f"eigenvectors not M-orthonormal ({orthogonality:.1e})"
    # every eigenvalue matched to a Ritz value lies within this of it (Kahan's theorem)
    spread = float(np.sqrt((eta ** 2).sum()))
    if not count_shift - rho[-1] > spread:
        return "the gap above the computed eigenvalues is too small to count in"
    bound = _error_bounds(rho, eta, count_shift) / np.maximum(np.abs(rho), floor)
    error = float(bound.max())
    if not error <= tolerance:
        return f"eigenvalue error bound {error:.1e} above {tolerance:.0e}"
    certificate = Certificate(float(count_shift), below, j, worst, orthogonality, m, solves,
                              error)
    return rho[:k], np.ascontiguousarray(X[:, :k]), certificate
