"""Scores from ranks and errors: hit rates (paper Fig. 8), the Princeton curve, their noise.

Hit rate (paper Sec. 3.3): the share of reference points whose rank is below k, plotted against
100·k/N_B; at a percentage p, k = max(1, round(p·N_B/100)).

Princeton protocol (Kim, Lipman, Funkhouser 2011): for each reference point, the geodesic
distance on B between its best match and its true correspondent, divided by √(area of B); the
curve is the share of reference points whose error is at most a threshold, for thresholds in
[0, 0.25]. Geodesics: :mod:`wksviewer.core.geodesic`.

Noise: a hit rate over r points has the binomial standard error √(h(1 − h)/r)
(:func:`standard_error`), about 4 points at 80 % over 100 points; :func:`compare_paired` tests
two descriptors' difference at one k with McNemar's exact test on the reference points one hits
and the other misses.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from ..correspondence import Correspondence
from ..descriptors import DESCRIPTOR_NAMES
from ..geodesic import GeodesicSolver
from ..progress import CancelFn, ProgressFn, check_cancel

__all__ = ["hit_rate_at", "hit_rate_curve", "princeton_curve", "geodesic_errors",
           "standard_error", "DescriptorEvaluation", "PairedComparison", "compare_paired",
           "PRINCETON_THRESHOLD", "PRINCETON_THRESHOLDS", "NOISE_LEVEL"]

#: The Princeton value the summary reports.
PRINCETON_THRESHOLD = 0.05
#: Thresholds of the Princeton curve (errors at unit area).
PRINCETON_THRESHOLDS = np.linspace(0.0, 0.25, 51)
#: A paired difference with a larger two-sided p-value is reported as within noise.
NOISE_LEVEL = 0.05


def hit_rate_at(ranks: np.ndarray, n_target: int, percent: float) -> float:
    """Share of reference points (0..1) whose correspondent is among the best
    k = max(1, round(percent·n_target/100)) matches."""
    k = max(1, int(round(percent * n_target / 100.0)))
    ranks = np.asarray(ranks)
    return float(np.count_nonzero(ranks < k) / ranks.size) if ranks.size else float("nan")


def hit_rate_curve(ranks: np.ndarray, n_target: int,
                   max_percent: float = 5.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The hit-rate curve of Fig. 8.

    Returns
    -------
    k : (K,) int64
        1..K with K = max(1, round(max_percent·n_target/100)).
    percent : (K,) float64
        100·k/n_target.
    hit_rate : (K,) float64
        Share (0..1) of reference points whose rank is below k.
    """
    ranks = np.asarray(ranks, np.int64)
    top = max(1, int(round(max_percent * n_target / 100.0)))
    k = np.arange(1, top + 1)
    counts = np.bincount(np.minimum(ranks, top), minlength=top + 1)[:top]
    rates = np.cumsum(counts) / max(ranks.size, 1)
    return k, 100.0 * k / n_target, rates.astype(np.float64)


def princeton_curve(errors: np.ndarray,
                    thresholds: np.ndarray = PRINCETON_THRESHOLDS) -> np.ndarray:
    """Share (0..1) of errors at or below each threshold; (T,) float64 (NaN when any error
    is NaN: not measured)."""
    errors = np.sort(np.asarray(errors, np.float64))
    thresholds = np.asarray(thresholds, np.float64)
    if errors.size == 0 or np.isnan(errors).any():  # not measured
        return np.full(thresholds.shape, np.nan)
    return np.searchsorted(errors, thresholds, side="right") / errors.size


def geodesic_errors(solver: GeodesicSolver, best: Sequence[np.ndarray], references: Sequence[np.ndarray],
                    truth: Correspondence, progress: Optional[ProgressFn] = None,
                    cancel: Optional[CancelFn] = None) -> list[np.ndarray]:
    """Geodesic error of best matches, divided by √(area of B), for several descriptors at once.

    Parameters
    ----------
    solver : GeodesicSolver
        On mesh B.
    best, references : sequences of (r_i,) int
        Per descriptor: the best match on B of each reference point, and the reference points.

    Returns
    -------
    list of (r_i,) float64
        The smallest geodesic distance from the best match to a true counterpart. Each
        distance field is computed once and shared by every descriptor that needs it.
    """
    scale = 1.0 / np.sqrt(solver.mesh.area())
    needed: dict[int, list[tuple[int, int]]] = {}
    for which, refs in enumerate(references):
        for row, a in enumerate(np.asarray(refs)):
            for t in truth.targets(int(a)):
                needed.setdefault(int(t), []).append((which, row))
    errors = [np.full(np.asarray(r).shape[0], np.inf) for r in references]
    for step, (t, users) in enumerate(needed.items()):
        if step % 16 == 0:
            check_cancel(cancel)
            if progress:
                progress(step / len(needed), "geodesic errors")
        d = solver.from_source(t, keep=False)
        for which, row in users:
            errors[which][row] = min(errors[which][row], d[best[which][row]] * scale)
    if progress:
        progress(1.0, "geodesic errors")
    return errors


