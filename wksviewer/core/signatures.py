"""Point signatures from a spectrum: the Wave Kernel Signature and the Heat Kernel Signature.

Energy grid (paper Sec. 2.3). The M energies are the centres of M cells of width δ on
[e_min, e_max], with ``e_min = log E_1 + margin·σ``, ``e_max = log E_N − margin·σ`` and
``σ = vδ`` (v = 7 in the paper: ``sigma_steps``, σ in energy steps), so
``δ = (log E_N − log E_1)/(M + 2·margin·v)`` and eq. (11) integrated by the midpoint rule is
``Σ_e |…|·δ``.

The default, ``margin = 0`` (:data:`MARGIN`), is the span of the authors' public code: the
cells cover all of [log E_1, log E_N], ``δ = (log E_N − log E_1)/M``, the energies are
``log E_1 + (i + ½)δ`` for i = 0 … M−1, and ``σ = 7δ``. Their MATLAB code (``calc_WKS``,
``compute_WKS``) reads ``e = linspace(log_E(2), max(log_E)/1.02, M)`` (``log_E(2)`` is our
log E_1: MATLAB counts from 1 and keeps λ = 0) with σ = 6 × its step. We take its span, not its
two constants: ``log E_N/1.02`` divides a logarithm, so where the grid ends depends on the
mesh's units (at unit area and N = 300, log E_N ≈ 8.2 and the end lies 0.16 ≈ 2.5δ below it;
for eigenvalues below 1 it would lie above log E_N, outside the spectrum); and σ = 7δ is the
value the paper states. Measured at 1 % with the paper's protocol, this reading's hit rates
were above the text's or equal within noise on every data set tried, and clearly above on
samba (six pairs: 77.3 % → 83.0 %) and the paper's crane pairs (issue 17, README).

``margin = 2`` (:data:`PAPER_TEXT_MARGIN`) is the paper's text, whose definition is circular
(``e_min = log E_1 + 2σ``, ``e_max = log E_N − 2σ``, ``δ = (e_max − e_min)/M``, σ = 7δ);
solved, ``δ = (log E_N − log E_1)/(M + 4·7)``.

Two meshes are compared on one grid: log E_1 is the larger of their first non-zero
log-eigenvalues and log E_N the smaller of their largest, so every energy is covered by both
spectra.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .spectrum import Spectrum

__all__ = ["EnergyGrid", "TimeGrid", "energy_grid", "time_grid", "wks", "wks_filters",
           "hks", "hks_filters", "N_ENERGIES", "SIGMA_STEPS", "MARGIN", "PAPER_TEXT_MARGIN",
           "MARGIN_NAMES", "N_ENERGIES_RANGE", "SIGMA_STEPS_RANGE", "MARGIN_RANGE",
           "check_grid_parameters", "log_normal_filters", "heat_filters"]

#: M, the number of energies (or times), and the values it may take.
N_ENERGIES = 100
N_ENERGIES_RANGE = (1, 1000)
#: σ of the WKS filters in energy steps δ (the paper's 7), and the values it may take: below 1
#: a filter is narrower than the spacing of the energies, above 50 one spans most of them.
SIGMA_STEPS = 7.0
SIGMA_STEPS_RANGE = (1.0, 50.0)
#: Distance of the grid's ends from log E_1 and log E_N, in σ. The default 0 spans the whole
#: range, as the authors' public code does; 2 is the paper's text (Sec. 2.3: log E_1 + 2σ to
#: log E_N − 2σ). The module docstring says exactly which grid each is.
MARGIN = 0.0
PAPER_TEXT_MARGIN = 2.0
MARGIN_RANGE = (0.0, 10.0)
#: The two readings by name (what ``--margin`` also accepts).
MARGIN_NAMES = {"whole-range": 0.0, "paper-text": PAPER_TEXT_MARGIN}


def check_grid_parameters(n_energies: int = N_ENERGIES, sigma_steps: float = SIGMA_STEPS,
                          margin: float = MARGIN) -> None:
    """ValueError naming the parameter and its allowed range, for M, σ/δ and the margin
    (NaN and ∞ are outside every range)."""
    low, high = N_ENERGIES_RANGE
    if isinstance(n_energies, bool) or int(n_energies) != n_energies or \
            not low <= n_energies <= high:
        raise ValueError(f"n_energies must be an integer from {low} to {high}, got {n_energies}")
    for name, value, (low, high) in (("sigma_steps (σ/δ)", sigma_steps, SIGMA_STEPS_RANGE),
                                     ("margin", margin, MARGIN_RANGE)):
        if not low <= value <= high:
            raise ValueError(f"{name} must be from {low:g} to {high:g}, got {value}")


@dataclass(frozen=True)
class EnergyGrid:
    """The log-energy samples of the WKS.

    Attributes
    ----------
    energies : (M,) float64
        Log-energies e (cell centres), ascending.
    sigma : float
        Width of the log-normal energy filters, in log-energy units (σ = sigma_steps·δ).
    delta : float
        Spacing of the energies (the quadrature weight of eq. 11).
    log_e1, log_en : float
        The log of the first and last eigenvalues the grid was built from.
    sigma_steps : float
        σ as a multiple of δ.
    margin : float
        e_min − log E_1 = log E_N − e_max, in σ.
    """

    energies: np.ndarray
    sigma: float
    delta: float
    log_e1: float
    log_en: float
    sigma_steps: float
    margin: float = MARGIN

    @property
    def e_min(self) -> float:
        return self.log_e1 + self.margin * self.sigma

    @property
    def e_max(self) -> float:
        return self.log_en - self.margin * self.sigma

    def __len__(self) -> int:
        return int(self.energies.shape[0])


@dataclass(frozen=True)
class TimeGrid:
    """Diffusion times of the HKS, log-spaced over [4 ln 10/λ_max, 4 ln 10/λ_1] (Sun et al.).

    Attributes
    ----------
    times : (T,) float64, ascending (unit-area scale)
    """

    times: np.ndarray

    @property
    def log_times(self) -> np.ndarray:
        return np.log(self.times)

    def __len__(self) -> int:
        return int(self.times.shape[0])


def _common_range(spectra) -> tuple[float, float]:
    if not spectra:
        raise ValueError("need at least one spectrum")
    first = max(float(s.evals[0]) for s in spectra)
    last = min(float(s.evals[-1]) for s in spectra)
    if first > 0 and last > first:
        return first, last
    # say why: a spectrum that spans nothing by itself (one distinct eigenvalue), or two
    # ranges that do not overlap
    flat = [(number, _no_range(s.evals)) for number, s in enumerate(spectra, 1)
            if _no_range(s.evals)]
    if len(spectra) == 1 and flat:
        raise ValueError(f"the spectrum has {flat[0][1]}: an energy grid needs a range of "
                         "eigenvalues (a mesh with more vertices has one)")
    names = ["A's spectrum", "B's spectrum"] if len(spectra) == 2 else [
        f"spectrum {n}" for n in range(1, len(spectra) + 1)]
    why = "; ".join(f"{names[n - 1]} has {text}" for n, text in flat)
    raise ValueError("the spectra share no eigenvalue range: " + (
        why or f"the largest first eigenvalue, {first:g}, is above the smallest last one, {last:g}"))


def _no_range(evals) -> str:
    """'' for a spectrum with a range of non-zero eigenvalues, else what it has instead."""
    evals = np.asarray(evals, np.float64)
    if evals.size and evals[0] > 0 and evals[-1] > evals[0]:
        return ""
    if not (evals.size and evals[-1] > 0):
        return "no non-zero eigenvalue"
    if evals[0] <= 0:
        return f"a first eigenvalue of {evals[0]:g} (the zero ones should have been dropped)"
    return (f"only one distinct non-zero eigenvalue (λ = {evals[-1]:g}, {evals.size} "
            f"eigenpair{'s' if evals.size != 1 else ''})")


def energy_grid(*spectra: Spectrum, n_energies: int = N_ENERGIES,
                sigma_steps: float = SIGMA_STEPS, margin: float = MARGIN) -> EnergyGrid:
    """The energy grid of Sec. 2.3, shared by all given spectra.

    Parameters
    ----------
    *spectra : Spectrum
        One or more spectra; the grid lies inside every one's eigenvalue range.
    n_energies : int
        M, the number of energies.
    sigma_steps : float
        σ as a multiple of δ (the paper's 7).
    margin : float
        e_min = log E_1 + margin·σ and e_max = log E_N − margin·σ: 0 (the default) spans the
        whole range, the authors' code's span; 2 (:data:`PAPER_TEXT_MARGIN`) is the paper's
        text. See the module docstring for the exact grid.
    """
    check_grid_parameters(n_energies, sigma_steps, margin)
    first, last = _common_range(spectra)
    log_e1, log_en = np.log(first), np.log(last)
    delta = (log_en - log_e1) / (n_energies + 2 * margin * sigma_steps)
    sigma = sigma_steps * delta
    e_min = log_e1 + margin * sigma
    energies = e_min + delta * (np.arange(n_energies) + 0.5)
    return EnergyGrid(energies, float(sigma), float(delta), float(log_e1), float(log_en),
                      float(sigma_steps), float(margin))


def wks_filters(evals: np.ndarray, grid: EnergyGrid) -> np.ndarray:
    """Normalized log-normal filters ``C_e · exp(−(e − log E_k)²/2σ²)``.

    Returns
    -------
    (k, M) float64
        Column e sums to 1 over k (that is C_e). Entries below 1e-30 of the column's largest
        are set to zero: they are numerically nothing and, as subnormals, slow BLAS badly.
    """
    log_evals = np.log(np.asarray(evals, np.float64))
    exponent = -((grid.energies[None, :] - log_evals[:, None]) ** 2) / (2 * grid.sigma ** 2)
    exponent -= exponent.max(axis=0, keepdims=True)  # stable normalization
    filters = np.exp(exponent)
    filters[filters < 1e-30] = 0.0
    return filters / filters.sum(axis=0, keepdims=True)


def wks(spectrum: Spectrum, grid: EnergyGrid) -> np.ndarray:
    """Wave Kernel Signature, eq. (10).

    Returns
    -------
    (n, M) float64
        ``WKS(x, e) = C_e Σ_k φ_k(x)² exp(−(e − log E_k)²/2σ²)``. With M-orthonormal φ,
        ``Σ_x M_xx WKS(x, e) = 1`` for every e.
    """
    return (spectrum.evecs ** 2) @ wks_filters(spectrum.evals, grid)


def time_grid(*spectra: Spectrum, n_times: int = N_ENERGIES) -> TimeGrid:
    """Sun et al.'s time range, shared by all given spectra (λ_1 the largest first
    eigenvalue, λ_max the smallest last one)."""
    low, high = N_ENERGIES_RANGE
    if isinstance(n_times, bool) or int(n_times) != n_times or not low <= n_times <= high:
        raise ValueError(f"n_times must be an integer from {low} to {high}, got {n_times}")
    first, last = _common_range(spectra)
    times = np.geomspace(4 * np.log(10) / last, 4 * np.log(10) / first, n_times)
    return TimeGrid(times)


def hks_filters(evals: np.ndarray, grid: TimeGrid, scaled: bool = False,
                zero_modes: int = 1) -> np.ndarray:
    """Low-pass filters ``exp(−λ_k t)``, (k, T); ``scaled`` divides each column by the heat
    trace ``zero_modes + Σ_k exp(−λ_k t)``.

    The trace is Sun et al.'s: it runs over the whole spectrum, so each of the ``zero_modes``
    eigenvalues λ = 0 (one per connected component, dropped from ``evals``) adds
    ``exp(0) = 1``. Leaving them out would divide by a trace that tends to 0 at large t and
    blow the coarsest scales up (φ_1² dominates the scaled HKS there).
    """
    filters = np.exp(-np.outer(np.asarray(evals, np.float64), grid.times))
    if scaled:
        filters = filters / (zero_modes + filters.sum(axis=0, keepdims=True))
    return filters


def hks(spectrum: Spectrum, grid: TimeGrid, scaled: bool = False) -> np.ndarray:
    """Heat Kernel Signature, eqs. (2–3), over the non-zero eigenpairs.

    Returns
    -------
    (n, T) float64
        ``HKS(x, t) = Σ_k exp(−λ_k t) φ_k(x)²``. The constant mode (λ = 0) is left out: it adds
        the same 1/area to every vertex. With ``scaled=True`` each column is divided by the
        heat trace ``c + Σ_k exp(−λ_k t)`` over the whole spectrum, c zero eigenvalues
        included (Sun et al.'s scaling), so ``Σ_x M_xx HKS(x, t) = Z/(c + Z)`` with
        ``Z = Σ_k exp(−λ_k t)``; the constant modes' own share c/(c + Z) is left out.
    """
    return (spectrum.evecs ** 2) @ hks_filters(spectrum.evals, grid, scaled,
                                               spectrum.n_components)


# The unnormalized filter curves the teaching plots draw over λ (paper Sec. 1.3): the WKS's
# log-normal band-pass filters f_E(λ)² = exp(−(e − log λ)²/2σ²), a row of bumps of one width
# on a log axis, beside the HKS's low-pass exp(−λt), steps that all keep the lowest eigenvalues.


def log_normal_filters(eigenvalues, energies, sigma: float) -> np.ndarray:
    """``f_E(λ)² = exp(−(e − log λ)²/2σ²)`` for each λ and log-energy e, peak 1 at λ = E.

    This is eq. (10)'s filter before the normalization C_e (which
    :func:`wks_filters` applies over the eigenvalues of one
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
