"""Extra docks. Every module in this package is imported when the main window is built;
a module registers its dock factory with :func:`wksviewer.app.docks.register_dock`
(see :mod:`wksviewer.app.docks`). Adding a panel is adding a file here."""
