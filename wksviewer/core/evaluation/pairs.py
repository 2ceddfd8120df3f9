"""Many pairs evaluated at once (``wksviewer eval --pairs``): the pairs file, the job that
evaluates one pair (a Dask task; nothing here imports Dask), and the results over all pairs:
the summary table (mean ± standard error over pairs), the per-pair CSV, the mean curves.

A pairs file is CSV with the columns ``A, B`` and optionally a ground truth (``identity``,
the default when empty, or a correspondence file); a header row ``A,B[,gt]`` is optional,
blank lines and ``#`` comments are skipped, and relative paths are relative to the pairs
file's folder.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from ..correspondence import Correspondence
from ..descriptors import DESCRIPTOR_NAMES
from ..files import atomic_write
from ..meshio import load_mesh
from ..spectrum import compute_spectrum
from .metrics import PRINCETON_THRESHOLD, PRINCETON_THRESHOLDS, princeton_curve
from .pipeline import evaluate_pair
from .report import (_COLORS, SUMMARY_PERCENTS, Evaluation, curve_figure, finish_hit_axes,
                     finish_princeton_axes, save_figure)

__all__ = ["PairSpec", "PairResult", "PairsError", "read_pairs", "pair_job", "pairs_summary",
           "pairs_table", "write_pairs_csv", "plot_mean_curves", "SummaryRow"]


class PairsError(ValueError):
    """A pairs file that cannot be used; the message names the file and the line."""


@dataclass(frozen=True)
class PairSpec:
    """One line of a pairs file: meshes A and B (absolute paths), the ground truth
    (``"identity"`` or the absolute path of a correspondence file), and the line's text for A
    and B (how tables name the pair)."""

    a: Path
    b: Path
    truth: str
    label: str


def read_pairs(path) -> list[PairSpec]:
    """The pairs of a pairs file (see the module docstring).

    Raises
    ------
    PairsError
        Missing file, a line without two paths, no pairs at all.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise PairsError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    folder = path.absolute().parent
    pairs = []
    for number, row in enumerate(csv.reader(io.StringIO(text)), 1):
        cells = [c.strip() for c in row]
        if not any(cells) or cells[0].startswith("#"):
            continue
        if not pairs and [c.lower() for c in cells[:2]] == ["a", "b"]:
            continue  # the header
        if len(cells) < 2 or not cells[0] or not cells[1] or len(cells) > 3:
            raise PairsError(f"{path}: line {number}: expected A,B or A,B,ground-truth, "
                             f"got {','.join(row)!r}")
        truth = cells[2] if len(cells) == 3 and cells[2] else "identity"
        if truth != "identity":
            truth = str(folder / truth)
        pairs.append(PairSpec(folder / cells[0], folder / cells[1], truth,
                              f"{cells[0]} → {cells[1]}"))
    if not pairs:
        raise PairsError(f"{path}: no pairs (expected lines A,B[,ground-truth])")
    return pairs


@dataclass(frozen=True)
class PairResult:
    """A pair's evaluation, or the one-line reason it failed."""

    pair: PairSpec
    evaluation: Optional[Evaluation] = None
    error: str = ""


def pair_job(pair: PairSpec, k: int, laplacian: str, solver: str, cache, options: dict
             ) -> PairResult:
    """Evaluate one pair (:func:`~wksviewer.core.evaluation.evaluate_pair` with ``options``),
    spectra from ``cache``. Never raises for bad input: the result carries the error."""
    try:
        mesh_a, mesh_b = load_mesh(pair.a), load_mesh(pair.b)
        if pair.truth == "identity":
            truth = Correspondence.identity(mesh_a.n_vertices, mesh_b.n_vertices)
        else:
            truth = Correspondence.read(pair.truth, mesh_a.n_vertices, mesh_b.n_vertices)
        spectra = [compute_spectrum(m, k, laplacian=laplacian, solver=solver, cache=cache)
                   for m in (mesh_a, mesh_b)]
        evaluation = evaluate_pair(mesh_a, mesh_b, *spectra, truth, **options)
    except Exception as exc:  # noqa: BLE001 - a failed pair is a line, never a crash
        text = " ".join(str(exc).split())
        if not isinstance(exc, ValueError):
            text = f"{type(exc).__name__}: {text}"
        return PairResult(pair, error=f"{pair.label}: {text}")
    return PairResult(pair, evaluation)


