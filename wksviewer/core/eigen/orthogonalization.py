"""M-orthonormalizing a new block of the Krylov basis: block classical Gram–Schmidt against the
basis in level-3 BLAS, then SVQB within the block (Stathopoulos & Wu 2002)."""

from __future__ import annotations

from typing import Optional

import numpy as np

from .threads import serial_blas

__all__ = ["orthonormalize", "svqb", "Sweeps", "subtract_product", "project", "NEGLIGIBLE"]

#: A full Gram–Schmidt pass whose coefficients are all below this share of the block's norm
#: is not applied: after the local passes what is left in span(V) is rounding (measured
#: 5e-14 at 20k vertices), and the update is half the cost of the pass. The residuals this
#: leaves (1.6e-8 at 50k vertices, k = 300) are certified like any others.
NEGLIGIBLE = 1e-12


def svqb(W: np.ndarray, mass: np.ndarray, with_condition: bool = False):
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
    Q = np.empty((W.shape[0], s.size), order="F")  # see subtract_product
    np.matmul(W, scale[:, None] * U / np.sqrt(s)[None, :], out=Q)
    R = (np.sqrt(s)[:, None] * U.T) * norms[None, :]
    if with_condition:
        return Q, R, float(s.min() / s.max()) if s.size else 1.0
    return Q, R


class Sweeps:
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


def subtract_product(W: np.ndarray, A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``W − A B`` with the product written in Fortran order.

    numpy's OpenBLAS writes a tall n × b product a third faster in Fortran order than in
    numpy's default C order (measured at 50k × 800 × 16: 49 against 71 ms). SciPy's dgemm
    would do it in place, but it is another OpenBLAS whose threads then contend with numpy's.
    """
    product = np.empty(W.shape, order="F")
    np.matmul(A, B, out=product)
    W -= product
    return W


def project(basis: np.ndarray, MW: np.ndarray) -> np.ndarray:
    """``basisᵀ MW`` (``MW``: the block times M) for a Fortran-ordered ``basis``.

    Computed as ``(MWᵀ basis)ᵀ`` with MW in C order, so that OpenBLAS runs it as a plain
    (not transposed) product of a wide 16 × n block by the basis: measured at 50k × 768 × 16,
    27 against 37 ms (400 columns: 14 against 22 ms).
    """
    return (np.ascontiguousarray(MW).T @ basis).T


def orthonormalize(V: np.ndarray, m: int, W: np.ndarray, mass: np.ndarray, recent: int = 0,
                    sweeps: Optional[Sweeps] = None):
    """M-orthonormalize ``W`` against ``V[:, :m]`` and within itself.

    The last ``recent`` columns of V are projected out first, twice: in a Krylov basis they
    hold almost all of ``W``'s component in span(V) (the block three-term recurrence), so
    one full pass usually suffices after that; a column that still loses more than half of
    its norm in a full pass gets another ("twice is enough"). With ``sweeps``, a block that
    follows a full pass that removed something is only probed (see :class:`Sweeps`).

    Returns ``Q`` (n, r), ``C`` (m, b), ``R`` (r, b) with ``W ≈ V C + Q R``. Columns that lose
    all but 1e-10 of their norm lie in span(V) to working precision and are dropped. A
    Fortran-ordered float ``W`` is overwritten.
    """
    b = W.shape[1]
    C = np.zeros((m, b))

    def norms(A):
        return np.sqrt(np.einsum("ij,ij,i->j", A, A, mass))

    W = np.asfortranarray(W, dtype=np.float64)  # see subtract_product
    first = norms(W)
    if m:
        recent = min(recent, m)
        if recent:
            # long and thin (n × 2b): both BLAS threads pay here (1.4 → 1.0 s at 50k, k = 300)
            local = V[:, m - recent:m]
            for _ in range(2):
                step = project(local, np.multiply(mass[:, None], W, order="C"))
                W = subtract_product(W, local, step)
                C[m - recent:] += step
        basis = V[:, :m]
        removed_any = False
        for sweep in range(3):
            before = norms(W)
            MW = np.multiply(mass[:, None], W, order="C")
            probe = max(2 * b, m // 10)
            if sweep == 0 and sweeps is not None and sweeps.removed_last and probe < m:
                step = project(basis[:, :probe], MW)
                removed = np.sqrt(np.einsum("ij,ij->j", step, step))
                if (removed <= NEGLIGIBLE * before).all():
                    break
                step = np.vstack([step, project(basis[:, probe:], MW)])
            else:
                step = project(basis, MW)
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
            W = subtract_product(W, basis[:, :reach], step[:reach])
            C[:reach] += step[:reach]
            if (norms(W) > 0.5 * before).all():
                break
        if sweeps is not None:
            sweeps.removed_last = removed_any
    after = norms(W)
    alive = after > 1e-10 * np.maximum(first, np.finfo(float).tiny)
    with serial_blas():
        Q, R_alive, condition = svqb(W[:, alive], mass, with_condition=True)
        if condition < 1e-4:
            # a second pass repairs the orthonormality lost to an ill-conditioned block
            # (the first leaves errors of about eps/condition)
            Q, R2 = svqb(Q, mass)
            R_alive = R2 @ R_alive
    R = np.zeros((Q.shape[1], b))
    R[:, alive] = R_alive
    return Q, C, R
