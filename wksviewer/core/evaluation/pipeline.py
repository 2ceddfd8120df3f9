"""One pair evaluated: descriptors, reference points, ranks and geodesic errors per descriptor.

:func:`evaluate_pair` is what ``wksviewer eval`` runs; with ``fps_space="union"`` every
descriptor is scored on the union of all descriptors' feature points (each one's own points stay
marked, so the paper's numbers come out of the same run) and can be compared paired.
"""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np

from ..correspondence import Correspondence, CorrespondenceError
from ..descriptors import DESCRIPTOR_KINDS, DESCRIPTOR_NAMES, compute_descriptors
from ..geodesic import GEODESIC_NAMES, GeodesicSolver
from ..mesh import Mesh
from ..progress import CancelFn, ProgressFn, check_cancel, sub_progress
from ..signatures import MARGIN, SIGMA_STEPS
from ..spectrum import Spectrum
from .metrics import DescriptorEvaluation, geodesic_errors, hit_rate_at
from .ranks import match_ranks
from .references import FPS_SPACES, ReferenceSpec, choose_references, parse_references
from .report import Evaluation

__all__ = ["evaluate_pair", "random_hit_rate", "QUICK_REFERENCES", "QUICK_PERCENT"]


def _union(sets: Sequence[np.ndarray]) -> np.ndarray:
    """Union of index arrays in order of first appearance."""
    joined = np.concatenate([np.asarray(s, np.int64) for s in sets])
    _, first = np.unique(joined, return_index=True)
    return joined[np.sort(first)]


def evaluate_pair(mesh_a: Mesh, mesh_b: Mesh, spectrum_a: Spectrum, spectrum_b: Spectrum,
                  truth: Correspondence, kinds: Sequence[str] = DESCRIPTOR_KINDS,
                  references: ReferenceSpec | str = "fps:100", geodesic: Optional[str] = "heat",
                  seed: int = 0, max_percent: float = 5.0, n_energies: int = 100,
                  sigma_steps: float = SIGMA_STEPS, fps_space: Optional[str] = None,
                  margin: float = MARGIN,
                  progress: Optional[ProgressFn] = None,
                  cancel: Optional[CancelFn] = None) -> Evaluation:
    """Hit rates and geodesic errors of each descriptor kind for the pair A → B.

    Parameters
    ----------
    mesh_a, mesh_b : Mesh
    spectrum_a, spectrum_b : Spectrum
        Their spectra (:func:`~wksviewer.core.spectrum.compute_spectrum`).
    truth : Correspondence
    kinds : sequence of {"wks", "hks", "shks"}
    references : ReferenceSpec or str
        ``fps:COUNT`` samples COUNT feature points (where: ``fps_space``); ``random:COUNT``
        (seeded by ``seed``) and ``all`` are shared by all kinds.
    geodesic : {"heat", "graph"} or None
        How geodesic errors are measured; ``None`` skips them (errors are then NaN).
    max_percent : float
        The hit-rate curve runs over k = 1..round(max_percent·N_B/100).
    n_energies, sigma_steps, margin
        Descriptor grid (see :func:`~wksviewer.core.descriptors.compute_descriptors`).
    fps_space : {"own", "union", "wks", "hks", "shks"}, optional
        Where ``fps`` references are sampled. ``"own"`` (or None): each kind in its own feature
        space and scored on its own points (the paper's protocol). ``"union"``: the same
        samples, but every kind is scored on the union of all kinds' points, with its own
        marked (:attr:`DescriptorEvaluation.own`), so kinds can be compared on the same points
        (:func:`compare_paired`). A kind: that descriptor's space for every kind.
    """
    spec = parse_references(references) if isinstance(references, str) else references
    if truth.n_source != mesh_a.n_vertices or truth.n_target != mesh_b.n_vertices:
        raise CorrespondenceError(f"the ground truth maps {truth.n_target} vertices onto "
                               f"{truth.n_source}, but the meshes have {mesh_b.n_vertices} (B) "
                               f"and {mesh_a.n_vertices} (A)")
    kinds = list(kinds)
    for kind in kinds:
        if kind not in DESCRIPTOR_KINDS:
            raise ValueError(f"unknown descriptor kind {kind!r}; choose from {DESCRIPTOR_KINDS}")
    candidates = truth.has_target & (spectrum_a.mass > 0)
    usable_b = spectrum_b.mass > 0
    if fps_space is None:
        fps_space = "own"
    if fps_space not in FPS_SPACES:
        raise ValueError(f"unknown feature-point space {fps_space!r}; choose from "
                         f"{', '.join(FPS_SPACES)}")
    share = 0.85 if geodesic else 1.0
    descriptors = {}
    for number, kind in enumerate(kinds):
        report = sub_progress(progress, 0.1 * share * number / len(kinds),
                              0.1 * share * (number + 1) / len(kinds))
        report(0.0, f"{DESCRIPTOR_NAMES[kind]} descriptors")
        descriptors[kind] = compute_descriptors([spectrum_a, spectrum_b], kind, n_energies,
                                                sigma_steps, margin)
        check_cancel(cancel)
    own: dict[str, np.ndarray] = {}
    shared_refs = None
    if spec.mode != "fps":
        shared_refs = choose_references(spec, None, candidates, seed=seed)
    elif fps_space in DESCRIPTOR_KINDS:
        space = descriptors[fps_space] if fps_space in descriptors else \
            compute_descriptors([spectrum_a, spectrum_b], fps_space, n_energies, sigma_steps,
                                margin)
        shared_refs = choose_references(spec, space.values[0], candidates, space.metric,
                                        space.delta, seed, cancel)
    else:
        for kind in kinds:
            if progress:
                progress(0.1 * share, f"{DESCRIPTOR_NAMES[kind]} feature points")
            d = descriptors[kind]
            own[kind] = choose_references(spec, d.values[0], candidates, d.metric, d.delta,
                                          seed, cancel)
        if fps_space == "union":
            shared_refs = _union([own[kind] for kind in kinds])
    found = []
    for number, kind in enumerate(kinds):
        report = sub_progress(progress, share * (0.1 + 0.9 * number / len(kinds)),
                              share * (0.1 + 0.9 * (number + 1) / len(kinds)))
        d = descriptors[kind]
        values_a, values_b = d.values
        refs = shared_refs if shared_refs is not None else own[kind]
        ranks, best = match_ranks(values_a, values_b, refs, truth, d.metric, d.delta,
                                  usable_b=usable_b,
                                  progress=_relabel(report, DESCRIPTOR_NAMES[kind]), cancel=cancel)
        mark = np.isin(refs, own[kind]) if fps_space == "union" and kind in own else None
        found.append((kind, refs, ranks, best, mark))
    if geodesic:
        solver = GeodesicSolver(mesh_b, geodesic)
        errors = geodesic_errors(solver, [f[3] for f in found], [f[1] for f in found], truth,
                                 sub_progress(progress, share, 1.0), cancel)
        method = GEODESIC_NAMES[geodesic]
    else:
        errors = [np.full(f[1].shape[0], np.nan) for f in found]
        method = "not computed"
    results = tuple(DescriptorEvaluation(kind, refs, ranks, best, err, mesh_b.n_vertices, mark)
                    for (kind, refs, ranks, best, mark), err in zip(found, errors))
    if spec.mode != "fps" or fps_space == "own":
        label = str(spec)
    elif fps_space == "union":
        label = (f"{spec} in each descriptor's own space, all scored on their union "
                 f"({shared_refs.shape[0]} points)")
    else:
        label = f"{spec} in {DESCRIPTOR_NAMES[fps_space]} space"
    return Evaluation(mesh_a.name, mesh_b.name, label, method, results, max_percent)


