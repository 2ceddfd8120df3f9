"""What the viewer draws (pyvista/VTK): :mod:`.viewer` the two main viewports, :mod:`.lines`
the line overlay across them, :mod:`.field_view` the Fields dock's view."""
