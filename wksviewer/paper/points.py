"""The points the figures show, chosen by rules (the paper chose its points by hand).

* :func:`feature_points`: farthest-point samples in the WKS feature space (Sec. 3.3 step 1):
  extremities such as feet, ears, the tail tip, the head.
* :func:`leg_point`: "a point on the leg" (Fig. 5): on the limb of the lowest feature point (a
  foot), a third of the geodesic way from it towards the middle of the body. Not a feature
  point: the paper's point of Fig. 5 shows that matching works "even for not specific points".
* :func:`four_points`: Fig. 1's two pairs of feature points, one pair alike at small energies
  (large scales) but not at large ones, one pair unlike already at small energies.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..core.descriptors import Descriptors
from ..core.distance import wks_distance
from ..core.geodesic import GeodesicSolver
from ..core.matching import farthest_point_features
from ..core.mesh import Mesh

__all__ = ["feature_points", "leg_point", "FourPoints", "four_points", "FEATURE_POINTS",
           "LEG_SHARE", "FOOT_BAND"]

#: Feature points sampled for Fig. 1 and for finding a foot.
FEATURE_POINTS = 40
#: How far up the leg: this share of the geodesic distance from the foot to the body's middle.
LEG_SHARE = 1 / 3
#: Feature points this share of the shape's height above the lowest one count as feet.
FOOT_BAND = 0.05


def feature_points(descriptors: Descriptors, mesh: Mesh, count: int = FEATURE_POINTS,
                   source: int = 0) -> np.ndarray:
    """Farthest-point samples on mesh ``source`` of ``descriptors``, in their own feature
    space, among the vertices on faces: (count,) int64 in the order chosen."""
    return farthest_point_features(descriptors.values[source], count, descriptors.metric,
                                   descriptors.delta, candidates=mesh.used_vertices)


def leg_point(mesh: Mesh, features: np.ndarray, facing: Optional[np.ndarray] = None,
              solver: Optional[GeodesicSolver] = None) -> int:
    """A vertex on the leg of the lowest feature point (a foot the shape stands on).

    Feet are the feature points within :data:`FOOT_BAND` of the mesh's height above the
    lowest one; with ``facing`` (a direction towards the viewer) the foot furthest that way is
    taken, so that the point is in sight. Its geodesic distance from the foot is
    :data:`LEG_SHARE` of the foot's distance to the vertex nearest the centroid of the surface;
    of the vertices at about that distance (a ring around the leg) the one nearest to it in
    distance is taken (ties: the lowest index).
    """
    solver = solver or GeodesicSolver(mesh, "heat")
    used = mesh.used_vertices
    heights = mesh.vertices[features, 1]
    span = float(np.ptp(mesh.vertices[used, 1]))
    feet = features[heights <= heights.min() + FOOT_BAND * span]
    if facing is not None and feet.size > 1:
        foot = int(feet[np.argmax(mesh.vertices[feet] @ np.asarray(facing, float))])
    else:
        foot = int(features[np.argmin(heights)])
    from_foot = solver.from_source(foot, keep=False)
    weights = mesh.mass * used
    centroid = (weights[:, None] * mesh.vertices).sum(axis=0) / weights.sum()
    gaps = np.where(used, np.linalg.norm(mesh.vertices - centroid, axis=1), np.inf)
    middle = int(np.argmin(gaps))
    target = LEG_SHARE * from_foot[middle]
    off = np.where(used & np.isfinite(from_foot), np.abs(from_foot - target), np.inf)
    return int(np.argmin(off))


@dataclass(frozen=True)
class FourPoints:
    """Fig. 1's points and what makes them a good example.

    Attributes
    ----------
    alike : (int, int)
        Two vertices whose WKS nearly agree at small energies and differ at large ones.
    unlike : (int, int)
        Two vertices whose WKS differ already at small energies.
    low_columns, high_columns : (int, int)
        The energy columns of the small and the large energies (the two halves of the grid).
    distances : dict[str, float]
        Eq. (11) over each half for each pair: ``alike low``, ``alike high``, ``unlike low``,
        ``unlike high``; and ``median low``, ``median high`` over all pairs of feature points.
    """

    alike: tuple
    unlike: tuple
    low_columns: tuple
    high_columns: tuple
    distances: dict


def four_points(descriptors: Descriptors, features: np.ndarray) -> FourPoints:
    """Choose Fig. 1's two pairs among the WKS ``features`` of mesh 0 of ``descriptors``.

    ``alike`` minimizes the distance over the small energies among the pairs whose distance
    over the large energies is at least the median of all pairs (so they do differ at small
    scales); ``unlike`` maximizes the distance over the small energies among the remaining
    points.
    """
    if descriptors.kind != "wks":
        raise ValueError("Fig. 1 shows the WKS")
    values = descriptors.values[0][features]
    m = values.shape[1]
    low, high = (0, m // 2), (m // 2, m)
    count = len(features)
    d_low = np.array([wks_distance(values[i], values, descriptors.delta, low)
                      for i in range(count)])
    d_high = np.array([wks_distance(values[i], values, descriptors.delta, high)
                       for i in range(count)])
    upper = np.triu(np.ones((count, count), bool), 1)
    median_high = float(np.median(d_high[upper]))
    score = np.where(upper & (d_high >= median_high), d_low, np.inf)
    i, j = np.unravel_index(int(np.argmin(score)), score.shape)
    rest = np.ones(count, bool)
    rest[[i, j]] = False
    spread = np.where(upper & rest[:, None] & rest[None, :], d_low, -np.inf)
    k, l = np.unravel_index(int(np.argmax(spread)), spread.shape)
    distances = {"alike low": float(d_low[i, j]), "alike high": float(d_high[i, j]),
                 "unlike low": float(d_low[k, l]), "unlike high": float(d_high[k, l]),
                 "median low": float(np.median(d_low[upper])), "median high": median_high}
    return FourPoints((int(features[i]), int(features[j])), (int(features[k]), int(features[l])),
                      low, high, distances)
