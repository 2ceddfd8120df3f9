"""The rank of the true correspondent among all vertices of B, for many reference points at once.

For each reference point a on A, sort all vertices of B by feature distance to a (ties broken by
index, as :func:`~wksviewer.core.distance.best_matches` does); the *rank* of the true
correspondent is its position in that list (0 = the best match). A reference point with several
counterparts (B finer than A) counts its best-ranked one.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from ..correspondence import Correspondence
from ..distance import band_slice
from ..progress import CancelFn, ProgressFn, check_cancel

__all__ = ["match_ranks"]


def match_ranks(values_a: np.ndarray, values_b: np.ndarray, references: np.ndarray,
                truth: Correspondence, metric: str = "wks", delta: float = 1.0, band=None,
                usable_b: Optional[np.ndarray] = None, progress: Optional[ProgressFn] = None,
                cancel: Optional[CancelFn] = None) -> tuple[np.ndarray, np.ndarray]:
    """Rank of the true correspondent, and the best match, for each reference point.

    Parameters
    ----------
    values_a, values_b : (n_a, M), (n_b, M) float
        Descriptors on one grid.
    references : (r,) int
        Vertices of A, each with at least one counterpart in ``truth``.
    truth : Correspondence
    metric, delta, band
        The descriptor's distance.
    usable_b : (n_b,) bool, optional
        Vertices of B that may be matched (those on a face); all by default.

    Returns
    -------
    ranks : (r,) int64
        0 when the true correspondent is the best match; the number of vertices of B ahead of
        it otherwise (ties ordered by index, as in
        :func:`~wksviewer.core.distance.best_matches`).
    best : (r,) int64
        The best match on B of each reference point.
    """
    if metric not in ("wks", "l2"):
        raise ValueError(f"unknown metric {metric!r}")
    references = np.asarray(references, np.int64).ravel()
    values_a = np.ascontiguousarray(values_a, np.float64)
    values_b = np.ascontiguousarray(values_b, np.float64)
    n_b = values_b.shape[0]
    usable = np.ones(n_b, bool) if usable_b is None else np.asarray(usable_b, bool)
    lists = [truth.targets(int(a)) for a in references]
    for a, found in zip(references, lists):
        if found.size == 0:
            raise ValueError(f"reference vertex {a} has no counterpart on B")
    ranks = np.empty(references.shape[0], np.int64)
    best = np.empty(references.shape[0], np.int64)
    start, stop = band_slice(values_b.shape[1], band)
    from ._rank_kernel import rank_kernel  # numba loads here, on the first evaluation

    # blocks keep progress and cancel responsive; each block runs in parallel
    block = 64
    for first in range(0, references.shape[0], block):
        check_cancel(cancel)
        if progress:
            progress(first / max(references.shape[0], 1), "matching reference points")
        chunk = slice(first, first + block)
        found = lists[chunk]
        target_start = np.concatenate([[0], np.cumsum([f.size for f in found])]).astype(np.int64)
        rank_kernel(values_a, values_b, references[chunk], target_start,
                    np.concatenate(found).astype(np.int64), usable, metric == "wks",
                    start, stop, float(delta), ranks[chunk], best[chunk])
    if progress:
        progress(1.0, "matching reference points")
    return ranks, best
