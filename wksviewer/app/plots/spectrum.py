"""Paper Fig. 3 and Sec. 1.3: both meshes' eigenvalues on a log scale, how far each moved from
A to B against the σ of the WKS filters, and the two filter banks over λ: the WKS's
log-normal band-pass filters f_E(λ)² beside the HKS's low-pass e^(−λt)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional, Sequence

import numpy as np
from matplotlib.ticker import NullFormatter

from ...core.signatures import heat_filters, log_normal_filters
from ...core.spectrum import log_eigenvalue_ratio

__all__ = ["SpectrumDrawing", "spectrum_axes", "draw_spectrum", "band_samples", "SLOT_COLORS",
           "PoseSpectraDrawing", "draw_pose_spectra"]

SLOT_COLORS = ("#1f5fbf", "#d0402b")


@dataclass
class SpectrumDrawing:
    """What :func:`draw_spectrum` drew.

    Attributes
    ----------
    eigenvalues : list of (k,) float64, one per mesh
    ratio : (k,) float64 or None
        log(λ_B/λ_A).
    filter_lambdas : (L,) float64 or None
        The λ the filter curves are sampled at.
    wks_energies : (F,) float64 or None
    wks_curves : (L, F) float64 or None
        f_E(λ)² on ``filter_lambdas`` for ``wks_energies``.
    heat_times : (T,) float64 or None
    heat_curves : (L, T) float64 or None
        exp(−λ t) on ``filter_lambdas`` for ``heat_times``.
    sigma : float or None
    """

    eigenvalues: list = field(default_factory=list)
    ratio: Optional[np.ndarray] = None
    filter_lambdas: Optional[np.ndarray] = None
    wks_energies: Optional[np.ndarray] = None
    wks_curves: Optional[np.ndarray] = None
    heat_times: Optional[np.ndarray] = None
    heat_curves: Optional[np.ndarray] = None
    sigma: Optional[float] = None


def spectrum_axes(figure) -> tuple:
    """The four axes of the figure: eigenvalues, ratio (top); WKS and HKS filters (bottom)."""
    grid = figure.add_gridspec(2, 2)
    evals = figure.add_subplot(grid[0, 0])
    ratio = figure.add_subplot(grid[0, 1])
    wks = figure.add_subplot(grid[1, 0])
    heat = figure.add_subplot(grid[1, 1], sharex=wks)
    return evals, ratio, wks, heat


def _ramp(n: int, name: str = "Blues"):
    import matplotlib

    cmap = matplotlib.colormaps[name]
    return [cmap(0.35 + 0.6 * i / max(n - 1, 1)) for i in range(n)]


def _legend(ax, fontsize: float) -> None:
    """The legend beside the axes, on the right (never over the curves)."""
    ax.legend(fontsize=fontsize, loc="upper left", bbox_to_anchor=(1.01, 1.0),
              borderaxespad=0.0, frameon=False, handlelength=1.5)


def _rug(ax, values, color) -> None:
    """Ticks at the eigenvalues along the bottom: where the filters pick up weight."""
    ax.plot(values, np.full(values.shape[0], -0.04), "|", color=color, ms=6, alpha=0.6,
            label=None)


def draw_spectrum(axes, spectra_evals: Sequence[np.ndarray], names: Sequence[str], energies,
                  sigma: Optional[float], times, waiting: Optional[str] = None) -> SpectrumDrawing:
    """Draw the eigenvalues of each mesh and the two filter banks on ``axes`` (from
    :func:`spectrum_axes`).

    Parameters
    ----------
    spectra_evals : list of (k_i,) eigenvalues (unit area), one per mesh
    names : list of str, one per mesh
    energies : (F,) log energies of the WKS filters to draw, or None
    sigma : float or None, the filters' width (log-energy units)
    times : (T,) diffusion times of the HKS filters to draw, or None
    waiting : str, optional
        What the comparison of two spectra waits for (default: a second mesh).
    """
    ax_evals, ax_ratio, ax_wks, ax_heat = axes
    for ax in axes:
        ax.clear()
    drawn = SpectrumDrawing(
        eigenvalues=[np.asarray(e, np.float64) for e in spectra_evals],
        wks_energies=None if energies is None else np.asarray(energies, np.float64),
        heat_times=None if times is None else np.asarray(times, np.float64), sigma=sigma)

    ax = ax_evals
    ax.set_title("Eigenvalues λ_k, log scale (paper Fig. 3)", fontsize=9)
    ax.set_xlabel("index k", fontsize=8)
    ax.set_ylabel("λ_k  (1/area)", fontsize=8)
    if not drawn.eigenvalues:
        for a in axes:
            a.text(0.5, 0.5, waiting or "No spectrum yet.", ha="center", va="center",
                   transform=a.transAxes, color="gray")
        return drawn
    for i, (values, name) in enumerate(zip(drawn.eigenvalues, names)):
        k = np.arange(1, values.shape[0] + 1)
        ax.plot(k, values, "o", ms=3.0 if i == 0 else 2.2, mfc="none" if i == 0 else None,
                color=SLOT_COLORS[i % 2], label=name)
    ax.set_yscale("log")
    ax.yaxis.set_minor_formatter(NullFormatter())
    _legend(ax, 7)
    ax.grid(True, which="both", alpha=0.2)

    ax = ax_ratio
    ax.set_title("How far each eigenvalue moved from A to B", fontsize=9)
    ax.set_xlabel("index k", fontsize=8)
    ax.set_ylabel("log(λ_k(B)/λ_k(A))", fontsize=8)
    if len(drawn.eigenvalues) >= 2:
        drawn.ratio = log_eigenvalue_ratio(drawn.eigenvalues[0], drawn.eigenvalues[1])
        k = np.arange(1, drawn.ratio.shape[0] + 1)
        ax.plot(k, drawn.ratio, ".", ms=3, color="#444444", label="one dot per k")
        ax.axhline(0.0, color="black", lw=0.6)
        if sigma is not None:
            ax.axhspan(-sigma, sigma, color=SLOT_COLORS[0], alpha=0.12,
                       label=f"±σ of the WKS filters (σ = {sigma:.3g})")
        _legend(ax, 7)
        ax.grid(True, alpha=0.2)
    else:
        ax.text(0.5, 0.5, waiting or "Open a second mesh to compare spectra.", ha="center",
                va="center", transform=ax.transAxes, color="gray")

    first = min(float(v[0]) for v in drawn.eigenvalues)
    last = max(float(v[-1]) for v in drawn.eigenvalues)
    lambdas = np.geomspace(first / 2, last * 2, 600)
    drawn.filter_lambdas = lambdas
    reference = drawn.eigenvalues[0]
    ax = ax_wks
    ax.set_title("WKS: band-pass filters f_E(λ)², energies of the band", fontsize=9)
    ax.set_xlabel("eigenvalue λ  (1/area)", fontsize=8)
    ax.set_ylabel("weight", fontsize=8)
    if drawn.wks_energies is not None and sigma is not None:
        drawn.wks_curves = log_normal_filters(lambdas, drawn.wks_energies, sigma)
        colors = _ramp(len(drawn.wks_energies))
        for j, e in enumerate(drawn.wks_energies):
            ax.plot(lambdas, drawn.wks_curves[:, j], color=colors[j], lw=1.3,
                    label=f"e = {e:.2f}" if j in (0, len(drawn.wks_energies) - 1) else None)
        _legend(ax, 6)
    else:
        ax.text(0.5, 0.5, "Choose the WKS to see its filters.", ha="center", va="center",
                transform=ax.transAxes, color="gray")
    _rug(ax, reference, SLOT_COLORS[0])
    ax.set_xscale("log")
    ax.set_ylim(-0.08, 1.08)
    ax.grid(True, which="major", alpha=0.2)

    ax = ax_heat
    ax.set_title("HKS: low-pass filters e^(−λt), all keep the lowest λ", fontsize=9)
    ax.set_xlabel("eigenvalue λ  (1/area)", fontsize=8)
    ax.set_ylabel("weight", fontsize=8)
    if drawn.heat_times is not None:
        drawn.heat_curves = heat_filters(lambdas, drawn.heat_times)
        colors = _ramp(len(drawn.heat_times), "Purples")
        for j, t in enumerate(drawn.heat_times):
            ax.plot(lambdas, drawn.heat_curves[:, j], color=colors[j], lw=1.3,
                    label=f"t = {t:.2g}" if j in (0, len(drawn.heat_times) - 1) else None)
        _legend(ax, 6)
    _rug(ax, reference, SLOT_COLORS[0])
    ax.set_xscale("log")
    ax.set_ylim(-0.08, 1.08)
    ax.grid(True, which="major", alpha=0.2)
    for a in axes:
        a.tick_params(labelsize=7)
    return drawn


def band_samples(n_columns: int, band: tuple[int, int] | None, at_most: int = 9) -> np.ndarray:
    """At most ``at_most`` evenly spread column indices inside ``band`` = (start, stop),
    both ends included: which filters of the band to draw without drawing a hundred."""
    start, stop = band if band is not None else (0, n_columns)
    count = max(1, min(at_most, stop - start))
    return np.unique(np.round(np.linspace(start, stop - 1, count)).astype(np.int64))


@dataclass
class PoseSpectraDrawing:
    """What :func:`draw_pose_spectra` drew.

    Attributes
    ----------
    eigenvalues : (P, k) float64
        Row p: the eigenvalues of pose p (the k all poses have).
    spread : (k,) float64
        Standard deviation over the poses of log λ_k.
    sigma : float or None
    """

    eigenvalues: np.ndarray
    spread: np.ndarray
    sigma: Optional[float] = None


def draw_pose_spectra(ax_values, ax_spread, spectra_evals: Sequence[np.ndarray], title: str,
                      sigma: Optional[float] = None) -> PoseSpectraDrawing:
    """Paper Fig. 3: the eigenvalues of several poses of one shape on a log scale (blue
    circles, one per pose and k) and, below, how much log λ_k varies across the poses (its
    standard deviation over the poses, per k) beside the σ of the WKS filters.

    Eq. (9): if articulation changes each log λ_k by a normal variable of one spread, the lower
    plot is flat, whatever k.
    """
    k = min(len(e) for e in spectra_evals)
    values = np.array([np.asarray(e, np.float64)[:k] for e in spectra_evals])
    spread = np.log(values).std(axis=0, ddof=1) if values.shape[0] > 1 else np.zeros(k)
    index = np.arange(1, k + 1)
    ax_values.clear()
    for row in values:
        ax_values.plot(index, row, "o", ms=2.6, mfc="none", mew=0.6, color=SLOT_COLORS[0],
                       alpha=0.7)
    ax_values.set_yscale("log")
    ax_values.yaxis.set_minor_formatter(NullFormatter())
    ax_values.set_title(f"{title}: {values.shape[0]} poses", fontsize=9)
    ax_values.set_xlabel("index k", fontsize=8)
    ax_values.set_ylabel("λ_k  (1/area, log scale)", fontsize=8)
    ax_values.grid(True, which="both", alpha=0.2)
    ax_spread.clear()
    ax_spread.plot(index, spread, ".", ms=3, color="#444444", label="std of log λ_k over poses")
    if sigma is not None:
        ax_spread.axhline(sigma, color=SLOT_COLORS[1], lw=1.0,
                          label=f"σ of the WKS filters ({sigma:.3g})")
    ax_spread.set_xlabel("index k", fontsize=8)
    ax_spread.set_ylabel("std of log λ_k", fontsize=8)
    ax_spread.set_ylim(bottom=0)
    ax_spread.legend(fontsize=7, loc="upper right", framealpha=0.7)
    ax_spread.grid(True, alpha=0.2)
    for ax in (ax_values, ax_spread):
        ax.tick_params(labelsize=7)
    return PoseSpectraDrawing(values, spread, sigma)