@dataclass(frozen=True)
class SummaryRow:
    """One descriptor over all pairs, on one kind of reference points.

    Attributes
    ----------
    kind : str
    points : {"own", "all", ""}
        ``own``: each descriptor's own feature points (the paper's protocol); ``all``: the
        union of all descriptors' points; ``""``: references shared by all (random, all).
    hit_rates : (P, 3) float64
        Per pair, the hit rate (0..1) at :data:`SUMMARY_PERCENTS`.
    princeton : (P,) float64
        Per pair, the share of best matches within 0.05·√area (NaN without geodesics).
    references : (P,) int64
        Reference points per pair.
    """

    kind: str
    points: str
    hit_rates: np.ndarray
    princeton: np.ndarray
    references: np.ndarray

    @property
    def mean(self) -> np.ndarray:
        return self.hit_rates.mean(axis=0)

    @property
    def standard_error(self) -> np.ndarray:
        """Standard error of the mean over pairs (0 for a single pair)."""
        n = self.hit_rates.shape[0]
        return self.hit_rates.std(axis=0, ddof=1) / np.sqrt(n) if n > 1 else \
            np.zeros(self.hit_rates.shape[1])


def _versions(result):
    if result.own is None:
        return [("", result)]
    return [("own", result.on_own_feature_points()), ("all", result)]


def pairs_summary(evaluations: Sequence[Evaluation]) -> list[SummaryRow]:
    """Per descriptor (and kind of reference points), the scores of every pair."""
    rows: dict[tuple[str, str], list] = {}
    for evaluation in evaluations:
        for result in evaluation.results:
            for points, r in _versions(result):
                rows.setdefault((result.kind, points), []).append(
                    ([r.hit_rate(p) for p in SUMMARY_PERCENTS], r.princeton(),
                     r.references.shape[0]))
    return [SummaryRow(kind, points, np.array([v[0] for v in values]),
                       np.array([v[1] for v in values]), np.array([v[2] for v in values]))
            for (kind, points), values in rows.items()]


def pairs_table(evaluations: Sequence[Evaluation], references: str = "") -> str:
    """The summary printed by ``eval --pairs``: mean ± standard error over pairs, per cent."""
    summary = pairs_summary(evaluations)
    head = ["descriptor", "refs", "pairs", "points"] + \
        [f"hit@{p:g}%" for p in SUMMARY_PERCENTS] + [f"geo≤{PRINCETON_THRESHOLD:g}"]
    lines = []
    for row in summary:
        cells = [DESCRIPTOR_NAMES.get(row.kind, row.kind), row.points or "—",
                 str(row.hit_rates.shape[0]), f"{row.references.mean():.0f}"]
        cells += [f"{100 * m:.1f} ± {100 * s:.1f}" for m, s in zip(row.mean, row.standard_error)]
        if np.isnan(row.princeton).any():
            cells.append("—")
        else:
            se = row.princeton.std(ddof=1) / np.sqrt(row.princeton.size) \
                if row.princeton.size > 1 else 0.0
            cells.append(f"{100 * row.princeton.mean():.1f} ± {100 * se:.1f}")
        lines.append(cells)
    widths = [max(len(h), *(len(r[i]) for r in lines)) for i, h in enumerate(head)]

    def line(cells):
        return "  ".join(c.ljust(w) if i < 2 else c.rjust(w)
                         for i, (c, w) in enumerate(zip(cells, widths)))

    title = (f"{len(evaluations)} pairs{', references ' + references if references else ''}: "
             "mean over pairs ± its standard error, per cent; points = reference points per "
             "pair (mean)")
    out = [title, line(head)] + [line(c) for c in lines]
    if any(row.points for row in summary):
        out.append("own = each descriptor's own farthest-point samples (the paper's protocol); "
                   "all = every descriptor's samples (their union)")
    return "\n".join(out)


