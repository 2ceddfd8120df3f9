"""The VTK names the app uses, imported from their own VTK modules (the pyvista way,
``pyvista/core/_vtk_core.py``): ``import vtk`` loads every module of VTK, about 0.4 s of the
viewer's start that nothing here needs. Use it as ``from .._vtk import vtk`` … ``vtk.vtkPoints()``.
"""

from types import SimpleNamespace

from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkCommonCore import (VTK_COLOR_MODE_MAP_SCALARS, VTK_ID_TYPE,
                                      VTK_UNSIGNED_CHAR, vtkDoubleArray, vtkLookupTable,
                                      vtkPoints)
from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkPolyData
from vtkmodules.vtkRenderingAnnotation import vtkScalarBarActor
from vtkmodules.vtkRenderingCore import (vtkActor2D, vtkCellPicker, vtkPolyDataMapper2D,
                                         vtkRenderer, vtkTextActor, vtkWindowToImageFilter)

__all__ = ["vtk", "vtk_to_numpy"]

vtk = SimpleNamespace(
    VTK_COLOR_MODE_MAP_SCALARS=VTK_COLOR_MODE_MAP_SCALARS, VTK_ID_TYPE=VTK_ID_TYPE,
    VTK_UNSIGNED_CHAR=VTK_UNSIGNED_CHAR, vtkActor2D=vtkActor2D, vtkCellArray=vtkCellArray,
    vtkCellPicker=vtkCellPicker, vtkDoubleArray=vtkDoubleArray, vtkLookupTable=vtkLookupTable,
    vtkPoints=vtkPoints, vtkPolyData=vtkPolyData, vtkPolyDataMapper2D=vtkPolyDataMapper2D,
    vtkRenderer=vtkRenderer, vtkScalarBarActor=vtkScalarBarActor, vtkTextActor=vtkTextActor,
    vtkWindowToImageFilter=vtkWindowToImageFilter)