@dataclass(frozen=True)
class DescriptorEvaluation:
    """The evaluation of one descriptor kind on one pair.

    Attributes
    ----------
    kind : {"wks", "hks", "shks"}
    references : (r,) int64
        Reference points on A.
    ranks : (r,) int64
        Rank of the true correspondent among the matches on B (0 = best).
    best : (r,) int64
        Best match on B.
    errors : (r,) float64
        Geodesic error of the best match divided by √(area of B).
    n_target : int
        N_B.
    own : (r,) bool or None
        With ``fps_space="union"``: which reference points this descriptor's own farthest-point
        sampling chose (the paper's protocol scores it on those only); None otherwise.
    """

    kind: str
    references: np.ndarray
    ranks: np.ndarray
    best: np.ndarray
    errors: np.ndarray
    n_target: int
    own: Optional[np.ndarray] = None

    @property
    def name(self) -> str:
        return DESCRIPTOR_NAMES.get(self.kind, self.kind)

    def hit_rate(self, percent: float) -> float:
        return hit_rate_at(self.ranks, self.n_target, percent)

    def standard_error(self, percent: float) -> float:
        """Binomial standard error (0..1) of :meth:`hit_rate` over these reference points."""
        return standard_error(self.hit_rate(percent), self.references.shape[0])

    def subset(self, mask: np.ndarray) -> "DescriptorEvaluation":
        """The evaluation restricted to the reference points where ``mask`` (r,) is True."""
        mask = np.asarray(mask, bool)
        return DescriptorEvaluation(self.kind, self.references[mask], self.ranks[mask],
                                    self.best[mask], self.errors[mask], self.n_target,
                                    None if self.own is None else self.own[mask])

    def on_own_feature_points(self) -> "DescriptorEvaluation":
        """The paper's protocol: only the points this descriptor's own sampling chose (itself
        when there is no such mark)."""
        return self if self.own is None else self.subset(self.own)

    def hit_curve(self, max_percent: float = 5.0):
        return hit_rate_curve(self.ranks, self.n_target, max_percent)

    def princeton(self, threshold: float = PRINCETON_THRESHOLD) -> float:
        return float(princeton_curve(self.errors, np.array([threshold]))[0])


def standard_error(rate: float, count: int) -> float:
    """Binomial standard error √(h(1 − h)/r) of a hit rate h (0..1) over r reference points."""
    return float(np.sqrt(rate * (1.0 - rate) / count)) if count else float("nan")


@dataclass(frozen=True)
class PairedComparison:
    """Two descriptors' hits at one k on the same reference points.

    Attributes
    ----------
    first, second : str
        Descriptor kinds.
    percent : float
        100·k/N_B.
    references : int
        r, the shared reference points.
    hits_first, hits_second : int
        Reference points each one hits.
    only_first, only_second : int
        Hit by one and missed by the other (the discordant pairs).
    p_value : float
        Two-sided exact McNemar test: the binomial probability, under "either descriptor is as
        likely to be the one that hits", of a split of the discordant pairs at least this
        uneven. 1 when there are none.
    """

    first: str
    second: str
    percent: float
    references: int
    hits_first: int
    hits_second: int
    only_first: int
    only_second: int
    p_value: float

    @property
    def difference(self) -> float:
        """Hit rate of the first minus the second (0..1)."""
        return (self.hits_first - self.hits_second) / self.references

    @property
    def standard_error(self) -> float:
        """Standard error of :attr:`difference` for paired binary outcomes,
        √(b + c − (b − c)²/r) / r."""
        b, c, r = self.only_first, self.only_second, self.references
        return float(np.sqrt(max(b + c - (b - c) ** 2 / r, 0.0)) / r)

    @property
    def within_noise(self) -> bool:
        return self.p_value > NOISE_LEVEL

    def verdict(self) -> str:
        """``above``, ``below`` or ``tied``, with ``(within noise)`` when p > NOISE_LEVEL."""
        word = "above" if self.hits_first > self.hits_second else \
            "below" if self.hits_first < self.hits_second else "tied"
        return word if word == "tied" or not self.within_noise else f"{word} (within noise)"

    def describe(self) -> str:
        a, b = DESCRIPTOR_NAMES.get(self.first, self.first), DESCRIPTOR_NAMES.get(self.second, self.second)
        return (f"{a} vs {b} at {self.percent:g} % on the same {self.references} points: "
                f"{100 * self.hits_first / self.references:.1f} % vs "
                f"{100 * self.hits_second / self.references:.1f} % (difference "
                f"{100 * self.difference:+.1f} ± {100 * self.standard_error:.1f}; only {a} hits "
                f"{self.only_first}, only {b} {self.only_second}; McNemar p = "
                f"{self.p_value:.2g}): {a} {self.verdict()}")


def compare_paired(first: DescriptorEvaluation, second: DescriptorEvaluation,
                   percent: float = 1.0) -> PairedComparison:
    """McNemar's exact test of two descriptors' hits at ``percent`` on the same references.

    Raises ValueError when they were scored on different reference points (a paired test
    needs the same ones: use ``fps_space="union"`` or shared random references).
    """
    if not np.array_equal(first.references, second.references) or \
            first.n_target != second.n_target:
        raise ValueError(f"{first.name} and {second.name} were scored on different reference "
                         f"points; a paired comparison needs the same ones")
    k = max(1, int(round(percent * first.n_target / 100.0)))
    hit_a, hit_b = first.ranks < k, second.ranks < k
    only_a, only_b = int(np.count_nonzero(hit_a & ~hit_b)), int(np.count_nonzero(hit_b & ~hit_a))
    discordant = only_a + only_b
    if discordant:
        from scipy.stats import binomtest

        p = float(binomtest(min(only_a, only_b), discordant, 0.5).pvalue)
    else:
        p = 1.0
    return PairedComparison(first.kind, second.kind, float(percent), int(hit_a.size),
                            int(hit_a.sum()), int(hit_b.sum()), only_a, only_b, min(p, 1.0))
