"""The Spectrum dock (paper Fig. 3 and Sec. 1.3): both meshes' eigenvalues, their log-ratio
against σ, and the WKS and HKS filter banks. The figure is drawn by
:func:`wksviewer.app.plots.spectrum.draw_spectrum`."""

from __future__ import annotations

from qtpy.QtWidgets import QVBoxLayout

from ..plots.spectrum import band_samples
from ..plots.spectrum import SpectrumDrawing, draw_spectrum, spectrum_axes
from ..session import SLOT_NAMES
from ._base import Dock
from ._canvas import FigureWidget

__all__ = ["SpectrumDock", "SpectrumPlot", "waiting_text"]


def waiting_text(session) -> str | None:
    """What the comparison of the two spectra waits for, in words (None: for nothing)."""
    missing = [SLOT_NAMES[i] for i, slot in enumerate(session.slots) if slot.mesh is None]
    computing = [SLOT_NAMES[i] for i, slot in enumerate(session.slots)
                 if slot.mesh is not None and slot.spectrum is None]
    if len(missing) == 2:
        return "Open a mesh to see its spectrum."
    if computing:
        return (f"Waiting for the spectrum of {' and '.join(computing)} "
                f"(or Reload, F5, if it was cancelled).")
    if missing:
        return "Open a second mesh to compare spectra."
    return None


class SpectrumPlot(FigureWidget):
    """The four-axes figure; :attr:`drawing` is what was drawn last."""

    def __init__(self, parent=None):
        super().__init__(parent, 9.0, 4.6)
        self.ax_evals, self.ax_ratio, self.ax_wks, self.ax_heat = spectrum_axes(self.figure)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addWidget(self.canvas, 1)
        self.canvas.setMinimumHeight(260)
        self.drawing = SpectrumDrawing()
        self.draw_spectra([], [], None, None, None)

    @property
    def axes(self) -> tuple:
        return self.ax_evals, self.ax_ratio, self.ax_wks, self.ax_heat

    def draw_spectra(self, spectra_evals, names, energies, sigma, times,
                     waiting=None) -> None:
        """Draw (see :func:`~wksviewer.app.plots.spectrum.draw_spectrum`)."""
        self.drawing = draw_spectrum(self.axes, spectra_evals, names, energies, sigma, times,
                                     waiting)
        self.draw()


class SpectrumDock(Dock):
    name = "teaching-spectrum"
    title = "Spectrum"
    area = "bottom"
    lazy = True
    tabify = True  # a tab beside the Fields and Signature docks

    def __init__(self, host):
        super().__init__(host)
        self.plot = SpectrumPlot(self)
        self.setWidget(self.plot)
        # new meshes and spectra end in new descriptors; of the parameters only the band
        # (which changes no descriptor) needs its own event
        self._connect("descriptors_changed")
        self._connect("parameters_changed",
                      slot=lambda names: self.refresh_if_shown() if "band" in names else None)
        self.refresh_if_shown()

    def refresh(self) -> None:
        s = self.session
        evals, names = [], []
        for slot, current in enumerate(s.slots):
            if current.spectrum is not None and current.mesh is not None:
                evals.append(current.spectrum.evals)
                names.append(f"{SLOT_NAMES[slot]}: {current.mesh.name}")
        d = s.descriptors
        energies = sigma = times = None
        if d is not None:
            from ...core.signatures import EnergyGrid, energy_grid, time_grid

            spectra = [c.spectrum for c in s.slots if c.spectrum is not None]
            columns = s.band_columns
            picks = band_samples(d.axis.shape[0], columns)
            if isinstance(d.grid, EnergyGrid):
                energies, sigma = d.grid.energies[picks], d.grid.sigma
                time = time_grid(*spectra, n_times=s.parameters.n_energies)
            else:
                time = d.grid
                # the WKS filters of the paper's σ, for comparison with the HKS's
                grid = energy_grid(*spectra, n_energies=s.parameters.n_energies,
                                   sigma_steps=s.parameters.variance)
                energies = grid.energies[band_samples(len(grid), None)]
                sigma = grid.sigma
            times = time.times[band_samples(len(time), None, at_most=7)]
        self.plot.draw_spectra(evals, names, energies, sigma, times, waiting_text(s))
