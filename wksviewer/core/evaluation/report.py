"""The evaluation of a pair as a result: :class:`Evaluation`, its summary table, its curves as
CSV, and the plot."""

from __future__ import annotations

import csv
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np

from ..files import atomic_write
from .metrics import (PRINCETON_THRESHOLD, PRINCETON_THRESHOLDS, DescriptorEvaluation,
                      PairedComparison, compare_paired, princeton_curve)

__all__ = ["Evaluation", "summary_table", "write_csv", "plot_evaluation", "plot_formats",
           "plot_path", "SUMMARY_PERCENTS"]

#: Hit rates the summary reports, in per cent of N_B.
SUMMARY_PERCENTS = (0.5, 1.0, 2.0)


@dataclass(frozen=True)
class Evaluation:
    """The evaluation of several descriptors on one pair (A → B)."""

    name_a: str
    name_b: str
    references: str
    geodesic: str
    results: tuple
    max_percent: float = 5.0

    def __getitem__(self, kind: str) -> DescriptorEvaluation:
        for result in self.results:
            if result.kind == kind:
                return result
        raise KeyError(kind)

    def comparisons(self, percent: float = 1.0) -> list["PairedComparison"]:
        """The first descriptor against each other one at ``percent``, on their shared
        reference points (empty when they were scored on different points)."""
        first = self.results[0] if self.results else None
        return [compare_paired(first, other, percent) for other in self.results[1:]
                if np.array_equal(first.references, other.references)]

    def summary(self) -> str:
        """The table printed by ``wksviewer eval`` (:func:`summary_table`)."""
        return summary_table(self)


def summary_table(evaluation: "Evaluation") -> str:
    """The table printed by ``wksviewer eval`` for an :class:`Evaluation`."""
    head = ["descriptor", "refs"] + [f"hit@{p:g}%" for p in SUMMARY_PERCENTS] + \
        ["±se@1%", f"geo≤{PRINCETON_THRESHOLD:g}"]
    rows = []
    marked = any(r.own is not None for r in evaluation.results)
    for result in evaluation.results:
        versions = [(result.on_own_feature_points(), "own "), (result, "all ")] if marked \
            else [(result, "")]
        for r, tag in versions:
            rows.append([r.name, f"{tag}{r.references.shape[0]}"] +
                        [f"{100 * r.hit_rate(p):.1f}%" for p in SUMMARY_PERCENTS] +
                        [f"{100 * r.standard_error(1.0):.1f}"] +
                        [f"{100 * r.princeton():.1f}%" if not np.isnan(r.princeton())
                         else "—"])
    widths = [max(len(h), *(len(row[i]) for row in rows)) for i, h in enumerate(head)]
    lines = [f"{evaluation.name_a} → {evaluation.name_b}: references {evaluation.references}; hit@p% = share "
             f"whose true match is among the best p% of B's vertices; geo≤{PRINCETON_THRESHOLD:g}"
             f" = share of best matches within {PRINCETON_THRESHOLD:g}·√area of the truth "
             f"(geodesics: {evaluation.geodesic})",
             "  ".join(h.ljust(w) if i == 0 else h.rjust(w) for i, (h, w) in
                       enumerate(zip(head, widths)))]
    for row in rows:
        lines.append("  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in
                               enumerate(zip(row, widths))))
    if marked:
        lines.append("own = the points the descriptor's own farthest-point sampling chose "
                     "(the paper's protocol); all = every descriptor's points (the union)")
    for c in evaluation.comparisons(1.0):
        lines.append(c.describe())
    return "\n".join(lines)


def write_csv(evaluation: Evaluation, path) -> None:
    """Both curves in long form: ``measure, descriptor, k, x, value``.

    ``measure`` is ``hit_rate`` (x = 100·k/N_B, value = share 0..1, over all reference
    points the descriptor was scored on), ``hit_rate_own`` (the same over the descriptor's own
    feature points, with ``fps_space="union"`` only) or ``princeton`` (x = error threshold at
    unit area, k empty, value = share 0..1).
    """
    with atomic_write(path, "w", newline="", encoding="utf-8") as out:
        writer = csv.writer(out)
        writer.writerow(["measure", "descriptor", "k", "x", "value"])
        for r in evaluation.results:
            k, percent, rates = r.hit_curve(evaluation.max_percent)
            for kk, x, v in zip(k, percent, rates):
                writer.writerow(["hit_rate", r.kind, int(kk), f"{x:.6g}", f"{v:.6g}"])
            if r.own is not None:
                k, percent, rates = r.on_own_feature_points().hit_curve(evaluation.max_percent)
                for kk, x, v in zip(k, percent, rates):
                    writer.writerow(["hit_rate_own", r.kind, int(kk), f"{x:.6g}", f"{v:.6g}"])
        for r in evaluation.results:
            if np.isnan(r.errors).all():
                continue
            for x, v in zip(PRINCETON_THRESHOLDS, princeton_curve(r.errors)):
                writer.writerow(["princeton", r.kind, "", f"{x:.6g}", f"{v:.6g}"])


