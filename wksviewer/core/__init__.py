"""The numerical core: meshes, Laplacians, spectra, signatures and distances.

Numbers only: nothing here imports Qt, pyvista or VTK.
"""

from .descriptors import KINDS, Descriptors, compute_descriptors
from .distance import best_matches, l2_distance, wks_distance
from .jobs import Cancelled
from .mesh import Mesh, MeshError, load_mesh, mesh_from_arrays
from .signatures import EnergyGrid, TimeGrid, energy_grid, hks, time_grid, wks
from .spectrum import Spectrum, compute_spectrum

__all__ = [
    "Cancelled", "Descriptors", "EnergyGrid", "KINDS", "Mesh", "MeshError", "Spectrum",
    "TimeGrid", "best_matches", "compute_descriptors", "compute_spectrum", "energy_grid", "hks",
    "l2_distance", "load_mesh", "mesh_from_arrays", "time_grid", "wks", "wks_distance",
]
