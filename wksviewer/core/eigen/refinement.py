"""Refining the few Ritz pairs that the interior shift's solves left short of the residual limit.

With σ₀ inside the spectrum the factorization of the indefinite ``L − σ₀M`` (no pivoting) leaves
solve residuals 100–1000 times those of a definite one (measured at 150k vertices: 2e-8 against
2e-11 of the right-hand side), and a Ritz pair far below σ₀ carries them amplified by
``|ρ − σ₀| / ρ``. At 150k vertices the zero mode's relative residual reached 1.6e-6 and λ₂'s
2.3e-7, while the pairs near σ₀ were at 1e-8. What is wrong in such a pair lies along
eigenvectors far above it (the residual limit is not met because of rounding, not because
the basis misses a direction): one step of inverse iteration with a shift σ below the spectrum
damps it by ``(ρ − σ) / (λ − σ)``, and a Rayleigh–Ritz step on the pairs and their images
keeps the best of both. The certificate is then computed again on the result, unchanged.
"""

from __future__ import annotations

from typing import Optional

import numpy as np
import scipy.linalg

from ..progress import CancelFn, check_cancel
from .orthogonalization import svqb
from .threads import serial_blas

__all__ = ["refine", "REFINE_ABOVE", "MOST_REFINED"]

#: Pairs whose relative residual is above this share of the limit are refined together.
REFINE_ABOVE = 0.1
#: Refining is for a few pairs; more than this share of them short of the limit is another
#: failure (the basis is not converged), which a refinement would not mend.
MOST_REFINED = 0.1


def refine(stiffness, mass: np.ndarray, X: np.ndarray, bad: np.ndarray, solve,
           cancel: Optional[CancelFn] = None) -> np.ndarray:
    """Replace the columns ``bad`` of the M-orthonormal ``X`` in place by the lowest Ritz
    vectors of ``span(X_bad, OP X_bad)`` M-orthogonalized against all of X, where
    ``OP = (L − σM)⁻¹M`` is applied by ``solve(rhs)`` with σ below the spectrum
    (``stiffness``: L, sparse or a :class:`~.products.BlockProduct` of it).

    Since the inertia count proved that X holds an approximation of every eigenvector below
    its gap, what OP adds outside span(X) has Rayleigh quotients above all of X's: the
    ``len(bad)`` lowest Ritz values are those of the refined pairs. Returns their Ritz values.
    """
    bad = np.asarray(bad, dtype=np.int64)
    old = np.asfortranarray(X[:, bad])
    check_cancel(cancel)
    Z = np.asfortranarray(solve(mass[:, None] * old))
    for _ in range(2):  # against all of X, twice ("twice is enough")
        check_cancel(cancel)
        Z -= X @ (X.T @ (mass[:, None] * Z))
    with serial_blas():
        Q, _ = svqb(Z, mass)
    S = np.hstack([old, Q])
    check_cancel(cancel)
    LS = stiffness @ S
    A = S.T @ LS
    G = S.T @ (mass[:, None] * S)  # I up to rounding: kept, so that the Ritz vectors are M-orthonormal
    with serial_blas():
        theta, Y = scipy.linalg.eigh(0.5 * (A + A.T), 0.5 * (G + G.T),
                                     subset_by_index=[0, bad.size - 1])
    X[:, bad] = S @ Y
    return theta
