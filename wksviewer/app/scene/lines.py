"""Lines across the two viewports: from points in A's viewport to points in B's (or back).

No 3D actor can join points that live in two renderers, so these lines are 2D actors on an
overlay renderer (layer 1, covering the whole window, not interactive, never pickable), and
their end points are projected from the two cameras every time the window renders, so they
follow rotation, zoom and free cameras. The viewer draws two sets with it: the pick's lines to
its best matches (colored by distance through a lookup table) and the Match dock's pairs
(colored directly).
"""

from __future__ import annotations

from typing import Optional

import numpy as np
import pyvista as pv

from .._vtk import vtk

__all__ = ["CrossLines", "world_to_display", "match_colors", "GOOD_ERROR", "FAIR_ERROR"]

#: A matched pair within this geodesic error (÷ √area) of the truth is drawn green.
GOOD_ERROR = 0.05
#: Within this, orange; beyond it, red.
FAIR_ERROR = 0.15
_GREEN, _ORANGE, _RED, _PLAIN = (46, 204, 64), (255, 153, 0), (230, 40, 40), (90, 200, 250)


def match_colors(errors: Optional[np.ndarray], count: int) -> np.ndarray:
    """(count, 3) uint8 colors of matched pairs: green within :data:`GOOD_ERROR` of the truth,
    orange within :data:`FAIR_ERROR`, red beyond; one plain color where the truth is not known
    (``errors`` None, or NaN for a pair a partial truth cannot judge)."""
    out = np.empty((count, 3), np.uint8)
    out[:] = _PLAIN
    if errors is None:
        return out
    errors = np.asarray(errors, float)
    judged = ~np.isnan(errors)
    errors = np.where(judged, errors, np.inf)
    out[judged] = _RED
    out[judged & (errors <= FAIR_ERROR)] = _ORANGE
    out[judged & (errors <= GOOD_ERROR)] = _GREEN
    return out


def world_to_display(renderer, points: np.ndarray) -> np.ndarray:
    """Display (window pixel, origin bottom left) coordinates of world points.

    Parameters
    ----------
    renderer : vtkRenderer
    points : (n, 3) float

    Returns
    -------
    (n, 2) float64
    """
    points = np.asarray(points, np.float64).reshape(-1, 3)
    camera = renderer.GetActiveCamera()
    matrix = camera.GetCompositeProjectionTransformMatrix(renderer.GetTiledAspectRatio(), -1, 1)
    m = np.array([[matrix.GetElement(i, j) for j in range(4)] for i in range(4)])
    h = np.c_[points, np.ones(len(points))] @ m.T
    ndc = h[:, :2] / h[:, 3:4]
    x0, y0, x1, y1 = renderer.GetViewport()
    width, height = renderer.GetRenderWindow().GetSize()
    x = (x0 + (ndc[:, 0] + 1) / 2 * (x1 - x0)) * width
    y = (y0 + (ndc[:, 1] + 1) / 2 * (y1 - y0)) * height
    return np.c_[x, y]


