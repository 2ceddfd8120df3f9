"""The Perturb dock (see :mod:`wksviewer.app.perturb_panel`)."""
from ..perturb_panel import make_perturb_dock  # noqa: F401 - importing registers the dock
