"""Descriptors of one or two meshes on one shared grid, and distances from a picked vertex.

This is the small façade the CLI, the app and the evaluation share: it chooses the grid,
the signature and its distance for a descriptor kind.

========  ===============================  ==========================  ==================
kind      signature                        axis                        distance
========  ===============================  ==========================  ==================
wks       WKS, eq. (10)                    log energy e                eq. (11)
hks       HKS, eqs. (2–3)                  log t                       L2
shks      HKS / heat trace (Sun et al.)    log t                       L2
========  ===============================  ==========================  ==================
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .distance import best_matches, feature_distance
from .signatures import (MARGIN, N_ENERGIES, VARIANCE, EnergyGrid, TimeGrid, energy_grid, hks,
                         time_grid, wks)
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
    values : tuple of (n_i, M) float64
        One matrix per spectrum, in the order given.
    axis : (M,) float64
        Log energy (WKS) or log time (HKS) of each column.
    metric : {"wks", "l2"}
    delta : float
        Quadrature weight of eq. (11) (δ of the energy grid); 1 for L2.
    grid : EnergyGrid or TimeGrid
    """

    kind: str
    values: tuple
    axis: np.ndarray
    metric: str
    delta: float
    grid: object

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

    def distances(self, source: int, vertex: int, band=None, values=None) -> list[np.ndarray]:
        """Feature distance from ``vertex`` of mesh ``source`` to every vertex of every mesh.

        Parameters
        ----------
        band : (start, stop) columns, optional
        values : sequence of matrices, optional
            Use these (for instance float32 copies) instead of ``self.values``.
        """
        values = self.values if values is None else values
        query = values[source][vertex]
        return [feature_distance(self.metric, query, v, self.delta, band) for v in values]

    def matches(self, source: int, vertex: int, k: int, band=None, target: int | None = None):
        """Best ``k`` matches of a vertex on ``target`` (the other mesh by default):
        (indices nearest first, their distances)."""
        if target is None:
            target = 1 - source if len(self.values) > 1 else source
        values = self.values
        d = feature_distance(self.metric, values[source][vertex], values[target], self.delta, band)
        best = best_matches(d, k)
        return best, d[best]


def compute_descriptors(spectra: Sequence[Spectrum], kind: str = "wks",
                        n_energies: int = N_ENERGIES, variance: float = VARIANCE,
                        margin: float = MARGIN,
                        grid: EnergyGrid | TimeGrid | None = None) -> Descriptors:
    """Descriptors of ``kind`` for all spectra on one shared grid.

    Parameters
    ----------
    spectra : sequence of Spectrum
    kind : {"wks", "hks", "shks"}
    n_energies : int
        Number of energies (WKS) or times (HKS).
    variance : float
        σ as a multiple of δ (WKS only).
    margin : float
        Ends of the energy grid from log E_1 and log E_N, in σ (WKS only; see
        :func:`~wksviewer.core.signatures.energy_grid`).
    grid : EnergyGrid or TimeGrid, optional
        Use this grid (an EnergyGrid for the WKS, a TimeGrid for the HKS) instead of the one
        the spectra share, for instance the grid of a whole data set
        (:func:`wksviewer.core.dataset.set_grids`); ``n_energies``, ``variance`` and
        ``margin`` are then not used.
    """
    spectra = list(spectra)
    if grid is not None and kind in DESCRIPTOR_KINDS:
        wanted = EnergyGrid if kind == "wks" else TimeGrid
        if not isinstance(grid, wanted):
            raise ValueError(f"the {DESCRIPTOR_NAMES[kind]} needs a {wanted.__name__}, "
                             f"got {type(grid).__name__}")
    if kind == "wks":
        if grid is None:
            grid = energy_grid(*spectra, n_energies=n_energies, variance=variance, margin=margin)
        values = tuple(wks(s, grid) for s in spectra)
        return Descriptors(kind, values, grid.energies, "wks", grid.delta, grid)
    if kind in ("hks", "shks"):
        if grid is None:
            grid = time_grid(*spectra, n_times=n_energies)
        values = tuple(hks(s, grid, scaled=(kind == "shks")) for s in spectra)
        return Descriptors(kind, values, grid.log_times, "l2", 1.0, grid)
    raise ValueError(f"unknown descriptor kind {kind!r}; choose from {DESCRIPTOR_KINDS}")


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
