"""The Match dock (see :mod:`wksviewer.app.match_panel`)."""
from ..match_panel import make_match_dock  # noqa: F401 - importing registers the dock