class CrossLines:
    """One set of lines between the viewports, drawn on ``overlay``.

    Parameters
    ----------
    overlay : vtkRenderer
        The overlay renderer (layer 1); sets added later are drawn on top.
    renderers : (vtkRenderer, vtkRenderer)
        The viewports of A and B, whose cameras project the end points.
    width : float
        Line width in pixels.
    lookup_table : vtkLookupTable, optional
        Colors scalars through it (:meth:`set` with ``scalars``), in its own range.
    color : color, optional
        One color for every line (instead of scalars or per-line colors).
    """

    def __init__(self, overlay, renderers, width: float, lookup_table=None, color=None):
        self.renderers = renderers
        self.poly = vtk.vtkPolyData()
        self.poly.SetPoints(vtk.vtkPoints())
        self.poly.SetLines(vtk.vtkCellArray())
        mapper = vtk.vtkPolyDataMapper2D()
        mapper.SetInputData(self.poly)
        mapper.SetScalarModeToUseCellData()
        if lookup_table is not None:
            mapper.SetLookupTable(lookup_table)
            mapper.UseLookupTableScalarRangeOn()
        else:
            mapper.SetColorModeToDirectScalars()
        self.actor = vtk.vtkActor2D()
        self.actor.SetMapper(mapper)
        self.actor.GetProperty().SetLineWidth(width)
        if color is not None:
            mapper.ScalarVisibilityOff()
            self.actor.GetProperty().SetColor(pv.Color(color).float_rgb)
        self.actor.PickableOff()
        self.actor.SetVisibility(False)
        overlay.AddViewProp(self.actor)
        self._slots = (0, 1)
        self._starts = np.zeros((0, 3))
        self._ends = np.zeros((0, 3))

    def set(self, start_slot: int, starts: np.ndarray, end_slot: int, ends: np.ndarray,
            scalars: Optional[np.ndarray] = None, colors: Optional[np.ndarray] = None) -> None:
        """Line i from ``starts[i]`` (world, in ``start_slot``'s viewport) to ``ends[i]`` (in
        ``end_slot``'s); a single start point is shared by every line.

        ``scalars`` (m,) go through the lookup table; ``colors`` (m, 3) uint8 are used as
        they are.
        """
        ends = np.asarray(ends, np.float64).reshape(-1, 3)
        starts = np.asarray(starts, np.float64).reshape(-1, 3)
        if starts.shape[0] == 1 and ends.shape[0] != 1:
            starts = np.repeat(starts, ends.shape[0], axis=0)
        if starts.shape != ends.shape:
            raise ValueError(f"{starts.shape[0]} start points for {ends.shape[0]} end points")
        self._slots = (int(start_slot), int(end_slot))
        self._starts, self._ends = starts, ends
        m = ends.shape[0]
        # the lines and their colors change here only; a render moves their end points
        lines = vtk.vtkCellArray()
        lines.SetData(pv.convert_array(np.arange(0, 2 * m + 1, 2, dtype=np.int64),
                                       array_type=vtk.VTK_ID_TYPE),
                      pv.convert_array(np.arange(2 * m, dtype=np.int64),
                                       array_type=vtk.VTK_ID_TYPE))
        self.poly.SetLines(lines)
        cell_data = self.poly.GetCellData()
        if scalars is not None:
            cell_data.SetScalars(pv.convert_array(np.asarray(scalars, np.float64).copy(),
                                                  name="distance"))
        elif colors is not None:
            cell_data.SetScalars(pv.convert_array(
                np.ascontiguousarray(np.asarray(colors, np.uint8).reshape(-1, 3)), name="colors"))
        self.project()

    def clear(self) -> None:
        self._starts = self._ends = np.zeros((0, 3))
        self.project()

    @property
    def n_lines(self) -> int:
        return int(self._ends.shape[0])

    @property
    def visible(self) -> bool:
        return bool(self.actor.GetVisibility())

    def end_points(self) -> np.ndarray:
        """(m, 2, 2) display coordinates of each line's start and end (for tests and tools)."""
        points = self.poly.GetPoints()
        if not self.visible or points is None or points.GetNumberOfPoints() == 0:
            return np.zeros((0, 2, 2))
        return pv.convert_array(points.GetData())[:, :2].reshape(-1, 2, 2).copy()

    def project(self) -> None:
        """Recompute the 2D end points from the current cameras (before every render)."""
        m = self._ends.shape[0]
        if m == 0:
            self.actor.SetVisibility(False)
            return
        points = np.zeros((2 * m, 3))
        points[0::2, :2] = world_to_display(self.renderers[self._slots[0]], self._starts)
        points[1::2, :2] = world_to_display(self.renderers[self._slots[1]], self._ends)
        vtk_points = vtk.vtkPoints()
        vtk_points.SetData(pv.convert_array(points))
        self.poly.SetPoints(vtk_points)
        self.poly.Modified()
        self.actor.SetVisibility(True)
