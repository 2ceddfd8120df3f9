"""The paper's eight figures, one function each, from our data.

``figure_N(bench, dataset, out)`` computes what the figure shows on ``dataset`` (a
:class:`~.data.DataSet`) with the run's :class:`~.workbench.Workbench`, draws it with the app's
plot functions (:mod:`wksviewer.app.plots`) and scene (:mod:`.render`), writes one PNG into
``out`` and returns a :class:`FigureResult`: the image, the paper's caption, the data and
parameters used, our numbers, the paper's number where it gives one, a sentence on whether the
picture shows what the caption claims, and how to open the same view in the app
(:class:`LiveView`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from ..core.correspondence import Correspondence
from ..core.descriptors import DESCRIPTOR_KINDS, DESCRIPTOR_NAMES
from ..core.distance import best_matches, rank_of
from ..core.files import atomic_write
from ..core.geodesic import GeodesicSolver
from ..core.perturb import PERTURBATIONS, PerturbError
from ..core.signatures import energy_grid
from .data import DataSet, Pose
from .points import feature_points, four_points, leg_point
from .workbench import Workbench, pose_difference

__all__ = ["FigureResult", "LiveSlot", "LiveView", "FIGURES", "CAPTIONS", "TITLES",
           "figure_1", "figure_2", "figure_3", "figure_4", "figure_5", "figure_6", "figure_7",
           "figure_8", "FIG6_KINDS", "STRONGEST", "PAPER_HIT_RATES"]

#: The paper's captions (and, for Figs. 4 and 5, the text that explains them), verbatim.
CAPTIONS = {
    1: "Schrödinger's cat and its Wave Kernel Signatures. Based on the Schrödinger equation each "
       "point on an object's surface is associated with a Wave Kernel Signature. Note that the "
       "signature captures shape variations in the environment of the considered point at "
       "various spatial scales: While the two points of the bottom are quite similar for large "
       "scales (small values of the energy), the two others are quite different.",
    2: "The key idea is to compute the average probability (over time) to measure a particle "
       "with an energy distribution f_E at the location x. The two figures above show the "
       "result for two different values of E. Red correspond to high probabilities.",
    3: "Variation of eigenvalues of the Laplace–Beltrami operator for four articulated shapes "
       "(blue circles) in log scale.",
    4: "(Sec. 3.1) Figure 4 shows respective signatures of a specific point on the shape before "
       "(blue) and after (red) deformation of the shape. In contrast to the HKS and the scaled "
       "HKS, the WKS maintains information on several spatial scales indicating on which scales "
       "shape changes have occurred.",
    5: "The figures show the logarithmic distance between the descriptor of a point in the "
       "reference frame (on the leg) and the descriptor of other points in the same frame "
       "(first column) and in another (second and third column). Since it does not overweight "
       "the small eigenvalues the Wave Kernel Signature provides not only a unique "
       "correspondence (no false matches at the shoulders obtained with the HKS), but it also "
       "provides a more accurate correspondence highly localized around the correct "
       "correspondent (shown in the closeup on the right).",
    6: "Robustness of the WKS: The red lines connect a reference point on the shape in the "
       "background (standing David) with its 50 best matches on the perturbed shape in the "
       "foreground (sitting David). The color encodes the feature distance to the reference "
       "point, blue indicating proximity and red large distance in the feature space. The "
       "experiments visualized here are done with shapes in the strongest perturbation category "
       "of the SHREC 2010 feature descriptor dataset. Left: noise. Middle: sampling. Right: "
       "holes.",
    7: "Matching result using the Wave Kernel Signature with the algorithm outlined in 3.4 with "
       "40 feature points selected on the left shape.",
    8: "Quantitative comparison of the matching performance of HKS and WKS. Left graph: two very "
       "different shapes, feature points chosen on one of them; for various values of "
       "100·k/N the hit rate for finding the true correspondent among the first k matches. "
       "Right graph: hit rate on the 2010 SHREC benchmark with shapes perturbed by 9 "
       "challenging transformations. For 63 % of the reference points, WKS is able to detect "
       "the correct corresponding points among the first 1 % of the best matches.",
}
TITLES = {1: "WKS of four points of one shape", 2: "The energy field for two energies",
          3: "Eigenvalues across the poses of articulated shapes",
          4: "HKS, scaled HKS and WKS of two points before and after a deformation",
          5: "Log distance from a point on the leg, in its frame and two others",
          6: "The 50 best matches on strongly perturbed copies",
          7: "Greedy matching with 40 feature points",
          8: "Hit rates: an articulated pair, and the average over perturbations"}
#: Fig. 6's transformations, at the strongest level.
FIG6_KINDS = ("noise", "sampling", "holes")
STRONGEST = 5
#: The hit rates at 100·k/N = 1 % the paper reports for the WKS (Sec. 3.3).
PAPER_HIT_RATES = {"left": 0.87, "right": 0.63}
#: Fig. 8: eval's defaults (``wksviewer eval``): its reference points and curve length.
EVAL_REFERENCES = "fps:100"
EVAL_FPS_SPACE = "union"
EVAL_MAX_PERCENT = 5.0
#: Fig. 7: feature points on each shape and candidates per point (the Match dock's).
MATCH_POINTS = 40
MATCH_CANDIDATES = 5
#: Fig. 5: the close-up shows this many √area across; the best 1 % of vertices are judged.
CLOSEUP_WIDTH = 0.3
BEST_SHARE = 0.01
#: A best match this far (÷ √area) or farther from the true correspondent is a false match.
FALSE_MATCH = 0.1
DPI = 110
_COLORS = {"wks": "#d62728", "hks": "#1f77b4", "shks": "#2ca02c"}
#: Fig. 4: a point before the deformation in blue, after it in red (the paper's colors; after
#: dashed, so that both show where they agree).
BEFORE_COLOR, AFTER_COLOR = "#1f5fbf", "#d0402b"


@dataclass(frozen=True)
class LiveSlot:
    """What a slot of the app holds for a live view: a pose, or a perturbed copy of it."""

    pose: Pose
    perturbation: Optional[tuple] = None  # (kind, strength)


@dataclass(frozen=True)
class LiveView:
    """How to open a figure's view in the app (Help → Reproduce the paper's figures…).

    Attributes
    ----------
    slots : (LiveSlot, LiveSlot)
        What A and B hold.
    parameters : dict
        Session parameters (``kind``, ``n_matches``, ``log_scale``) besides the run's N, M, σ.
    pick : (slot, vertex) or None
    docks : tuple of str
        The object names of the app's docks to bring to the front.
    truth_from_perturbation : bool
        B is a perturbed copy: its ground truth is the session's correspondence.
    note : str
        What to look at, or do, in the app.
    """

    slots: tuple
    parameters: dict = field(default_factory=dict)
    pick: Optional[tuple] = None
    docks: tuple = ()
    truth_from_perturbation: bool = False
    note: str = ""


@dataclass
class FigureResult:
    """One figure reproduced on one data set."""

    number: int
    dataset: str
    image: str
    data: list
    parameters: dict
    numbers: dict
    verdict: str
    paper: dict = field(default_factory=dict)
    live: Optional[LiveView] = None
    #: The matplotlib Figure that was saved (what tests read the curves from); not reported.
    figure: object = field(default=None, repr=False)

    @property
    def title(self) -> str:
        return TITLES[self.number]

    @property
    def caption(self) -> str:
        return CAPTIONS[self.number]


# ---------------------------------------------------------------------------- helpers

def _figure(width: float, height: float):
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), dpi=DPI)


def _save(figure, out: Path, name: str) -> str:
    path = Path(out) / name
    with atomic_write(path, "wb") as handle:
        figure.savefig(handle, format="png", dpi=DPI, metadata={"Software": None},
                       bbox_inches="tight", pad_inches=0.08)
    return name


def _picture(ax, image, title: str = "") -> None:
    ax.imshow(image, interpolation="antialiased")
    ax.set_axis_off()
    if title:
        ax.set_title(title, fontsize=9)


def _grid_text(descriptors) -> str:
    grid = descriptors.grid
    if descriptors.kind == "wks":
        return (f"WKS energies e = {grid.energies[0]:.3f} … {grid.energies[-1]:.3f} "
                f"(M = {len(grid)}, δ = {grid.delta:.4f}, σ = {grid.sigma:.4f})")
    return f"HKS times t = {grid.times[0]:.3g} … {grid.times[-1]:.3g} (T = {len(grid)})"


def _scale(mesh) -> float:
    return float(np.sqrt(mesh.area()))


def _pct(value: float) -> str:
    return f"{100 * value:.1f} %"


# ---------------------------------------------------------------------------- Fig. 1

def figure_1(bench: Workbench, dataset: DataSet, out: Path) -> FigureResult:
    """Four points of one shape and their WKS: two alike at small energies, two unlike."""
    from ..app.plots.signature import draw_signatures
    from . import render

    pose = dataset.single.poses[0]
    mesh = bench.mesh(pose)
    bench.status(0.1, "Fig. 1: descriptors")
    wks = bench.descriptors([mesh], "wks")
    features = feature_points(wks, mesh)
    chosen = four_points(wks, features)
    (a1, a2), (u1, u2) = chosen.alike, chosen.unlike
    colors = {a1: "#1f5fbf", a2: "#6aaed6", u1: "#d0402b", u2: "#f28e2b"}
    bench.status(0.5, "Fig. 1: pictures")
    direction, up = render.side_direction([mesh])
    markers = [(slot, mesh.vertices[v], c) for v, c in colors.items() for slot in (0, 1)]
    image = render.points_view([mesh, mesh], markers,
                               directions=[(direction, up), (-direction, up)])
    figure = _figure(13, 4.6)
    grid = figure.add_gridspec(1, 2, width_ratios=[1.25, 1])
    _picture(figure.add_subplot(grid[0]), image, f"{mesh.name}: the four points, seen from both "
             "sides")
    ax = figure.add_subplot(grid[1])
    split = float(0.5 * (wks.axis[chosen.low_columns[1] - 1] + wks.axis[chosen.high_columns[0]]))
    curves = [(f"vertex {a1} (alike pair)", wks.values[0][a1], colors[a1], "-"),
              (f"vertex {a2} (alike pair)", wks.values[0][a2], colors[a2], "--"),
              (f"vertex {u1} (unlike pair)", wks.values[0][u1], colors[u1], "-"),
              (f"vertex {u2} (unlike pair)", wks.values[0][u2], colors[u2], "--")]
    draw_signatures(ax, wks.axis, "wks", curves, divider=split,
                    title="WKS of the four points (small energies = large scales, left of "
                          "the dotted line)")
    figure.tight_layout()
    name = _save(figure, out, f"fig1-{dataset.key}.png")
    d = chosen.distances
    numbers = {"alike": [a1, a2], "unlike": [u1, u2], **{f"distance {k}": v
                                                        for k, v in d.items()}}
    holds = d["alike low"] < d["median low"] < d["unlike low"] and d["alike high"] > d["alike low"]
    verdict = (f"{'Yes' if holds else 'No'}: the alike pair's WKS differ by {d['alike low']:.3g} "
               "(eq. 11) over the small "
               f"energies, {d['alike low'] / d['median low']:.0%} of a typical pair of feature "
               f"points, and by {d['alike high']:.3g} over the large ones; the unlike pair "
               f"already by {d['unlike low']:.3g} over the small energies "
               f"({d['unlike low'] / d['median low']:.1f}× the typical pair). The points were "
               "chosen by that rule among 40 feature points (the paper chose by hand).")
    live = LiveView((LiveSlot(pose), LiveSlot(pose)), {"kind": "wks"}, (0, a1), ("teaching-signature",),
                    note="the Signature dock shows the picked point's WKS; pick the other three "
                         f"points ({a2}, {u1}, {u2}) to compare")
    return FigureResult(1, dataset.key, name, [pose.label],
                        {"grid": _grid_text(wks), "feature points": len(features),
                         "bands": "small energies: the lower half of the grid; large: the upper"},
                        numbers, verdict, live=live, figure=figure)


# ---------------------------------------------------------------------------- Fig. 2

def _local_maxima(mesh, values: np.ndarray) -> int:
    """Vertices whose value exceeds every neighbour's (on the edge graph)."""
    edges = mesh.edges
    higher = np.ones(mesh.n_vertices, bool)
    a, b = edges[:, 0], edges[:, 1]
    np.logical_and.at(higher, a, values[a] > values[b])
    np.logical_and.at(higher, b, values[b] > values[a])
    return int(np.count_nonzero(higher & mesh.used_vertices))