def _relabel(progress: ProgressFn, label: str) -> ProgressFn:
    def report(fraction: float, message: str = "") -> None:
        progress(fraction, f"{label}: {message}")

    return report


#: Random reference vertices of the quick hit rate the docks show, and the share of B (%)
#: within which the true correspondent counts as found.
QUICK_REFERENCES = 300
QUICK_PERCENT = 1.0


def random_hit_rate(values_a: np.ndarray, values_b: np.ndarray, truth: Correspondence,
                    metric: str, delta: float, band=None, count: int = QUICK_REFERENCES,
                    percent: float = QUICK_PERCENT, seed: int = 0,
                    usable_a: Optional[np.ndarray] = None, usable_b: Optional[np.ndarray] = None,
                    progress: Optional[ProgressFn] = None,
                    cancel: Optional[CancelFn] = None) -> tuple[float, int]:
    """The hit rate at ``percent`` over ``count`` random reference vertices of A that have a
    correspondent (and are ``usable_a``): the quick score of a pair the Match and Perturb docks
    show. Returns (hit rate 0..1, number of reference vertices)."""
    candidates = truth.has_target.copy()
    if usable_a is not None:
        candidates &= np.asarray(usable_a, bool)
    references = choose_references(ReferenceSpec("random", count), None, candidates, seed=seed)
    ranks, _ = match_ranks(values_a, values_b, references, truth, metric, delta, band,
                           usable_b=usable_b, progress=progress, cancel=cancel)
    return hit_rate_at(ranks, values_b.shape[0], percent), int(references.size)
