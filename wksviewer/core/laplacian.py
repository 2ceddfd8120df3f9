"""The discrete Laplace–Beltrami operator: cotangent stiffness L and lumped mass M.

Convention (the README states it too): L is positive semi-definite,
``L_ij = -(cot α_ij + cot β_ij) / 2`` for an edge ij and ``L_ii = -Σ_j L_ij``; M is diagonal
with one third of the area of every face around a vertex. The eigenproblem is
``L φ = λ M φ`` with λ ≥ 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .mesh import Mesh, Topology, lumped_mass

# SciPy loads where a sparse matrix is first made, not when this module is imported (0.3 s of
# the viewer's start, which reads its spectra from the cache and needs none)
if TYPE_CHECKING:
    import scipy.sparse as sp

__all__ = ["Operators", "cotan_laplacian", "lumped_mass", "build_operators"]

LAPLACIANS = ("auto", "cotan", "robust")


@dataclass(frozen=True)
class Operators:
    """Stiffness and mass of one mesh (original scale; see :func:`build_operators`).

    Attributes
    ----------
    stiffness : (n, n) scipy.sparse.csr_matrix, float64
        L, positive semi-definite, rows and columns of unused vertices are zero.
    mass : (n,) float64
        Diagonal of the lumped mass matrix M (zero for vertices on no face).
    laplacian : str
        ``"cotan"`` or ``"robust"`` (Sharp & Crane 2020, tufted intrinsic Delaunay).
    reason : str
        Why that Laplacian was chosen, in words for the user.
    topology : Topology
    """

    stiffness: sp.csr_matrix
    mass: np.ndarray
    laplacian: str
    reason: str
    topology: Topology


def cotan_laplacian(vertices: np.ndarray, faces: np.ndarray) -> sp.csr_matrix:
    """Cotangent stiffness matrix L (positive semi-definite).

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int, non-degenerate triangles

    Returns
    -------
    (n, n) csr_matrix, float64
    """
    n = vertices.shape[0]
    v0, v1, v2 = (vertices[faces[:, c]] for c in range(3))
    double_area = np.linalg.norm(np.cross(v1 - v0, v2 - v0), axis=1)
    double_area = np.maximum(double_area, np.finfo(float).tiny)
    # cot of the angle at each corner: dot / |cross| of the two edges leaving it
    cot0 = np.einsum("ij,ij->i", v1 - v0, v2 - v0) / double_area
    cot1 = np.einsum("ij,ij->i", v2 - v1, v0 - v1) / double_area
    cot2 = np.einsum("ij,ij->i", v0 - v2, v1 - v2) / double_area
    i = np.concatenate([faces[:, 1], faces[:, 2], faces[:, 0]])
    j = np.concatenate([faces[:, 2], faces[:, 0], faces[:, 1]])
    w = 0.5 * np.concatenate([cot0, cot1, cot2])
    import scipy.sparse as sp

    off = sp.coo_matrix((-w, (i, j)), shape=(n, n))
    off = off + off.T
    diagonal = -np.asarray(off.sum(axis=1)).ravel()
    return (off + sp.diags(diagonal)).tocsr()


def build_operators(mesh: Mesh, laplacian: str = "auto") -> Operators:
    """L and M for a mesh, at its original scale.

    Parameters
    ----------
    laplacian : {"auto", "cotan", "robust"}
        ``"auto"`` takes the cotangent Laplacian unless the mesh has non-manifold edges, where
        the robust Laplacian of Sharp & Crane (2020) is used instead.
    """
    if laplacian not in LAPLACIANS:
        raise ValueError(f"laplacian must be one of {LAPLACIANS}, got {laplacian!r}")
    topology = mesh.topology
    if laplacian == "auto":
        if topology.nonmanifold_edges:
            laplacian = "robust"
            reason = (f"robust Laplacian (Sharp & Crane 2020): the mesh has "
                      f"{topology.nonmanifold_edges} non-manifold edges")
        else:
            laplacian = "cotan"
            reason = "cotangent Laplacian: the mesh is edge-manifold"
    else:
        reason = f"{laplacian} Laplacian, as requested"

    if laplacian == "cotan":
        stiffness = cotan_laplacian(mesh.vertices, mesh.faces)
        mass = np.array(mesh.mass)
    else:
        stiffness, mass = _robust(mesh)
    return Operators(stiffness, mass, laplacian, reason, topology)


def _robust(mesh: Mesh):
    import robust_laplacian

    used = mesh.used_vertices
    index = np.cumsum(used) - 1
    stiffness_used, mass_used = robust_laplacian.mesh_laplacian(
        np.ascontiguousarray(mesh.vertices[used]), np.ascontiguousarray(index[mesh.faces]))
    # scatter back to file indices; unused vertices keep zero rows and zero mass
    keep = np.flatnonzero(used)
    stiffness_used = stiffness_used.tocoo()
    n = mesh.n_vertices
    import scipy.sparse as sp

    stiffness = sp.coo_matrix(
        (stiffness_used.data, (keep[stiffness_used.row], keep[stiffness_used.col])), shape=(n, n)
    ).tocsr()
    mass = np.zeros(n)
    mass[keep] = mass_used.diagonal()
    return stiffness, mass
