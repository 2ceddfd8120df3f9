"""Solvers for the lowest eigenpairs of ``L φ = λ M φ`` (L sparse PSD, M diagonal positive).

Every solver has the signature of :func:`eigsh_lowest` and returns eigenvalues ascending with
M-orthonormal eigenvectors. :func:`solve_lowest` is the one entry point the rest of the
package uses. The solvers, one module each: :mod:`.dense` (LAPACK, small problems),
:mod:`.arpack` (SciPy's plain shift-invert Lanczos, ``solver="eigsh"``, the reference) and
:mod:`.fast` (the certified block Krylov solver, ``solver="fast"``), which falls back to
``eigsh`` with a :class:`CertificationWarning` wherever it cannot prove its result.
"""

from __future__ import annotations

import warnings
from typing import Optional

import numpy as np
import scipy.sparse as sp

from ..progress import CancelFn, ProgressFn
from .arpack import eigsh_lowest
from .dense import dense_lowest
from .fast import CertificationError, CertificationWarning, fast_lowest

__all__ = ["solve_lowest", "eigsh_lowest", "dense_lowest", "fast_lowest", "SOLVERS",
           "DENSE_LIMIT", "CertificationWarning"]

#: Below this many unknowns a dense generalized eigensolver is faster than any sparse one.
DENSE_LIMIT = 1200

SOLVERS = {"eigsh": eigsh_lowest, "dense": dense_lowest, "fast": fast_lowest}


def solve_lowest(stiffness: sp.spmatrix, mass: np.ndarray, k: int, solver: str = "auto",
                 progress: Optional[ProgressFn] = None, cancel: Optional[CancelFn] = None,
                 solver_options: Optional[dict] = None):
    """The ``k`` lowest eigenpairs of ``L φ = λ M φ``.

    Parameters
    ----------
    solver : {"auto", "fast", "eigsh", "dense"}
        ``"auto"`` picks the dense solver for small problems and ``"fast"`` otherwise.
        ``"fast"`` returns only certified results: where it cannot certify, SciPy's ``eigsh``
        runs instead and a :class:`CertificationWarning` says why.
    solver_options : dict, optional
        Keyword arguments for the solver (e.g. ``max_basis`` of
        :func:`~wksviewer.core.eigen.fast.fast_lowest`).

    Returns
    -------
    evals : (k,) float64 ascending
    evecs : (n, k) float64 with ``evecsᵀ M evecs = I``
    solver : str, the solver that produced them: ``"fast"``, ``"eigsh"``, ``"dense"`` or
        ``"eigsh (fallback: reason)"``
    """
    n = stiffness.shape[0]
    if not 0 < k < n:
        raise ValueError(f"need 0 < k < n, got k={k} for n={n}")
    if solver == "auto":
        solver = "dense" if n <= DENSE_LIMIT else "fast"
    if solver not in SOLVERS:
        raise ValueError(f"unknown solver {solver!r}; choose from {sorted(SOLVERS)}")
    options = dict(solver_options or {})
    try:
        evals, evecs = SOLVERS[solver](stiffness, mass, k, progress=progress, cancel=cancel,
                                       **options)
    except CertificationError as failure:
        warnings.warn(CertificationWarning(
            f"the fast eigensolver could not certify its result ({failure.reason}); "
            "computing the spectrum with SciPy's eigsh instead"), stacklevel=2)
        evals, evecs = eigsh_lowest(stiffness, mass, k, progress=progress, cancel=cancel)
        solver = f"eigsh (fallback: {failure.reason})"
    return np.asarray(evals, np.float64), np.asarray(evecs, np.float64), solver
