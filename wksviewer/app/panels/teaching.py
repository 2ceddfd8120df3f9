"""The teaching docks (Signature, Spectrum, Fields) and File → Examples; see
:mod:`wksviewer.app.teaching`."""

from ..teaching import register

register()
