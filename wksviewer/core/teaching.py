"""Curves the teaching views draw: the filters of the WKS and the HKS over the eigenvalue axis,
eigenvalue clusters, and the log-ratio of two spectra.

The WKS (paper eq. 10) weighs each φ_k² by a log-normal band-pass filter
``f_E(λ)² = exp(−(e − log λ)²/2σ²)`` centred at ``e = log E``; the HKS (eqs. 2–3) by the
low-pass ``exp(−λ t)``. Drawn over λ, the first is a row of bumps of one width on a log axis,
the second a family of steps that all keep the lowest eigenvalues (paper Sec. 1.3).
"""

from __future__ import annotations

import numpy as np

from .signatures import TimeGrid, hks_filters

__all__ = ["log_normal_filters", "heat_filters", "band_samples", "eigenvalue_cluster",
           "log_eigenvalue_ratio"]


def log_normal_filters(eigenvalues, energies, sigma: float) -> np.ndarray:
    """``f_E(λ)² = exp(−(e − log λ)²/2σ²)`` for each λ and log-energy e, peak 1 at λ = E.

    This is eq. (10)'s filter before the normalization C_e (which
    :func:`~wksviewer.core.signatures.wks_filters` applies over the eigenvalues of one
    spectrum), so the curve does not depend on which eigenvalues it is drawn at.

    Parameters
    ----------
    eigenvalues : (k,) float, positive (1/area)
    energies : (M,) float, log energies e
    sigma : float, in log-energy units

    Returns
    -------
    (k, M) float64
    """
    log_values = np.log(np.asarray(eigenvalues, np.float64))
    energies = np.asarray(energies, np.float64)
    return np.exp(-((energies[None, :] - log_values[:, None]) ** 2) / (2 * sigma ** 2))


def heat_filters(eigenvalues, times) -> np.ndarray:
    """``exp(−λ t)`` for each λ and t: (k, T) float64 (the HKS's weights, unscaled)."""
    return hks_filters(np.asarray(eigenvalues, np.float64),
                       TimeGrid(np.asarray(times, np.float64)))


def band_samples(n_columns: int, band: tuple[int, int] | None, at_most: int = 9) -> np.ndarray:
    """At most ``at_most`` evenly spread column indices inside ``band`` = (start, stop),
    both ends included: which filters of the band to draw without drawing a hundred."""
    start, stop = band if band is not None else (0, n_columns)
    count = max(1, min(at_most, stop - start))
    return np.unique(np.round(np.linspace(start, stop - 1, count)).astype(np.int64))


def eigenvalue_cluster(eigenvalues, index: int, rtol: float = 0.01) -> tuple[int, int]:
    """The run of eigenvalues around ``index`` that lie within ``rtol`` of their neighbour:
    (first, stop) indices. On a round sphere λ = l(l+1) repeats 2l+1 times and the run has
    that length; a cluster longer than one means the eigenvectors inside it are only
    defined up to a rotation of their span."""
    values = np.asarray(eigenvalues, np.float64)
    if not 0 <= index < values.shape[0]:
        raise IndexError(f"eigenvalue index {index} outside 0..{values.shape[0] - 1}")
    close = np.abs(np.diff(values)) <= rtol * np.abs(values[1:])
    first = index
    while first > 0 and close[first - 1]:
        first -= 1
    stop = index + 1
    while stop < values.shape[0] and close[stop - 1]:
        stop += 1
    return first, stop


def log_eigenvalue_ratio(evals_a, evals_b) -> np.ndarray:
    """``log(λ_k(B) / λ_k(A))`` for the k both spectra have: (min(k_A, k_B),) float64.

    Paper eq. (8–9): under a near-isometric deformation this scatters around zero with a
    spread that hardly depends on k, which is why the WKS uses filters of one width σ on a
    log-energy axis."""
    a = np.asarray(evals_a, np.float64)
    b = np.asarray(evals_b, np.float64)
    k = min(a.shape[0], b.shape[0])
    return np.log(b[:k] / a[:k])
