"""The viewer: Qt (through qtpy) and pyvista on top of :mod:`wksviewer.core`.

:mod:`.state` is the session model and imports no Qt; :mod:`.workers` runs the long jobs,
:mod:`.scene` draws, :mod:`.window` is the main window, :mod:`.docks` is where extra docks
register, and :func:`.main.run_app` starts it all. Importing this package imports no Qt.
"""
