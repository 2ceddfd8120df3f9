"""Feature points and the greedy shape matching of the paper's Sec. 3.4.

* :func:`farthest_point_features` — Sec. 3.3 step 1: "sequentially detect the most
  distinguished feature points (those which are most distant in feature space)". The first
  point is the one farthest from the mean descriptor; each next one is the vertex whose feature
  distance to the chosen set (the nearest chosen point) is largest. Distances are the
  descriptor's own (eq. 11 for the WKS, L2 for the HKS).
* :func:`greedy_matching` — Sec. 3.4: feature points on both shapes, the ``k`` best matching
  feature points on B for each one on A, the pair with the smallest feature distance first,
  then repeatedly the candidate pair whose geodesic distances to the pairs already matched
  agree best (mean absolute difference, both shapes at unit area).
* :func:`dense_map` — "straight-forward to extend this matching to all points": each vertex of
  A goes to the vertex of B whose vector of geodesic distances to the matched points is
  nearest (least squares) to its own.
* :func:`match_pair` — all of it for a pair of meshes, judged against a ground truth: what the
  app's Match dock runs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from .correspondence import Correspondence
from .distance import feature_distance
from .geodesic import GeodesicSolver
from .mesh import Mesh
from .progress import CancelFn, ProgressFn, check_cancel, sub_progress

__all__ = ["farthest_point_features", "Matching", "greedy_matching", "dense_map", "PairMatching",
           "match_pair"]


def farthest_point_features(values: np.ndarray, count: int, metric: str = "wks",
                            delta: float = 1.0, band=None, candidates: Optional[np.ndarray] = None,
                            start: Optional[int] = None, progress: Optional[ProgressFn] = None,
                            cancel: Optional[CancelFn] = None) -> np.ndarray:
    """Farthest-point sampling in feature space (Sec. 3.3 step 1).

    Parameters
    ----------
    values : (n, M) float
        Descriptors of one mesh.
    count : int
        How many feature points.
    metric : {"wks", "l2"}
        The descriptor's distance (:func:`~wksviewer.core.distance.feature_distance`).
    delta : float
        Quadrature weight of eq. (11).
    band : (start, stop) columns, optional
    candidates : (n,) bool, optional
        Vertices that may be chosen (for instance those with a known correspondent, or on a
        face); all by default.
    start : int, optional
        The first point; by default the candidate farthest from the mean descriptor.

    Returns
    -------
    (c,) int64
        Vertex indices in the order chosen; ``c < count`` only when fewer distinct descriptors
        exist among the candidates.
    """
    values = np.asarray(values)
    n = values.shape[0]
    if count < 1:
        raise ValueError(f"count must be at least 1, got {count}")
    allowed = np.ones(n, bool) if candidates is None else np.asarray(candidates, bool)
    if allowed.shape != (n,):
        raise ValueError(f"candidates must be ({n},) bool, got shape {allowed.shape}")
    if not allowed.any():
        raise ValueError("no candidate vertices to sample from")
    if start is None:
        mean = values[allowed].mean(axis=0)
        far = feature_distance(metric, mean, values, delta, band)
        far[~allowed] = -np.inf
        start = int(np.argmax(far))
    elif not allowed[start]:
        raise ValueError(f"start vertex {start} is not a candidate")
    chosen = [int(start)]
    nearest = feature_distance(metric, values[start], values, delta, band)
    nearest[~allowed] = -np.inf
    nearest[start] = -np.inf
    total = min(count, int(allowed.sum()))
    while len(chosen) < total:
        if len(chosen) % 32 == 0:
            check_cancel(cancel)
            if progress:
                progress(len(chosen) / total, "feature points")
        following = int(np.argmax(nearest))
        if not nearest[following] > 0:  # only copies of chosen descriptors are left
            break
        chosen.append(following)
        nearest = np.minimum(nearest, feature_distance(metric, values[following], values, delta,
                                                       band))
        nearest[following] = -np.inf
    if progress:
        progress(1.0, "feature points")
    return np.asarray(chosen, np.int64)


@dataclass(frozen=True)
class Matching:
    """A sparse correspondence between feature points of A and B, in the order it was built.

    Attributes
    ----------
    source : (m,) int64
        Vertices of A.
    target : (m,) int64
        Their matched vertices of B.
    feature_distance : (m,) float64
        Descriptor distance of each pair.
    disagreement : (m,) float64
        Mean |g_A(a, a_i) − g_B(b, b_i)| over the pairs (a_i, b_i) matched before it, at unit
        area (geodesic distance divided by √area); 0 for the first pair.
    """

    source: np.ndarray
    target: np.ndarray
    feature_distance: np.ndarray
    disagreement: np.ndarray

    def __len__(self) -> int:
        return int(self.source.shape[0])


def greedy_matching(values_a: np.ndarray, values_b: np.ndarray, features_a: np.ndarray,
                    features_b: np.ndarray, geodesics_a: np.ndarray, geodesics_b: np.ndarray,
                    candidates: int = 5, metric: str = "wks", delta: float = 1.0, band=None,
                    cancel: Optional[CancelFn] = None) -> Matching:
    """The greedy matching of Sec. 3.4.

    Parameters
    ----------
    values_a, values_b : (n_a, M), (n_b, M) float
        Descriptors of both meshes on one grid.
    features_a, features_b : (p,), (q,) int
        Feature points on each mesh (:func:`farthest_point_features`).
    geodesics_a : (p, p) float
        Geodesic distances between A's feature points, divided by √area of A.
    geodesics_b : (q, q) float
        The same for B.
    candidates : int
        k, the best matching feature points of B kept for each feature point of A.
    metric, delta, band
        The descriptor's distance.

    Returns
    -------
    Matching
        One-to-one: no vertex of either mesh is used twice. Feature points of A whose
        candidates were all taken stay unmatched.
    """
    features_a = np.asarray(features_a, np.int64)
    features_b = np.asarray(features_b, np.int64)
    p, q = features_a.shape[0], features_b.shape[0]
    geodesics_a = np.asarray(geodesics_a, np.float64)
    geodesics_b = np.asarray(geodesics_b, np.float64)
    if geodesics_a.shape != (p, p) or geodesics_b.shape != (q, q):
        raise ValueError(f"geodesics must be ({p}, {p}) and ({q}, {q}), got "
                         f"{geodesics_a.shape} and {geodesics_b.shape}")
    if p == 0 or q == 0:
        raise ValueError("both meshes need at least one feature point")
    k = int(min(max(candidates, 1), q))
    targets_b = np.asarray(values_b)[features_b]
    features = np.empty((p, q))
    for i, a in enumerate(features_a):
        features[i] = feature_distance(metric, np.asarray(values_a)[a], targets_b, delta, band)
    # step 2: the k best matching feature points of B for each of A (ties by index)
    best = np.argsort(features, axis=1, kind="stable")[:, :k]
    pair_a = np.repeat(np.arange(p), k)
    pair_b = best.ravel()
    pair_feature = features[pair_a, pair_b]
    # step 3: the closest pair in feature space starts the matching
    first = int(np.lexsort((np.arange(pair_a.size), pair_feature))[0])
    open_pair = np.ones(pair_a.size, bool)
    disagreement_sum = np.zeros(pair_a.size)
    chosen, scores = [], []
    score = 0.0
    current = first
    while True:
        chosen.append(current)
        scores.append(score)
        i, j = pair_a[current], pair_b[current]
        open_pair &= (pair_a != i) & (pair_b != j)
        if not open_pair.any():
            break
        check_cancel(cancel)
        disagreement_sum += np.abs(geodesics_a[pair_a, i] - geodesics_b[pair_b, j])
        # step 4: the pair whose geodesic distances to the matched points agree best;
        # the feature distance breaks ties (symmetric shapes give exact ties)
        mean = np.where(open_pair, disagreement_sum / len(chosen), np.inf)
        current = int(np.lexsort((pair_feature, mean))[0])
        score = float(mean[current])
    chosen = np.asarray(chosen, np.int64)
    return Matching(features_a[pair_a[chosen]], features_b[pair_b[chosen]],
                    pair_feature[chosen].astype(np.float64), np.asarray(scores, np.float64))


def dense_map(geodesics_a: np.ndarray, geodesics_b: np.ndarray, chunk: int = 2048,
              cancel: Optional[CancelFn] = None) -> np.ndarray:
    """Extend a sparse matching to every vertex of A by geodesic distances to matched points.

    Parameters
    ----------
    geodesics_a : (m, n_a) float
        Row i: geodesic distances on A from the i-th matched source point, divided by √area.
    geodesics_b : (m, n_b) float
        Row i: the same on B from the i-th matched target point.

    Returns
    -------
    (n_a,) int64
        For each vertex x of A the vertex y of B minimizing Σ_i (g_A(a_i, x) − g_B(b_i, y))².
    """
    geodesics_a = np.asarray(geodesics_a, np.float64)
    geodesics_b = np.asarray(geodesics_b, np.float64)
    if geodesics_a.ndim != 2 or geodesics_b.ndim != 2 or \
            geodesics_a.shape[0] != geodesics_b.shape[0]:
        raise ValueError(f"geodesics must be (m, n_a) and (m, n_b), got {geodesics_a.shape} "
                         f"and {geodesics_b.shape}")
    # unreachable vertices (another component) must not produce inf − inf
    big = 1e6
    ga = np.where(np.isfinite(geodesics_a), geodesics_a, big).T
    gb = np.where(np.isfinite(geodesics_b), geodesics_b, big).T
    norm_b = np.einsum("ij,ij->i", gb, gb)
    out = np.empty(ga.shape[0], np.int64)
    for start in range(0, ga.shape[0], chunk):
        check_cancel(cancel)
        block = ga[start:start + chunk]
        # |a − b|² = |b|² − 2 a·b + |a|²; the last term does not change the argmin
        out[start:start + chunk] = np.argmin(norm_b[None, :] - 2.0 * block @ gb.T, axis=1)
    return out


@dataclass(frozen=True)
class PairMatching:
    """The greedy matching of a pair (what the Match dock draws) and, with a ground truth, how
    far each pair is from it.

    Attributes
    ----------
    matching : Matching
    errors : (m,) float64 or None
        Geodesic distance on B, divided by √area, from each matched vertex to the nearest true
        correspondent of its source; NaN for a pair whose source has no known correspondent
        (a partial ground truth: holes, new topology, resampling); None without a ground truth.
    """

    matching: Matching
    errors: Optional[np.ndarray]

    @property
    def judged(self) -> np.ndarray:
        """(m,) bool: the pairs whose source has a known correspondent (all False without a
        ground truth)."""
        if self.errors is None:
            return np.zeros(len(self.matching), bool)
        return ~np.isnan(self.errors)


def match_pair(mesh_a: Mesh, mesh_b: Mesh, values_a: np.ndarray, values_b: np.ndarray,
               metric: str, delta: float, band, count: int = 40, candidates: int = 5,
               truth: Optional[Correspondence] = None, progress: Optional[ProgressFn] = None,
               cancel: Optional[CancelFn] = None) -> PairMatching:
    """Feature points on both meshes (:func:`farthest_point_features`, on the vertices that
    faces use), heat-method geodesics between them at unit area, the greedy matching of
    Sec. 3.4, and the geodesic error of each pair whose source ``truth`` knows.

    Parameters
    ----------
    mesh_a, mesh_b : Mesh
    values_a, values_b : (n_a, M), (n_b, M) float
        Descriptors on one grid.
    metric, delta, band
        The descriptor's distance and the energy band (columns).
    count : int
        Feature points on each mesh.
    candidates : int
        k best feature points of B kept for each of A.
    truth : Correspondence, optional
        The ground truth B → A. A pair is judged when its vertex of A has at least one
        correspondent on B; the others get a NaN error (:attr:`PairMatching.judged`).
    """
    report = sub_progress(progress, 0.0, 1.0)
    used_a, used_b = mesh_a.used_vertices, mesh_b.used_vertices
    report(0.0, "feature points")
    features_a = farthest_point_features(values_a, count, metric, delta, band, candidates=used_a,
                                         cancel=cancel)
    features_b = farthest_point_features(values_b, count, metric, delta, band, candidates=used_b,
                                         cancel=cancel)
    solver_a, solver_b = GeodesicSolver(mesh_a, "heat"), GeodesicSolver(mesh_b, "heat")
    scale_a, scale_b = 1 / np.sqrt(mesh_a.area()), 1 / np.sqrt(mesh_b.area())
    geodesics_a = solver_a.from_sources(features_a, sub_progress(report, 0.1, 0.45),
                                        cancel)[:, features_a] * scale_a
    geodesics_b = solver_b.from_sources(features_b, sub_progress(report, 0.45, 0.8),
                                        cancel)[:, features_b] * scale_b
    report(0.8, "greedy matching")
    matching = greedy_matching(values_a, values_b, features_a, features_b, geodesics_a,
                               geodesics_b, candidates, metric, delta, band, cancel)
    errors = None
    if truth is not None:
        report(0.9, "errors against the ground truth")
        errors = np.full(len(matching), np.nan)
        for i, (a, b) in enumerate(zip(matching.source, matching.target)):
            known = truth.targets(int(a))
            if known.size:
                errors[i] = min(solver_b.from_source(int(t), keep=False)[b]
                                for t in known) * scale_b
            check_cancel(cancel)
    report(1.0, "matched")
    return PairMatching(matching, errors)