def figure_2(bench: Workbench, dataset: DataSet, out: Path) -> FigureResult:
    """WKS(·, e) on one shape for a small and a large energy."""
    from . import render

    pose = dataset.single.poses[0]
    mesh = bench.mesh(pose)
    bench.status(0.1, "Fig. 2: descriptors")
    wks = bench.descriptors([mesh], "wks")
    m = len(wks.axis)
    columns = (m // 5, (4 * m) // 5)
    fields = [np.asarray(wks.values[0][:, c], np.float64) for c in columns]
    bench.status(0.5, "Fig. 2: pictures")
    images = [render.halves(render.field_view([mesh, None], [f, None], colormap="jet"))[0]
              for f in fields]
    figure = _figure(11, 5.2)
    axes = figure.subplots(1, 2)
    maxima = []
    for ax, image, column, f in zip(axes, images, columns, fields):
        maxima.append(_local_maxima(mesh, f))
        _picture(ax, image, f"WKS(x, e) at e = log E = {wks.axis[column]:.2f} (column "
                 f"{column + 1} of {m}); {maxima[-1]} local maxima")
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    bar = figure.colorbar(ScalarMappable(Normalize(0, 1), "jet"), ax=list(axes),
                          orientation="horizontal", fraction=0.05, pad=0.02)
    bar.set_ticks([0, 1], labels=["low probability (each panel's minimum)",
                                  "high (its maximum)"])
    name = _save(figure, out, f"fig2-{dataset.key}.png")
    mass = bench.spectrum(mesh).mass
    sums = [float(mass @ f) for f in fields]
    holds = all(abs(total - 1.0) < 1e-6 for total in sums) and maxima[1] > maxima[0]
    verdict = (f"{'Yes' if holds else 'Partly'}: red marks where a particle of that energy is "
               "most likely found; at the "
               f"small energy the field varies over the whole shape ({maxima[0]} local maxima), "
               f"at the large one it picks out fine detail ({maxima[1]} maxima). Each field "
               f"integrates to {sums[0]:.4f} and {sums[1]:.4f} over the unit-area surface "
               "(a probability: 1).")
    live = LiveView((LiveSlot(pose), LiveSlot(pose)), {"kind": "wks"}, None, ("teaching-fields",),
                    note=f"the Fields dock shows WKS(·, e); move its slider to column "
                         f"{columns[1] + 1} for the second energy")
    return FigureResult(2, dataset.key, name, [pose.label],
                        {"grid": _grid_text(wks), "energies": [float(wks.axis[c]) for c in columns],
                         "colors": "jet, each panel from its minimum (blue) to its maximum (red)"},
                        {"local maxima": maxima, "integral of M·WKS": sums}, verdict, live=live,
                        figure=figure)


# ---------------------------------------------------------------------------- Fig. 3

def figure_3(bench: Workbench, dataset: DataSet, out: Path) -> FigureResult:
    """The eigenvalues of every pose of up to four shapes, and their spread per k."""
    from ..app.plots.spectrum import draw_pose_spectra

    shapes = dataset.poses
    figure = _figure(3.6 * len(shapes) + 1, 6.4)
    axes = figure.subplots(2, len(shapes), squeeze=False)
    numbers, used = {}, []
    for column, shape in enumerate(shapes):
        meshes = bench.meshes(shape)
        spectra = []
        for number, mesh in enumerate(meshes):
            bench.status((column + number / len(meshes)) / len(shapes),
                         f"Fig. 3: spectra of {shape.name}")
            spectra.append(bench.spectrum(mesh))
        sigma = energy_grid(*spectra, n_energies=bench.settings.n_energies,
                            sigma_steps=bench.settings.sigma_steps,
                            margin=bench.settings.margin).sigma
        drawn = draw_pose_spectra(axes[0, column], axes[1, column], [s.evals for s in spectra],
                                  shape.name, sigma)
        k = drawn.spread.shape[0]
        thirds = [drawn.spread[i * k // 3:(i + 1) * k // 3] for i in range(3)]
        numbers[shape.name] = {"poses": len(meshes), "k": k, "sigma": sigma,
                               "median spread": float(np.median(drawn.spread)),
                               "median spread by third of k": [float(np.median(t))
                                                               for t in thirds]}
        used.append(f"{shape.name}: {', '.join(p.label for p in shape.poses)}")
    figure.tight_layout()
    name = _save(figure, out, f"fig3-{dataset.key}.png")
    parts, trends = [], []
    for shape_name, n in numbers.items():
        low, middle, high = n["median spread by third of k"]
        parts.append(f"{shape_name} {low:.3f} / {middle:.3f} / {high:.3f} (σ {n['sigma']:.3f})")
        trends.append(high / low if low > 0 else float("inf"))
    flat = all(0.5 <= t <= 2 for t in trends)
    below = all(max(n["median spread by third of k"]) < n["sigma"] for n in numbers.values())
    verdict = (f"{'Yes' if flat else 'Partly'}: the poses' log-eigenvalues scatter "
               + ("with a spread that changes little with k" if flat else
                  "with a spread that changes with k (eq. 9 assumes one spread for all k)")
               + " (median std of log λ_k over the first / middle / last third of k: "
               + "; ".join(parts) + ")"
               + ("; the spread stays below the σ of the WKS filters." if below else "."))
    first = shapes[0]
    live = LiveView((LiveSlot(first.poses[0]), LiveSlot(first.poses[bench.others(first)[0]])),
                    {}, None, ("teaching-spectrum",),
                    note="the Spectrum dock shows the eigenvalues of A and B and how far each "
                         "moved")
    return FigureResult(3, dataset.key, name, used,
                        {"eigenpairs": bench.settings.k, "spread": "standard deviation over the "
                         "poses of log λ_k (ddof 1)"}, numbers, verdict, live=live, figure=figure)


# ---------------------------------------------------------------------------- Fig. 4

def _pair(bench: Workbench, dataset: DataSet):
    shape = dataset.pair
    meshes = bench.meshes(shape)
    others = bench.others(shape)
    return shape, meshes, others


def figure_4(bench: Workbench, dataset: DataSet, out: Path) -> FigureResult:
    """Each descriptor of two points, before (A) and after (B) the deformation."""
    from ..app.plots.signature import draw_signatures
    from . import render

    shape, meshes, others = _pair(bench, dataset)
    a, b = meshes[0], meshes[others[0]]
    bench.status(0.1, "Fig. 4: descriptors")
    descriptors = {kind: bench.descriptors([a, b], kind) for kind in ("hks", "shks", "wks")}
    features = feature_points(descriptors["wks"], a)
    points = (int(features[0]), leg_point(a, features, -render.side_direction([a, b])[0]))
    figure = _figure(15, 8.6)
    grid = figure.add_gridspec(3, 3, height_ratios=[1.1, 1, 1])
    bench.status(0.5, "Fig. 4: pictures")
    marks = [("#ff2bd6", "magenta"), ("#00c0ff", "cyan")]
    markers = [(slot, meshes[i].vertices[p], marks[n][0]) for n, p in enumerate(points)
               for slot, i in ((0, 0), (1, others[0]))]
    _picture(figure.add_subplot(grid[0, :]), render.points_view([a, b], markers, size=30),
             f"{a.name} (before) and {b.name} (after); point 1 {marks[0][1]}, point 2 "
             f"{marks[1][1]}")
    numbers = {}
    for column, (kind, d) in enumerate(descriptors.items()):
        for row, p in enumerate(points):
            ax = figure.add_subplot(grid[row + 1, column])
            draw_signatures(ax, d.axis, kind,
                            [(f"before: {a.name}", d.values[0][p], BEFORE_COLOR, "-"),
                             (f"after: {b.name}", d.values[1][p], AFTER_COLOR, "--")],
                            log_y=kind != "wks")
            distances = d.distances(0, p)[1]
            rank = rank_of(distances, p)
            relative = float(distances[p] / np.median(distances))
            ax.set_title(f"{DESCRIPTOR_NAMES[kind]}, point {row + 1} (vertex {p}): rank "
                         f"{rank + 1}, {relative:.2f}× the median distance", fontsize=8.5)
            numbers[f"{kind} point {row + 1}"] = {"vertex": p, "rank": rank,
                                                  "relative distance": relative}
    figure.tight_layout()
    name = _save(figure, out, f"fig4-{dataset.key}.png")
    ranks = {kind: [numbers[f"{kind} point {i}"]["rank"] + 1 for i in (1, 2)]
             for kind in descriptors}
    wks = descriptors["wks"]
    peaks = []
    for row, p in enumerate(points):
        change = np.abs(wks.values[1][p] - wks.values[0][p])
        peak = int(np.argmax(change))
        numbers[f"wks point {row + 1}"]["largest change at e"] = float(wks.axis[peak])
        peaks.append(f"e = {wks.axis[peak]:.2f}")
    best = all(ranks["wks"][i] <= min(ranks["hks"][i], ranks["shks"][i]) for i in (0, 1))
    verdict = (f"{'Yes' if best else 'Partly'}: the WKS of both points before and after differ "
               f"at some energies and agree at others (most at {' and '.join(peaks)} of "
               f"{wks.axis[0]:.2f} … {wks.axis[-1]:.2f}), which says on which scales the shape "
               "changed, while both HKS curves are smooth decays that nearly coincide; the true "
               f"point after the deformation ranks {ranks['wks'][0]} and {ranks['wks'][1]} "
               f"among B's vertices with the WKS, against {ranks['hks'][0]} and "
               f"{ranks['hks'][1]} (HKS) and {ranks['shks'][0]} and {ranks['shks'][1]} (scaled "
               "HKS)" + ("." if best else ": the WKS does not rank both best here."))
    live = LiveView((LiveSlot(shape.poses[0]), LiveSlot(shape.poses[others[0]])),
                    {"kind": "wks"}, (0, points[0]), ("teaching-signature",),
                    note="switch the descriptor in the Steer dock to see the HKS curves; pick "
                         f"vertex {points[1]} for point 2")
    return FigureResult(4, dataset.key, name, [shape.poses[0].label, shape.poses[others[0]].label],
                        {"grids": [_grid_text(d) for d in descriptors.values()],
                         "points": "1: the first WKS feature point (farthest from the mean "
                                   "descriptor); 2: a point on a leg"},
                        numbers, verdict, live=live, figure=figure)


# ---------------------------------------------------------------------------- Fig. 5

def figure_5(bench: Workbench, dataset: DataSet, out: Path) -> FigureResult:
    """Log feature distance from a point on the leg in its frame and two others."""
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import LogNorm

    from ..app.scene.viewer import distance_range
    from ..app.session import Pick
    from . import render

    shape, meshes, others = _pair(bench, dataset)
    frames = [0] + others[:2]
    chosen = [meshes[i] for i in frames]
    reference = chosen[0]
    features = feature_points(bench.descriptors([reference], "wks"), reference)
    point = leg_point(reference, features, -render.side_direction(chosen[:2])[0])
    figure = _figure(16, 8.4)
    axes = figure.subplots(2, len(chosen) + 1)
    numbers = {}
    for row, kind in enumerate(("wks", "hks")):
        bench.status(0.1 + 0.4 * row, f"Fig. 5: {DESCRIPTOR_NAMES[kind]}")
        d = bench.descriptors(chosen, kind)
        distances = d.distances(0, point)
        low, high = distance_range(distances, log_scale=True)
        pictures = []
        for index in range(1, len(chosen)):
            image = render.distance_view([reference, chosen[index]],
                                         [distances[0], distances[index]], Pick(0, point),
                                         color_range=(low, high))
            left, right = render.halves(image)
            if index == 1:
                pictures.append(left)
            pictures.append(right)
        last = chosen[-1]
        closeup = render.distance_view([None, last], [None, distances[-1]],
                                       color_range=(low, high),
                                       focus=(1, last.vertices[point],
                                              CLOSEUP_WIDTH * _scale(last)))
        pictures.append(render.halves(closeup)[1])
        titles = [f"{m.name}" + (" (reference)" if i == 0 else "")
                  for i, m in enumerate(chosen)] + [f"close-up of {last.name}"]
        for ax, image, title in zip(axes[row], pictures, titles):
            _picture(ax, image, f"{DESCRIPTOR_NAMES[kind]}: {title}")
        bar = figure.colorbar(ScalarMappable(LogNorm(low, high), render.COLORMAP),
                              ax=list(axes[row]), fraction=0.025, pad=0.01)
        bar.set_label(f"{DESCRIPTOR_NAMES[kind]} distance (log)", fontsize=8)
        for index in range(1, len(chosen)):
            numbers[f"{kind} {chosen[index].name}"] = _localization(chosen[index],
                                                                    distances[index], point)
    name = _save(figure, out, f"fig5-{dataset.key}.png")
    wks_false = max(numbers[f"wks {m.name}"]["false share"] for m in chosen[1:])
    hks_false = max(numbers[f"hks {m.name}"]["false share"] for m in chosen[1:])
    wks_spread = np.mean([numbers[f"wks {m.name}"]["median error"] for m in chosen[1:]])
    hks_spread = np.mean([numbers[f"hks {m.name}"]["median error"] for m in chosen[1:]])
    holds = wks_false <= hks_false and wks_spread < hks_spread
    verdict = (f"{'Yes' if holds else 'Partly'}: of the best {BEST_SHARE:.0%} of vertices in the "
               f"other frames, at most {wks_false:.0%} lie {FALSE_MATCH:g}·√area or farther from "
               f"the true correspondent with the WKS against up to {hks_false:.0%} with the HKS, "
               f"and they lie {wks_spread:.3f} against {hks_spread:.3f} ·√area from it (median): "
               f"the WKS is {'more' if wks_spread < hks_spread else 'not more'} localized.")
    live = LiveView((LiveSlot(shape.poses[0]), LiveSlot(shape.poses[others[0]])),
                    {"kind": "wks", "log_scale": True}, (0, point), (),
                    note="switch the descriptor to the HKS in the Steer dock to compare")
    return FigureResult(5, dataset.key, name, [shape.poses[i].label for i in frames],
                        {"point": f"vertex {point} on a leg", "grid": "one grid for the three "
                         "frames", "colors": "log scale, one range per row (the viewer's rule)",
                         "judged": f"the best {BEST_SHARE:.0%} of each frame's vertices"},
                        numbers, verdict, live=live, figure=figure)


def _localization(mesh, distances: np.ndarray, true_vertex: int) -> dict:
    """How the best ``BEST_SHARE`` of vertices by feature distance lie around the truth."""
    count = max(1, int(round(BEST_SHARE * mesh.n_vertices)))
    best = best_matches(distances, count)
    geodesic = GeodesicSolver(mesh, "heat").from_source(true_vertex, keep=False) / _scale(mesh)
    errors = geodesic[best]
    return {"rank": rank_of(distances, true_vertex), "best error": float(errors[0]),
            "median error": float(np.median(errors)),
            "false share": float(np.mean(errors >= FALSE_MATCH))}


# ---------------------------------------------------------------------------- Fig. 6

def figure_6(bench: Workbench, dataset: DataSet, out: Path) -> FigureResult:
    """The 50 best matches of a reference point on noisy, resampled and holed copies of
    another pose."""
    from ..app.session import Matches, Pick
    from . import render

    shape, meshes, others = _pair(bench, dataset)
    reference, posed = meshes[0], meshes[others[0]]
    features = feature_points(bench.descriptors([reference], "wks"), reference)
    point = leg_point(reference, features, -render.side_direction([reference, posed])[0])
    on_reference = GeodesicSolver(reference, "heat").from_source(point, keep=False) / \
        _scale(reference)
    figure = _figure(12, 13.5)
    axes = figure.subplots(len(FIG6_KINDS), 1)
    numbers = {}
    for row, kind in enumerate(FIG6_KINDS):
        bench.status(row / len(FIG6_KINDS), f"Fig. 6: {kind} {STRONGEST}")
        result = bench.perturbed(posed, kind, STRONGEST)
        copy, truth = result.mesh, result.ground_truth
        d = bench.descriptors([reference, copy], "wks")
        distances = d.distances(0, point)
        best = best_matches(distances[1], 50)
        # the pose's vertex order is the reference's: truth maps the copy to both
        errors = np.where(truth[best] >= 0, on_reference[np.maximum(truth[best], 0)], np.nan)
        mapped = np.flatnonzero(truth >= 0)
        true_vertex = int(mapped[np.argmin(on_reference[truth[mapped]])])
        image = render.distance_view([reference, copy], distances, Pick(0, point),
                                     Matches(1, best, distances[1][best]), true_vertex)
        _picture(axes[row], image, f"{PERTURBATIONS[kind].title}, strength {STRONGEST}: "
                 f"{result.summary} ({copy.n_vertices} vertices)")
        numbers[f"{kind} {STRONGEST}"] = {
            "vertices": copy.n_vertices, "summary": result.summary,
            "rank of the true correspondent": rank_of(distances[1], true_vertex),
            "best match error": float(errors[0]),
            "share of the 50 within 0.1·√area": float(np.nanmean(errors <= FALSE_MATCH))}
    figure.tight_layout()
    name = _save(figure, out, f"fig6-{dataset.key}.png")
    shares = [numbers[f"{k} {STRONGEST}"]["share of the 50 within 0.1·√area"] for k in FIG6_KINDS]
    firsts = [numbers[f"{k} {STRONGEST}"]["best match error"] for k in FIG6_KINDS]
    verdict = (f"{'Yes' if min(shares) >= 0.5 else 'Partly'}: on the noisy, resampled and holed "
               f"copies {', '.join(f'{s:.0%}' for s in shares)} of the 50 best matches lie within "
               f"{FALSE_MATCH:g}·√area of the true correspondent, the best one "
               f"{', '.join(f'{e:.3f}' for e in firsts)} ·√area from it.")
    live = LiveView((LiveSlot(shape.poses[0]),
                     LiveSlot(shape.poses[others[0]], (FIG6_KINDS[0], STRONGEST))),
                    {"kind": "wks", "n_matches": 50}, (0, point), (),
                    truth_from_perturbation=True,
                    note="B is the noisy copy; the lines go to the pick's 50 best matches")
    return FigureResult(6, dataset.key, name, [shape.poses[0].label,
                                               f"{shape.poses[others[0]].label}, perturbed"],
                        {"point": f"vertex {point} on a leg of the reference",
                         "strength": f"{STRONGEST} of 5 (the strongest)",
                         "seed": bench.settings.seed, "matches": 50},
                        numbers, verdict, live=live, figure=figure)


# ---------------------------------------------------------------------------- Fig. 7

def figure_7(bench: Workbench, dataset: DataSet, out: Path) -> FigureResult:
    """The greedy matching of Sec. 3.4 with 40 feature points."""
    from ..app.scene.lines import FAIR_ERROR, GOOD_ERROR, match_colors
    from ..core.matching import match_pair
    from . import render

    shape, meshes, others = _pair(bench, dataset)
    a, b = meshes[0], meshes[others[0]]
    d = bench.descriptors([a, b], "wks")
    bench.status(0.2, "Fig. 7: matching")
    truth = Correspondence.identity(a.n_vertices, b.n_vertices)
    result = match_pair(a, b, d.values[0], d.values[1], d.metric, d.delta, None, MATCH_POINTS,
                        MATCH_CANDIDATES, truth, cancel=bench.cancel)
    matching, errors = result.matching, result.errors
    colors = match_colors(errors, len(matching))
    bench.status(0.7, "Fig. 7: picture")
    image = render.match_view([a, b], a.vertices[matching.source], b.vertices[matching.target],
                              colors)
    figure = _figure(12, 5.4)
    _picture(figure.add_subplot(), image, f"{len(matching)} pairs; green within "
             f"{GOOD_ERROR:g}·√area of the truth, orange within {FAIR_ERROR:g}, red beyond")
    figure.tight_layout()
    name = _save(figure, out, f"fig7-{dataset.key}.png")
    good = float(np.mean(errors <= GOOD_ERROR))
    fair = float(np.mean(errors <= FAIR_ERROR))
    numbers = {"pairs": len(matching), f"within {GOOD_ERROR:g}": good,
               f"within {FAIR_ERROR:g}": fair, "median error": float(np.median(errors))}
    verdict = (f"{'Yes' if fair >= 0.75 else 'Partly'}: of {len(matching)} matched feature "
               f"points {good:.0%} land within {GOOD_ERROR:g}·√area of the true correspondent and "
               f"{fair:.0%} within {FAIR_ERROR:g} (median error {np.median(errors):.3f} "
               "·√area; red lines are the misses).")
    live = LiveView((LiveSlot(shape.poses[0]), LiveSlot(shape.poses[others[0]])), {"kind": "wks"},
                    None, ("match",), note="press Match in the Match dock (40 feature points)")
    return FigureResult(7, dataset.key, name, [shape.poses[0].label, shape.poses[others[0]].label],
                        {"feature points": MATCH_POINTS, "candidates per point": MATCH_CANDIDATES,
                         "geodesics": "heat method"}, numbers, verdict, live=live, figure=figure)


# ---------------------------------------------------------------------------- Fig. 8

def _evaluate(bench: Workbench, a, b, truth):
    from ..core.evaluation import evaluate_pair

    s = bench.settings
    return evaluate_pair(a, b, bench.spectrum(a), bench.spectrum(b), truth, DESCRIPTOR_KINDS,
                         EVAL_REFERENCES, geodesic=None, seed=s.seed,
                         max_percent=EVAL_MAX_PERCENT, n_energies=s.n_energies,
                         sigma_steps=s.sigma_steps, fps_space=EVAL_FPS_SPACE, margin=s.margin,
                         cancel=bench.cancel)


def fig8_cases(bench: Workbench, dataset: DataSet) -> list[tuple[str, int, Optional[int]]]:
    """Fig. 8 right's pairs, (kind, strength, pose): every perturbation kind at every strength
    of the reference pose (pose None), and the isometry class: the other poses, the nearest to
    the reference first (:func:`~.workbench.pose_difference`), up to five, as strengths 1–5."""
    shape, meshes, _ = _pair(bench, dataset)
    cases = [(kind, strength, None) for kind, entry in PERTURBATIONS.items() if entry.function
             for strength in (1, 2, 3, 4, 5)]
    nearest = sorted(range(1, len(meshes)),
                     key=lambda i: (pose_difference(meshes[0], meshes[i]), i))[:5]
    return cases + [("isometry", n + 1, index) for n, index in enumerate(nearest)]


PERCENTS = np.linspace(0.0, EVAL_MAX_PERCENT, 101)[1:]


def figure_8(bench: Workbench, dataset: DataSet, out: Path) -> FigureResult:
    """Hit rate against 100·k/N: one articulated pair (left), and the mean over every
    perturbation kind and strength (right)."""
    shape, meshes, others = _pair(bench, dataset)
    a, b = meshes[0], meshes[others[0]]
    bench.status(0.02, "Fig. 8 left: evaluation")
    left = _evaluate(bench, a, b, Correspondence.identity(a.n_vertices, b.n_vertices))
    cases = fig8_cases(bench, dataset)
    right, skipped = [], []
    for number, (kind, strength, pose) in enumerate(cases):
        bench.status(0.1 + 0.9 * number / len(cases), f"Fig. 8 right: {kind} {strength}")
        if pose is not None:
            target = meshes[pose]
            truth = Correspondence.identity(a.n_vertices, target.n_vertices)
        else:
            try:
                result = bench.perturbed(a, kind, strength)
            except PerturbError as exc:  # e.g. no two parts close enough for a shortcut
                skipped.append(f"{kind} {strength}: {exc}")
                continue
            target = result.mesh
            truth = Correspondence(result.ground_truth, a.n_vertices)
        right.append((kind, strength, target.name, _evaluate(bench, a, target, truth)))
    figure = _figure(13, 5)
    ax_left, ax_right = figure.subplots(1, 2)
    numbers = {"left": {}, "right": {}, "right by kind": {}}
    for kind in DESCRIPTOR_KINDS:
        own = left[kind].on_own_feature_points()
        _, percent, rates = own.hit_curve(EVAL_MAX_PERCENT)
        at_1, se = own.hit_rate(1.0), own.standard_error(1.0)
        ax_left.plot(percent, 100 * rates, color=_COLORS[kind], lw=1.8,
                     label=f"{DESCRIPTOR_NAMES[kind]} ({100 * at_1:.1f} ± {100 * se:.1f} % at 1 %)")
        numbers["left"][kind] = {"hit rate at 1%": at_1, "standard error": se,
                                 "reference points": int(own.references.shape[0]),
                                 "curve": [float(x) for x in rates]}
        per_case = np.array([[e[kind].on_own_feature_points().hit_rate(p) for p in PERCENTS]
                             for *_, e in right])
        mean = per_case.mean(axis=0)
        error = per_case.std(axis=0, ddof=1) / np.sqrt(len(right)) if len(right) > 1 \
            else np.zeros_like(mean)
        at = int(np.argmin(np.abs(PERCENTS - 1.0)))
        ax_right.plot(PERCENTS, 100 * mean, color=_COLORS[kind], lw=1.8,
                      label=f"{DESCRIPTOR_NAMES[kind]} ({100 * mean[at]:.1f} ± "
                            f"{100 * error[at]:.1f} % at 1 %)")
        ax_right.fill_between(PERCENTS, 100 * (mean - error), 100 * (mean + error),
                              color=_COLORS[kind], alpha=0.15, lw=0)
        numbers["right"][kind] = {"hit rate at 1%": float(mean[at]),
                                  "standard error": float(error[at]), "pairs": len(right),
                                  "curve": [float(x) for x in mean]}
        for (case_kind, strength, _, e) in right:
            numbers["right by kind"].setdefault(case_kind, {}).setdefault(kind, []).append(
                e[kind].on_own_feature_points().hit_rate(1.0))
    for ax, side, title in ((ax_left, "left", f"{a.name} → {b.name}"),
                            (ax_right, "right", f"{shape.poses[0].label}: mean over "
                             f"{len(right)} perturbed copies and poses")):
        ax.plot([1.0], [100 * PAPER_HIT_RATES[side]], "*", ms=13, color="black",
                label=f"the paper's WKS: {100 * PAPER_HIT_RATES[side]:.0f} % at 1 %")
        ax.axvline(1.0, color="0.6", lw=0.8, ls=":")
        ax.set_xlim(0, EVAL_MAX_PERCENT)
        ax.set_ylim(0, 100)
        ax.set_xlabel("100·k/N  (the best k matches, % of the vertices of B)")
        ax.set_ylabel("hit rate (% of reference points)")
        ax.set_title(title, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
    figure.tight_layout()
    name = _save(figure, out, f"fig8-{dataset.key}.png")
    for case_kind, values in numbers["right by kind"].items():
        for kind in values:
            values[kind] = float(np.mean(values[kind]))
    numbers["right cases"] = [
        {"kind": case_kind, "strength": strength, "mesh": target,
         **{f"{kind} at 1%": e[kind].on_own_feature_points().hit_rate(1.0)
            for kind in DESCRIPTOR_KINDS}} for case_kind, strength, target, e in right]
    numbers["right not made"] = skipped
    comparisons = [c.describe() for c in left.comparisons(1.0)]
    numbers["left"]["paired tests on the union of feature points"] = comparisons
    w_left, w_right = numbers["left"]["wks"], numbers["right"]["wks"]
    best_left = max(DESCRIPTOR_KINDS, key=lambda k: numbers["left"][k]["hit rate at 1%"])
    best_right = max(DESCRIPTOR_KINDS, key=lambda k: numbers["right"][k]["hit rate at 1%"])
    verdict = (f"Left: the WKS finds {_pct(w_left['hit rate at 1%'])} ± "
               f"{_pct(w_left['standard error'])} at 1 % (the paper 87 %), "
               f"{'above' if best_left == 'wks' else 'not above'} both HKS. Right: "
               f"{_pct(w_right['hit rate at 1%'])} ± {_pct(w_right['standard error'])} over "
               f"{len(right)} pairs (the paper 63 % on SHREC 2010), "
               f"{'above' if best_right == 'wks' else 'not above'} both HKS."
               + (f" Not made: {'; '.join(skipped)}." if skipped else ""))
    paper = {"left": f"87 % of the reference points at 1 % (WKS, a Vlasic crane pair)",
             "right": "63 % at 1 % (WKS, SHREC 2010: 9 transformations × 5 strengths)",
             "ours left": f"{_pct(w_left['hit rate at 1%'])} ± {_pct(w_left['standard error'])}",
             "ours right": f"{_pct(w_right['hit rate at 1%'])} ± "
                           f"{_pct(w_right['standard error'])}"}
    live = LiveView((LiveSlot(shape.poses[0]), LiveSlot(shape.poses[others[0]])),
                    {"kind": "wks"}, None, ("perturb",),
                    note="the Perturb dock makes the perturbed copies and shows the hit rate "
                         "within the best 1 %; `wksviewer eval` draws the left curve")
    data = [f"left: {shape.poses[0].label} → {shape.poses[others[0]].label}",
            f"right: {shape.poses[0].label} → " + ", ".join(
                f"{k} {s}" for k, s, *_ in right)]
    return FigureResult(8, dataset.key, name, data,
                        {"references": f"{EVAL_REFERENCES}, each descriptor on its own feature "
                                       "points (the paper's protocol; `wksviewer eval`'s rows "
                                       "'own')", "curve": f"k = 1 … {EVAL_MAX_PERCENT:g} % of N",
                         "perturbation seed": bench.settings.seed,
                         "standard errors": "left: binomial √(h(1−h)/r); right: of the mean "
                                            "over pairs"},
                        numbers, verdict, paper=paper, live=live,
                        figure=figure)


#: Figure number → function, in the paper's order.
FIGURES = {1: figure_1, 2: figure_2, 3: figure_3, 4: figure_4, 5: figure_5, 6: figure_6,
           7: figure_7, 8: figure_8}