_COLORS = {"wks": "#d62728", "hks": "#1f77b4", "shks": "#2ca02c"}


def plot_evaluation(evaluation: Evaluation, path, title: Optional[str] = None) -> Path:
    """Save the hit-rate curve (Fig. 8) and, when computed, the geodesic error curve; returns
    the path written (:func:`plot_path`: ``.png`` added to a name without an extension)."""
    has_errors = any(not np.isnan(r.errors).all() for r in evaluation.results)
    figure, left, right = curve_figure(has_errors)
    for result in evaluation.results:
        # the paper's protocol (own feature points) solid; the shared union, if any, dashed
        r = result.on_own_feature_points()
        _, percent, rates = r.hit_curve(evaluation.max_percent)
        own = " own points" if result.own is not None else ""
        left.plot(percent, 100 * rates, color=_COLORS.get(r.kind), lw=1.8,
                  label=f"{r.name}{own} ({100 * r.hit_rate(1.0):.0f}% at 1%)")
        if result.own is not None:
            _, percent, rates = result.hit_curve(evaluation.max_percent)
            left.plot(percent, 100 * rates, color=_COLORS.get(r.kind), lw=1.0, ls="--",
                      label=f"{r.name} all {result.references.shape[0]} "
                            f"({100 * result.hit_rate(1.0):.0f}%)")
    finish_hit_axes(left, evaluation.max_percent, "hit rate (% of reference points)")
    left.set_title(textwrap.fill(f"hit rate, references {evaluation.references}", 60),
                   fontsize=9)
    if has_errors:
        for r in evaluation.results:
            right.plot(PRINCETON_THRESHOLDS, 100 * princeton_curve(r.errors),
                       color=_COLORS.get(r.kind), lw=1.8,
                       label=f"{r.name} ({100 * r.princeton():.0f}% at {PRINCETON_THRESHOLD:g})")
        finish_princeton_axes(right, evaluation.geodesic, "best matches within the error (%)")
    return save_figure(figure, path, title or f"{evaluation.name_a} → {evaluation.name_b}")


def curve_figure(has_errors: bool):
    """A figure for the curves: (figure, hit-rate axes, Princeton axes or None)."""
    # a bare Figure renders with Agg and leaves pyplot's (the app's) backend alone
    from matplotlib.figure import Figure

    figure = Figure(figsize=(10.5 if has_errors else 6, 4.2), dpi=110)
    axes = figure.subplots(1, 2 if has_errors else 1, squeeze=False)[0]
    return figure, axes[0], axes[1] if has_errors else None


def finish_hit_axes(axes, max_percent: float, ylabel: str) -> None:
    """Limits, labels, grid and legend of a hit-rate plot (x = 100·k/N up to ``max_percent``)."""
    axes.axvline(1.0, color="0.6", lw=0.8, ls=":")
    axes.set_xlim(0, max_percent)
    axes.set_ylim(0, 100)
    axes.set_xlabel("100·k/N  (best k matches, % of the vertices of B)")
    axes.set_ylabel(ylabel)
    axes.grid(alpha=0.3)
    axes.legend(loc="lower right")


def finish_princeton_axes(axes, geodesic: str, ylabel: str) -> None:
    """Limits, labels, title, grid and legend of a Princeton (geodesic error) plot."""
    axes.set_xlim(0, PRINCETON_THRESHOLDS[-1])
    axes.set_ylim(0, 100)
    axes.set_xlabel("geodesic error / √area")
    axes.set_ylabel(ylabel)
    axes.set_title(f"Princeton protocol, geodesics: {geodesic}", fontsize=10)
    axes.grid(alpha=0.3)
    axes.legend(loc="lower right")


def save_figure(figure, path, title: str) -> Path:
    """Title, lay out and write ``figure`` atomically to :func:`plot_path` of ``path``."""
    figure.suptitle(title)
    figure.tight_layout()
    path = plot_path(path)
    with atomic_write(path, "wb") as out:
        figure.savefig(out, format=path.suffix[1:].lower())
    return path


def plot_formats() -> tuple[str, ...]:
    """File extensions :func:`plot_evaluation` can write (matplotlib's), without the dot."""
    from matplotlib.backend_bases import FigureCanvasBase

    return tuple(sorted(FigureCanvasBase.get_supported_filetypes()))


def plot_path(path) -> Path:
    """Where :func:`plot_evaluation` writes: ``path``, with ``.png`` added when it has no
    extension (as matplotlib does).

    Raises
    ------
    ValueError
        An extension matplotlib cannot write.
    """
    path = Path(path)
    if not path.suffix:
        return path.with_name(path.name + ".png")
    if path.suffix[1:].lower() not in plot_formats():
        raise ValueError(f"{path}: cannot write a {path.suffix} image; use one of "
                         f"{', '.join('.' + f for f in plot_formats())}")
    return path