def write_pairs_csv(results: Sequence[PairResult], path) -> None:
    """One row per pair, descriptor and kind of reference points:
    ``A, B, descriptor, refs, points, hit@0.5, hit@1, hit@2, se@1, princeton, error``
    (rates 0..1; a failed pair is one row with its error)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(["A", "B", "descriptor", "refs", "points"] +
                    [f"hit@{p:g}" for p in SUMMARY_PERCENTS] + ["se@1", "princeton", "error"])
    for result in results:
        a, b = result.pair.label.split(" → ", 1)
        if result.evaluation is None:
            writer.writerow([a, b, "", "", "", "", "", "", "", "", result.error])
            continue
        for descriptor in result.evaluation.results:
            for points, r in _versions(descriptor):
                writer.writerow([a, b, r.kind, points, r.references.shape[0]] +
                                [f"{r.hit_rate(p):.6g}" for p in SUMMARY_PERCENTS] +
                                [f"{r.standard_error(1.0):.6g}", f"{r.princeton():.6g}", ""])
    with atomic_write(path, "w", newline="", encoding="utf-8") as out:
        out.write(buffer.getvalue())


def mean_hit_curve(results: Sequence, percents: np.ndarray) -> np.ndarray:
    """The mean over pairs of the hit rate (0..1) at each of ``percents`` (each pair's rate
    at its own k = max(1, round(p·N_B/100)))."""
    return np.mean([[r.hit_rate(p) for p in percents] for r in results], axis=0)


def plot_mean_curves(evaluations: Sequence[Evaluation], path, title: str = "") -> Path:
    """The mean hit-rate curve over pairs (and the mean Princeton curve when geodesics were
    computed), one line per descriptor (dashed: on the union of feature points); returns the
    path written (:func:`~wksviewer.core.evaluation.report.plot_path`)."""
    max_percent = evaluations[0].max_percent
    percents = np.linspace(0.0, max_percent, 101)[1:]
    kinds = [r.kind for r in evaluations[0].results]
    has_errors = all(not np.isnan(r.errors).any() for e in evaluations for r in e.results)
    figure, left, right = curve_figure(has_errors)
    for kind in kinds:
        per_pair = [e[kind] for e in evaluations]
        marked = per_pair[0].own is not None
        for points, style in (("own", "-"), ("all", "--")) if marked else (("", "-"),):
            chosen = [dict(_versions(r))[points] for r in per_pair]
            at_1 = 100 * np.mean([r.hit_rate(1.0) for r in chosen])
            label = f"{DESCRIPTOR_NAMES[kind]}{' ' + points if points else ''} ({at_1:.1f}% at 1%)"
            left.plot(percents, 100 * mean_hit_curve(chosen, percents), style,
                      color=_COLORS.get(kind), lw=1.8 if style == "-" else 1.0, label=label)
    finish_hit_axes(left, max_percent, f"hit rate, mean over {len(evaluations)} pairs (%)")
    if has_errors:
        for kind in kinds:
            curves = [princeton_curve(e[kind].errors) for e in evaluations]
            right.plot(PRINCETON_THRESHOLDS, 100 * np.mean(curves, axis=0),
                       color=_COLORS.get(kind), lw=1.8, label=DESCRIPTOR_NAMES[kind])
        finish_princeton_axes(right, evaluations[0].geodesic,
                              "best matches within the error, mean (%)")
    return save_figure(figure, path, title or f"mean over {len(evaluations)} pairs")
