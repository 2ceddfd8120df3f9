"""LAPACK for small problems: the lowest eigenpairs of ``L φ = λ M φ`` with a dense solver."""

from __future__ import annotations

from typing import Optional

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from ..progress import CancelFn, ProgressFn, check_cancel, no_progress
from .threads import serial_blas

__all__ = ["dense_lowest", "DENSE_MAX"]

#: The most unknowns the dense solver takes: 8000 need about 1.4 GiB (the matrix, its copy in
#: LAPACK and the eigenvectors, n² doubles each).
DENSE_MAX = 8000


def dense_lowest(stiffness: sp.spmatrix, mass: np.ndarray, k: int,
                 progress: Optional[ProgressFn] = None, cancel: Optional[CancelFn] = None):
    """The lowest ``k`` eigenpairs of a small problem with LAPACK.

    M is diagonal, so the problem is made standard, ``M^-½ L M^-½ u = λ u`` with
    ``φ = M^-½ u``, which is cheaper and better conditioned than the generalized driver.
    One BLAS thread: at this size threads only contend.
    """
    n = stiffness.shape[0]
    if n > DENSE_MAX:
        raise ValueError(f"the dense solver would need about {3 * 8 * n * n / 2 ** 30:.1f} GiB for "
                         f"{n} vertices (three n × n matrices of doubles); it takes at most "
                         f"{DENSE_MAX}: use the fast or the eigsh solver")
    progress = progress or no_progress
    check_cancel(cancel)
    progress(0.0, "dense eigensolver")
    scale = 1.0 / np.sqrt(mass)
    matrix = stiffness.toarray() * scale[:, None] * scale[None, :]
    with serial_blas():
        evals, vectors = scipy.linalg.eigh(matrix, subset_by_index=[0, k - 1], driver="evr")
    progress(1.0, "dense eigensolver")
    return evals, vectors * scale[:, None]
