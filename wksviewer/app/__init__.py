"""The viewer: Qt (through qtpy) and pyvista on top of :mod:`wksviewer.core`.

:mod:`.session` is the model and imports no Qt; :mod:`.workers` runs the long jobs;
:mod:`.scene` draws the 3D views; :mod:`.plots` draws the teaching figures (matplotlib, no
Qt); :mod:`.docks` holds one module per dock; :mod:`.window` is the main window and
:mod:`.examples` its File → Examples; :func:`.main.run_app` starts it all. Importing this
package imports no Qt.
"""
