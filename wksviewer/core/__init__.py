"""The numerical core: meshes, Laplacians, spectra, signatures and distances.

Numbers only: nothing here imports Qt, pyvista or VTK (``tests/core/test_layers.py`` proves it).
"""

from .descriptors import DESCRIPTOR_KINDS, Descriptors, compute_descriptors
from .distance import best_matches, l2_distance, wks_distance
from .mesh import Mesh, MeshError, mesh_from_arrays
from .meshio import load_mesh, write_mesh
from .progress import Cancelled
from .signatures import EnergyGrid, TimeGrid, energy_grid, hks, time_grid, wks
from .spectrum import Spectrum, compute_spectrum

__all__ = [
    "Cancelled", "DESCRIPTOR_KINDS", "Descriptors", "EnergyGrid", "Mesh", "MeshError",
    "Spectrum", "TimeGrid", "best_matches", "compute_descriptors", "compute_spectrum",
    "energy_grid", "hks", "l2_distance", "load_mesh", "mesh_from_arrays", "time_grid", "wks",
    "wks_distance", "write_mesh",
]
