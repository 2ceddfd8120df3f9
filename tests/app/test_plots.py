"""The plot modules' pure helpers (no Qt, no display)."""

from __future__ import annotations

import numpy as np

from wksviewer.app.plots.spectrum import band_samples


def test_band_samples_spread_inside_the_band():
    picks = band_samples(100, (20, 41), at_most=5)
    np.testing.assert_array_equal(picks, [20, 25, 30, 35, 40])
    assert band_samples(100, None, at_most=3).tolist() == [0, 50, 99]
    assert band_samples(100, (7, 8)).tolist() == [7]


def _inside(figure, artist) -> bool:
    box = artist.get_window_extent(figure.canvas.get_renderer())  # an Agg canvas
    frame = figure.bbox
    return (box.x0 >= frame.x0 - 0.5 and box.x1 <= frame.x1 + 0.5 and box.y0 >= frame.y0 - 0.5
            and box.y1 <= frame.y1 + 0.5)


def test_signature_labels_and_legend_fit_a_docks_figure():
    """At a dock's size (1000 × 200 px) every label is inside the figure (the scaled HKS's
    y-label was cut at both ends) and the legend sits above the axes, not over the curves
    (issue 16, 3)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from wksviewer.app.plots.signature import draw_signature

    axis = np.linspace(-6, 0.4, 100)
    curves = {"pick": ("picked: A vertex 100", np.exp(-axis ** 2)),
              "best": ("best match: B vertex 230", np.exp(-axis ** 2) * 1.01),
              "true": ("true correspondent: B vertex 100 (rank 12)", np.exp(-axis ** 2) * 0.99)}
    for kind in ("wks", "hks", "shks"):
        figure = Figure(figsize=(10, 2.0), dpi=100, layout="constrained")
        FigureCanvasAgg(figure)
        ax = figure.add_subplot()
        draw_signature(ax, axis, kind, curves, band=(-5.0, -1.0))
        figure.canvas.draw()
        for artist in (ax.xaxis.label, ax.yaxis.label, ax.get_legend()):
            assert _inside(figure, artist), (kind, artist)
        legend = ax.get_legend().get_window_extent(figure.canvas.get_renderer())
        assert legend.y0 >= ax.get_window_extent().y1 - 1  # above the axes


def test_a_narrow_signature_figure_puts_its_legend_on_more_rows():
    """At 600 px wide the three entries side by side were printed over each other and the
    constrained layout squeezed the axes to a third of the figure to make room (stranger G8)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from wksviewer.app.plots.signature import SignatureArtists

    axis = np.linspace(2, 8, 100)
    curves = {"pick": ("picked: A vertex 3869", np.exp(-(axis - 4) ** 2)),
              "best": ("best match: B vertex 4167", np.exp(-(axis - 4) ** 2)),
              "true": ("true correspondent: B vertex 3869 (rank 155)", np.exp(-(axis - 4) ** 2))}
    columns = {}
    for width in (12.0, 6.86, 6.0, 3.2):  # (6.86: the dock at 1024 x 700, as the stranger saw it)
        figure = Figure(figsize=(width, 2.6), dpi=100, layout="constrained")
        FigureCanvasAgg(figure)
        ax = figure.add_subplot()
        artists = SignatureArtists(ax)
        artists.update(axis, "wks", curves, band=(3.0, 6.0))
        figure.canvas.draw()
        renderer = figure.canvas.get_renderer()
        legend = ax.get_legend()
        columns[width] = legend._ncols
        boxes = [t.get_window_extent(renderer) for t in legend.get_texts()]
        for i, one in enumerate(boxes):
            assert one.x1 <= figure.bbox.x1 + 0.5, (width, legend.get_texts()[i].get_text())
            for other in boxes[i + 1:]:
                assert not one.overlaps(other), (width, one, other)
        assert ax.get_window_extent(renderer).width >= 0.6 * figure.bbox.width, width
        if width >= 6.0:  # (at 320 px the x label alone is wider than the figure)
            assert _inside(figure, ax.xaxis.label)
    assert columns[12.0] == 3 and columns[6.86] < 3 and columns[6.0] < 3 and columns[3.2] == 1


def test_the_signature_legend_reads_along_its_rows():
    """Pick, best match and true correspondent side by side on the first row, the band and the
    marker below (matplotlib fills a legend's columns top to bottom)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from wksviewer.app.plots.signature import SignatureArtists

    axis = np.linspace(2, 8, 100)
    curves = {"pick": ("the pick (on A)", np.exp(-(axis - 4) ** 2)),
              "best": ("its best match (on B)", np.exp(-(axis - 4) ** 2)),
              "true": ("its true correspondent (on B)", np.exp(-(axis - 4) ** 2))}
    figure = Figure(figsize=(12.0, 2.6), dpi=100, layout="constrained")
    FigureCanvasAgg(figure)
    ax = figure.add_subplot()
    SignatureArtists(ax).update(axis, "wks", curves, band=(3.0, 6.0), marker=5.0)
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    legend = ax.get_legend()
    assert legend._ncols == 3
    place = {t.get_text(): t.get_window_extent(renderer) for t in legend.get_texts()}
    first = [place[label] for label, _ in curves.values()]
    assert first[0].x0 < first[1].x0 < first[2].x0  # one row, left to right
    assert abs(first[0].y0 - first[1].y0) < 1 and abs(first[1].y0 - first[2].y0) < 1
    band, marker = place["band of eq. (11)"], place["e of the Fields dock"]
    assert band.y1 <= first[0].y0 + 1 and abs(band.y0 - marker.y0) < 1  # the second row
    assert band.x0 < marker.x0
