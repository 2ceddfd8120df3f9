"""Reference points on A: farthest-point samples in a feature space, random vertices, or all.

The paper samples feature points by FPS "both for HKS and WKS", each in its own feature space,
so each descriptor is scored on different points; :data:`FPS_SPACES` names the choices of
:func:`~.pipeline.evaluate_pair` (own, the union of all descriptors' points, or one space).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..descriptors import DESCRIPTOR_KINDS
from ..matching import farthest_point_features
from ..progress import CancelFn

__all__ = ["ReferenceSpec", "parse_references", "choose_references", "FPS_SPACES"]

#: Where ``fps`` reference points are sampled: each descriptor in its own feature space
#: ("own", the paper's protocol), every descriptor scored on the union of those ("union"), or
#: one descriptor's space for all.
FPS_SPACES = ("own", "union") + DESCRIPTOR_KINDS


@dataclass(frozen=True)
class ReferenceSpec:
    """How reference points are chosen: ``fps:COUNT``, ``random:COUNT`` or ``all``."""

    mode: str
    count: int = 0

    def __str__(self) -> str:
        return self.mode if self.mode == "all" else f"{self.mode}:{self.count}"


def parse_references(text: str) -> ReferenceSpec:
    """Parse ``fps:100``, ``random:1000`` or ``all``; ValueError with the accepted forms."""
    text = text.strip().lower()
    if text == "all":
        return ReferenceSpec("all")
    match = re.fullmatch(r"(fps|random):(\d+)", text)
    if not match or int(match.group(2)) < 1:
        raise ValueError(f"reference points {text!r}: expected fps:COUNT, random:COUNT or all "
                         f"(COUNT ≥ 1)")
    return ReferenceSpec(match.group(1), int(match.group(2)))


def choose_references(spec: ReferenceSpec, values_a: Optional[np.ndarray], candidates: np.ndarray,
                      metric: str = "wks", delta: float = 1.0, seed: int = 0,
                      cancel: Optional[CancelFn] = None) -> np.ndarray:
    """Reference points on A.

    Parameters
    ----------
    spec : ReferenceSpec
    values_a : (n_a, M) float or None
        Descriptors of A (needed for ``fps`` only: the sampling runs in their feature space).
    candidates : (n_a, ) bool
        Vertices that may be chosen: those with a counterpart on B, on a face.
    seed : int
        Seed of ``random``.

    Returns
    -------
    (r,) int64, vertices of A (sorted for ``random`` and ``all``, in order of choice for ``fps``).
    """
    candidates = np.asarray(candidates, bool)
    pool = np.flatnonzero(candidates)
    if pool.size == 0:
        raise ValueError("no vertex of A has a counterpart on B")
    if spec.mode == "all":
        return pool.astype(np.int64)
    if spec.mode == "random":
        rng = np.random.default_rng(seed)
        count = min(spec.count, pool.size)
        return np.sort(rng.choice(pool, size=count, replace=False)).astype(np.int64)
    if spec.mode == "fps":
        if values_a is None:
            raise ValueError("farthest-point references need the descriptors of A")
        return farthest_point_features(values_a, spec.count, metric, delta,
                                       candidates=candidates, cancel=cancel)
    raise ValueError(f"unknown reference mode {spec.mode!r}")
