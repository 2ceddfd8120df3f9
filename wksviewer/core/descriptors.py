"""Descriptors of one or more meshes on one shared grid, and distances from a picked vertex.

The one descriptor path: the command line, the evaluation and the app all call
:func:`compute_descriptors`. It chooses the grid, the signature and its distance for a kind:

========  ===============================  ==========================  ==================
kind      signature                        axis                        distance
========  ===============================  ==========================  ==================
wks       WKS, eq. (10)                    log energy e                eq. (11)
hks       HKS, eqs. (2–3)                  log t                       L2
shks      HKS / heat trace (Sun et al.)    log t                       L2
========  ===============================  ==========================  ==================

Eqs. (10) and (2–3) are ``φ² @ filters``. The values of all meshes are rows of one stacked
(Σ n_i, M) block (:attr:`Descriptors.stacked`), each mesh's matrix a view of it, so that the
distances from a pick to every vertex of both meshes are one parallel kernel call. The app asks
for float32 values from the φ² it keeps (a new σ then costs one matrix product per mesh).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence, Union

import numpy as np

from .distance import best_matches, feature_distance
from .signatures import (MARGIN, N_ENERGIES, SIGMA_STEPS, EnergyGrid, TimeGrid, energy_grid,
                         hks_filters, time_grid, wks_filters)
from .spectrum import Spectrum

__all__ = ["Descriptors", "compute_descriptors", "descriptor_arrays", "DESCRIPTOR_KINDS",
           "DESCRIPTOR_NAMES"]

DESCRIPTOR_KINDS = ("wks", "hks", "shks")
DESCRIPTOR_NAMES = {"wks": "WKS", "hks": "HKS", "shks": "scaled HKS"}


@dataclass(frozen=True, eq=False)
class Descriptors:
    """One kind of descriptor for one or more meshes, all on one grid.

    Attributes
    ----------
    kind : {"wks", "hks", "shks"}
    values : tuple of (n_i, M) float64 or float32
        One matrix per spectrum, in the order given: consecutive row blocks of ``stacked``.
    axis : (M,) float64
        Log energy (WKS) or log time (HKS) of each column.
    metric : {"wks", "l2"}
    delta : float
        Quadrature weight of eq. (11) (δ of the energy grid); 1 for L2.
    grid : EnergyGrid or TimeGrid
    stacked : (Σ n_i, M) float64 or float32
        All meshes' values in one C-contiguous block.
    """

    kind: str
    values: tuple
    axis: np.ndarray
    metric: str
    delta: float
    grid: Union[EnergyGrid, TimeGrid]
    stacked: np.ndarray

    @property
    def axis_label(self) -> str:
        return "log energy e" if self.kind == "wks" else "log t"

    @property
    def sigma(self):
        return self.grid.sigma if isinstance(self.grid, EnergyGrid) else None

    def band_columns(self, low: float | None = None, high: float | None = None) -> tuple[int, int]:
        """Columns whose axis value lies in [low, high] (the whole axis by default).

        At least one column is always returned (the nearest one to the band).
        """
        axis = self.axis
        low = axis[0] if low is None else low
        high = axis[-1] if high is None else high
        if high < low:
            low, high = high, low
        inside = np.flatnonzero((axis >= low - 1e-12) & (axis <= high + 1e-12))
        if inside.size == 0:
            nearest = int(np.abs(axis - 0.5 * (low + high)).argmin())
            return nearest, nearest + 1
        return int(inside[0]), int(inside[-1]) + 1

    def distances(self, source: int, vertex: int, band=None) -> list[np.ndarray]:
        """Feature distance from ``vertex`` of mesh ``source`` to every vertex of every mesh:
        one kernel call over :attr:`stacked`, split per mesh.

        Parameters
        ----------
        source : int
            Position of the mesh in :attr:`values`.
        band : (start, stop) columns, optional

        Returns
        -------
        list of (n_i,) float64
        """
        together = feature_distance(self.metric, self.values[source][vertex], self.stacked,
                                    self.delta, band)
        ends = np.cumsum([v.shape[0] for v in self.values])[:-1]
        return np.split(together, ends)

    def matches(self, source: int, vertex: int, k: int, band=None, target: int | None = None):
        """Best ``k`` matches of a vertex on ``target`` (the other mesh by default):
        (indices nearest first, their distances)."""
        if target is None:
            target = 1 - source if len(self.values) > 1 else source
        d = feature_distance(self.metric, self.values[source][vertex], self.values[target],
                             self.delta, band)
        best = best_matches(d, k)
        return best, d[best]


def compute_descriptors(spectra: Sequence[Spectrum], kind: str = "wks",
                        n_energies: int = N_ENERGIES, sigma_steps: float = SIGMA_STEPS,
                        margin: float = MARGIN, *, dtype=np.float64,
                        squared: Optional[Sequence[np.ndarray]] = None,
                        grid: Union[EnergyGrid, TimeGrid, None] = None) -> Descriptors:
    """Descriptors of ``kind`` for all spectra on one shared grid.

    Parameters
    ----------
    spectra : sequence of Spectrum
    kind : {"wks", "hks", "shks"}
    n_energies : int
        Number of energies (WKS) or times (HKS).
    sigma_steps : float
        σ as a multiple of the energy step δ (WKS only; the paper's 7).
    margin : float
        Ends of the energy grid from log E_1 and log E_N, in σ (WKS only): 0, the default,
        spans the whole range (the authors' code's span), 2 is the paper's text; see
        :mod:`~wksviewer.core.signatures` for the exact grid.
    dtype : numpy float64 (default) or float32
        Precision of the values. float32 is what the app's pick path reads (relative
        difference about 1e-6).
    squared : sequence of (n_i, ≥ k_i) arrays, optional
        φ² of each spectrum's eigenvectors, in ``dtype``; only the first k_i columns are read,
        so they may hold more eigenpairs than the spectrum (the app keeps φ² of the largest
        spectrum it computed and truncates). Computed here when not given.
    grid : EnergyGrid or TimeGrid, optional
        Use this grid (an EnergyGrid for the WKS, a TimeGrid for the HKS) instead of the one
        the spectra share, for instance the grid of a whole data set
        (:func:`wksviewer.core.batch.set_grids`); ``n_energies``, ``sigma_steps`` and
        ``margin`` are then not used.

    Returns
    -------
    Descriptors
    """
    spectra = list(spectra)
    if kind not in DESCRIPTOR_KINDS:
        raise ValueError(f"unknown descriptor kind {kind!r}; choose from {DESCRIPTOR_KINDS}")
    dtype = np.dtype(dtype)
    if dtype not in (np.float32, np.float64):
        raise ValueError(f"descriptors are float32 or float64, not {dtype}")
    if squared is not None and len(squared) != len(spectra):
        raise ValueError(f"squared holds {len(squared)} arrays for {len(spectra)} spectra")
    if kind == "wks":
        if grid is None:
            grid = energy_grid(*spectra, n_energies=n_energies, sigma_steps=sigma_steps,
                               margin=margin)
        elif not isinstance(grid, EnergyGrid):
            raise ValueError(f"the WKS needs an EnergyGrid, got {type(grid).__name__}")
        filters = [wks_filters(s.evals, grid) for s in spectra]
        axis, metric, delta = grid.energies, "wks", grid.delta
    else:
        if grid is None:
            grid = time_grid(*spectra, n_times=n_energies)
        elif not isinstance(grid, TimeGrid):
            raise ValueError(f"the {DESCRIPTOR_NAMES[kind]} needs a TimeGrid, got "
                             f"{type(grid).__name__}")
        filters = [hks_filters(s.evals, grid, scaled=(kind == "shks"),
                               zero_modes=s.n_components) for s in spectra]
        axis, metric, delta = grid.log_times, "l2", 1.0
    sizes = [s.n_vertices for s in spectra]
    stacked = np.empty((sum(sizes), axis.shape[0]), dtype)
    values, start = [], 0
    for number, (spectrum, f, n) in enumerate(zip(spectra, filters, sizes)):
        block = stacked[start:start + n]
        phi2 = (np.square(spectrum.evecs, dtype=dtype) if squared is None
                else squared[number][:, :spectrum.k])
        np.matmul(phi2, filters_in(f, dtype), out=block)
        values.append(block)
        start += n
    return Descriptors(kind, tuple(values), axis, metric, float(delta), grid, stacked)


#: In float32, filter values below this are 0: subnormal numbers (below 1.2e-38) make the
#: matrix product an order of magnitude slower (the HKS's exp(−λt) at large λt: 10k vertices,
#: k = 300, 525 ms instead of 34), and values this small add nothing a float32 sum can hold.
FLOAT32_FILTER_FLOOR = float(np.finfo(np.float32).tiny) * 2.0 ** 24


def filters_in(filters: np.ndarray, dtype) -> np.ndarray:
    """``filters`` (k, M) as ``dtype`` for the product with φ²; in float32 with the values
    below :data:`FLOAT32_FILTER_FLOOR` set to 0, so no operand is subnormal."""
    dtype = np.dtype(dtype)
    out = filters.astype(dtype, copy=True)
    if dtype == np.float32:
        out[np.abs(out) < FLOAT32_FILTER_FLOOR] = 0
    return out


def descriptor_arrays(descriptors: Descriptors, spectra: Sequence[Spectrum]) -> dict:
    """The arrays of a descriptors file (what ``wksviewer descriptors`` and ``batch`` write).

    ``A`` (and ``B``): vertices × M; ``evals_A`` (and ``evals_B``); for the WKS ``energies``,
    ``sigma``, ``delta``; for the HKS ``times``; ``kind``.
    """
    arrays = {}
    for name, values, spectrum in zip("AB", descriptors.values, spectra):
        arrays[name] = values
        arrays[f"evals_{name}"] = spectrum.evals
    if descriptors.kind == "wks":
        arrays["energies"] = descriptors.grid.energies
        arrays["sigma"] = np.float64(descriptors.grid.sigma)
        arrays["delta"] = np.float64(descriptors.grid.delta)
    else:
        arrays["times"] = descriptors.grid.times
    arrays["kind"] = np.str_(descriptors.kind)
    return arrays
