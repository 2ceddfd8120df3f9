"""The docks, one module each, and :data:`DOCKS`: the ones the main window adds, in order.

A dock is a :class:`~._base.Dock` subclass; the window instantiates each class of the list
with itself as the :class:`~._base.DockHost`, adds it to the area the class names, tabs it
with the dock before it when the class says so, and lists it in the View menu. A dock module
imports no other dock module (``tests/core/test_layers.py`` checks it).
"""

from __future__ import annotations

from ._base import Dock, DockHost
from .datasets import DatasetDock
from .fields import FieldsDock
from .match import MatchDock
from .paper import PaperDock
from .perturb import PerturbDock
from .pick import PickDock
from .signature import SignatureDock
from .spectrum import SpectrumDock
from .steer import SteerDock

__all__ = ["DOCKS", "VIEWER_DOCKS", "Dock", "DockHost", "SteerDock", "PickDock", "MatchDock",
           "PerturbDock", "FieldsDock", "SignatureDock", "SpectrumDock", "DatasetDock",
           "PaperDock"]

#: The viewer's own docks: what a window needs to be steered at all.
VIEWER_DOCKS = (SteerDock, PickDock)

#: Every dock of the main window, in the order it adds them (and lists them in View).
DOCKS = (SteerDock, PickDock, MatchDock, PerturbDock, FieldsDock, SpectrumDock, SignatureDock,
         DatasetDock, PaperDock)
