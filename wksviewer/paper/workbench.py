"""Meshes, spectra, descriptors and perturbed copies for the figures, each made once per run.

Spectra come from :func:`~wksviewer.core.spectrum.compute_spectrum` with its on-disk cache, so
a second run (or the app after the command) reads them; descriptors from
:func:`~wksviewer.core.descriptors.compute_descriptors`, perturbations from
:func:`~wksviewer.core.perturb.perturb`. The :class:`Workbench` keeps what it made in memory
for the rest of the run and reports progress and checks cancel between steps.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from ..core.descriptors import Descriptors, compute_descriptors
from ..core.mesh import Mesh
from ..core.meshio import load_mesh
from ..core.perturb import Perturbation, perturb
from ..core.progress import CancelFn, ProgressFn, check_cancel
from ..core.signatures import MARGIN, N_ENERGIES, SIGMA_STEPS
from ..core.spectrum import Spectrum, compute_spectrum
from .data import DataError, Pose, Shape, demo_pose

__all__ = ["Settings", "Workbench", "pose_difference"]


@dataclass(frozen=True)
class Settings:
    """The parameters every figure uses (the paper's Sec. 2.3 by default).

    Attributes
    ----------
    k : int
        N, the eigenpairs of each spectrum (the paper's 300).
    n_energies : int
        M, the energies of the WKS and times of the HKS (100).
    sigma_steps : float
        σ/δ (7).
    margin : float
        Ends of the energy grid from log E_1 and log E_N, in σ: the core's default
        (:data:`~wksviewer.core.signatures.MARGIN`).
    seed : int
        Seed of every perturbation.
    """

    k: int = 300
    n_energies: int = N_ENERGIES
    sigma_steps: float = SIGMA_STEPS
    margin: float = MARGIN
    seed: int = 0

    def describe(self) -> str:
        return (f"N = {self.k} eigenpairs, M = {self.n_energies} energies (times for the HKS), "
                f"σ = {self.sigma_steps:g}δ, energy grid margin {self.margin:g}σ, seed "
                f"{self.seed}")


def pose_difference(reference: Mesh, pose: Mesh) -> float:
    """How far ``pose`` is from ``reference`` after the best rigid motion (Kabsch; the vertex
    order is the correspondence): the RMS of the vertex distances over √(area of the
    reference)."""
    a = reference.vertices - reference.vertices.mean(axis=0)
    b = pose.vertices - pose.vertices.mean(axis=0)
    u, _, vt = np.linalg.svd(b.T @ a)
    flip = np.sign(np.linalg.det(u @ vt))
    rotation = u @ np.diag([1.0, 1.0, flip]) @ vt
    residual = b @ rotation - a
    return float(np.sqrt((residual ** 2).sum(axis=1).mean() / reference.area()))


@dataclass
class Workbench:
    """What the figures of one run compute with.

    Parameters
    ----------
    settings : Settings
    cache : bool or path
        The spectrum cache (see :func:`~wksviewer.core.spectrum.compute_spectrum`).
    cancel : callable() -> bool, optional
    """

    settings: Settings = field(default_factory=Settings)
    cache: object = True
    cancel: Optional[CancelFn] = None
    progress: Optional[ProgressFn] = None
    _meshes: dict = field(default_factory=dict)
    _spectra: dict = field(default_factory=dict)
    _descriptors: dict = field(default_factory=dict)
    _perturbed: dict = field(default_factory=dict)
    _fraction: float = 0.0

    def status(self, fraction: Optional[float], message: str) -> None:
        """Report progress (``fraction`` of the current figure; None: as far as the last
        report) and check cancel."""
        check_cancel(self.cancel)
        if fraction is None:
            fraction = self._fraction
        self._fraction = fraction
        if self.progress is not None:
            self.progress(fraction, message)

    # ------------------------------------------------------------------ meshes

    def mesh(self, pose: Pose) -> Mesh:
        """The mesh of ``pose``: its file read once, or the demo pose made once."""
        key = str(pose.path) if pose.path is not None else f"demo:{pose.demo_key}"
        if key not in self._meshes:
            check_cancel(self.cancel)
            self._meshes[key] = load_mesh(pose.path) if pose.path is not None \
                else demo_pose(pose.demo_key)
        return self._meshes[key]

    def meshes(self, shape: Shape) -> list[Mesh]:
        """Every pose of ``shape``; all must have the vertex count of the first."""
        meshes = [self.mesh(pose) for pose in shape.poses]
        for pose, mesh in zip(shape.poses, meshes):
            if mesh.n_vertices != meshes[0].n_vertices:
                raise DataError(f"{pose.path or pose.label}: {mesh.n_vertices} vertices, but "
                                f"{shape.poses[0].label} has {meshes[0].n_vertices}; the poses of "
                                "a shape must share one vertex order")
        return meshes

    def others(self, shape: Shape) -> list[int]:
        """The poses other than the reference, in the order the figures use them: the shape's
        ``partner`` first (if it names one), then from the farthest from the reference
        (:func:`pose_difference`) to the nearest."""
        meshes = self.meshes(shape)
        rest = sorted(range(1, len(meshes)),
                      key=lambda i: (-pose_difference(meshes[0], meshes[i]), i))
        if shape.partner is not None:
            rest.remove(shape.partner)
            rest.insert(0, shape.partner)
        return rest

    # ------------------------------------------------------------------ numbers

    def spectrum(self, mesh: Mesh) -> Spectrum:
        """The spectrum of ``mesh`` (N = settings.k) through the core's cache."""
        if mesh.hash not in self._spectra:
            self.status(None, f"spectrum of {mesh.name}")
            self._spectra[mesh.hash] = compute_spectrum(mesh, self.settings.k, cache=self.cache,
                                                        cancel=self.cancel)
        return self._spectra[mesh.hash]

    def descriptors(self, meshes, kind: str) -> Descriptors:
        """Descriptors of ``kind`` for ``meshes`` on their shared grid (the core's one path
        with the run's settings)."""
        key = (tuple(m.hash for m in meshes), kind)
        if key not in self._descriptors:
            spectra = [self.spectrum(m) for m in meshes]
            s = self.settings
            self._descriptors[key] = compute_descriptors(spectra, kind, s.n_energies,
                                                         s.sigma_steps, s.margin)
        return self._descriptors[key]

    def perturbed(self, mesh: Mesh, kind: str, strength: int) -> Perturbation:
        """``perturb(mesh, kind, strength, settings.seed)``, made once."""
        key = (mesh.hash, kind, strength)
        if key not in self._perturbed:
            self.status(None, f"{kind} {strength} of {mesh.name}")
            self._perturbed[key] = perturb(mesh, kind, strength, self.settings.seed,
                                           cancel=self.cancel)
        return self._perturbed[key]

    def cached_spectra(self) -> int:
        """How many spectra this run holds (for the report's notes)."""
        return len(self._spectra)
