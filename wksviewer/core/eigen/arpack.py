"""SciPy's shift-invert ``eigsh`` (ARPACK): the reference solver for ``L φ = λ M φ``."""

from __future__ import annotations

from typing import Optional

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..progress import CancelFn, ProgressFn, check_cancel, no_progress

__all__ = ["eigsh_lowest", "SHIFT"]

#: Shift for shift-invert, in units of 2π/area (about the first non-zero eigenvalue of a
#: sphere of that area), negative so that L − σM is positive definite despite λ_0 = 0. A shift
#: near 0 (−1e-8, as most WKS codes use) blows the c zero modes of a c-component mesh up to
#: 1e8 in the inverted operator and left residuals of 4e-4 on three tori (20k vertices);
#: at −2π/area they are 3e-11. ARPACK's starting vector is fixed (seed 0): with its random
#: default one run of the last session missed a member of a sphere's 7-fold cluster, which
#: could not be reproduced.
SHIFT = -1.0


def eigsh_lowest(stiffness: sp.spmatrix, mass: np.ndarray, k: int,
                 progress: Optional[ProgressFn] = None, cancel: Optional[CancelFn] = None):
    """SciPy's shift-invert ``eigsh`` (ARPACK), the reference path.

    Progress is an estimate from the number of linear solves (ARPACK does not say how far it
    is); cancel is checked before every solve.

    Parameters
    ----------
    stiffness : (n, n) sparse, PSD
    mass : (n,) float, positive
    k : int, number of lowest eigenpairs (k < n)

    Returns
    -------
    evals : (k,) float64 ascending
    evecs : (n, k) float64, M-orthonormal
    """
    progress = progress or no_progress
    n = stiffness.shape[0]
    M = sp.diags(mass).tocsc()
    shift = SHIFT * 2.0 * np.pi / float(np.sum(mass))
    progress(0.0, "factorizing")
    lu = spla.splu((stiffness - shift * M).tocsc())
    ncv = min(n, max(2 * k + 1, 20))
    expected = 2.0 * ncv
    count = [0]

    def solve(x):
        check_cancel(cancel)
        count[0] += 1
        if count[0] % 10 == 0:
            progress(min(0.99, count[0] / expected), f"Lanczos (eigsh), {count[0]} solves")
        return lu.solve(np.asarray(x, dtype=np.float64).ravel())

    OPinv = spla.LinearOperator((n, n), matvec=solve, dtype=np.float64)
    start = np.random.default_rng(0).standard_normal(n)
    evals, evecs = spla.eigsh(stiffness, k=k, M=M, sigma=shift, which="LM", OPinv=OPinv, ncv=ncv,
                              v0=start)
    order = np.argsort(evals)
    progress(1.0, "eigsh done")
    return evals[order], evecs[:, order]
