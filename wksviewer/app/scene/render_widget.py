"""A pyvista plotter in a native child window: VTK renders straight into its own window.

pyvistaqt's ``QtInteractor`` is a ``QOpenGLWidget``: VTK renders into a framebuffer object,
and a window that holds one is composed by OpenGL on every update, the whole window, whatever
changed. With Mesa's llvmpipe that composition is 22–25 ms at 1600×1000 (a label's new text
costs as much as a frame), and it comes on top of every render (issue 13: a pick's frame was
render 35 ms + composition 34 ms). Here VTK's own ``QVTKRenderWindowInteractor`` on a plain
``QWidget`` gives VTK a native window to draw in: a render is presented by VTK's own buffer
swap, and the rest of the window stays a raster window whose changed parts alone are copied
to the screen (a label: about a millisecond).

:class:`RenderWidget` is that widget with pyvista's plotting API (``BasePlotter``): subplots,
``add_mesh``, ``renderers``, ``iren``, ``screenshot``. It renders when asked (``render``) and
when the window system asks (an expose).
"""

from __future__ import annotations

import contextlib

from pyvista.plotting import BasePlotter
from pyvista.plotting.render_window_interactor import RenderWindowInteractor

from qtpy.QtCore import QEvent
from qtpy.QtGui import QPlatformSurfaceEvent
from qtpy.QtWidgets import QWidget

__all__ = ["RenderWidget"]


def _native_interactor_class():
    import qtpy
    import vtkmodules.qt

    # VTK's module picks its Qt binding and base class when it is first imported
    vtkmodules.qt.PyQtImpl = qtpy.API_NAME
    vtkmodules.qt.QVTKRWIBase = "QWidget"
    from vtkmodules.qt import QVTKRenderWindowInteractor as module

    if module.QVTKRWIBase != "QWidget":
        raise ImportError("VTK's QVTKRenderWindowInteractor was imported before with a "
                          f"{module.QVTKRWIBase} base; wksviewer needs its QWidget one")
    return module.QVTKRenderWindowInteractor


_GLX_KEEPER = None


def _render_window():
    """A new render window for a native window of this platform. On X, VTK's X window
    itself (VTK's factory would first try whether it can open one)."""
    from qtpy.QtGui import QGuiApplication

    if QGuiApplication.platformName() == "xcb":
        from vtkmodules.vtkRenderingOpenGL2 import vtkXOpenGLRenderWindow

        global _GLX_KEEPER
        if _GLX_KEEPER is None:
            # VTK loads GLX through one X connection of its own, shared by all its X windows,
            # and closes it when the last of them is destroyed: at the end of the process at
            # the latest, when the X server may be gone (a test run's Xvfb stops first), and
            # Xlib then ends the process with status 1. One window that is never destroyed
            # (never shown either: it costs nothing) keeps that connection to the end.
            _GLX_KEEPER = vtkXOpenGLRenderWindow()
            _GLX_KEEPER.Register(None)
        return vtkXOpenGLRenderWindow()
    from vtkmodules.vtkRenderingCore import vtkRenderWindow

    return vtkRenderWindow()


def _share_display(render_window) -> None:
    """VTK draws through the application's own X connection. Given a window and no
    connection, VTK opens one of its own and closes it when the render window goes, at the end
    of the process at the latest: after the X server has gone (a test run's Xvfb stops first)
    Xlib finds it broken and ends the process with status 1."""
    from qtpy.QtWidgets import QApplication

    native = getattr(QApplication.instance(), "nativeInterface", lambda: None)()
    display = getattr(native, "display", None)
    if display is not None and display():
        render_window.SetDisplayId(f"_{int(display()):x}_p_void")


@contextlib.contextmanager
def _no_base_plotter_init():
    """Qt's widget constructor continues the cooperative ``super()`` chain into
    ``BasePlotter.__init__`` with no arguments; it is called once, with ours, afterwards."""
    original = BasePlotter.__init__
    BasePlotter.__init__ = lambda self, *a, **k: None
    try:
        yield
    finally:
        BasePlotter.__init__ = original


class RenderWidget(_native_interactor_class(), BasePlotter):
    """A widget with a native window VTK renders into, and pyvista's plotter API.

    Parameters
    ----------
    parent : QWidget, optional
    multi_samples : int
        Multisampling of the render window (0: none; llvmpipe pays for every sample).
    **plotter : keyword arguments of pyvista's ``BasePlotter`` (``shape``, ``border``, …)
    """

    #: VTK's widget looks every unknown attribute up on its interactor: before there is one
    #: (a constructor that failed, then ``__del__``) the lookup must end, not recurse
    _Iren = None
    #: Closed until built (Qt sends events while VTK's widget is made), then until close()
    _closed = True
    _window_id = None  # the native window VTK draws in
    _watched = None  # that window's QWindow, whose surface events say when it goes

    def __init__(self, parent=None, multi_samples: int = 0, **plotter):
        render_window = _render_window()
        _share_display(render_window)  # before VTK's widget gives it the window
        with _no_base_plotter_init():
            super().__init__(parent, rw=render_window)  # VTK's widget: the native window
        BasePlotter.__init__(self, **plotter)
        self.ren_win = render_window  # BasePlotter's render_window reads it
        render_window.SetMultiSamples(int(multi_samples))
        for renderer in self.renderers:
            render_window.AddRenderer(renderer)
        self.iren = RenderWindowInteractor(self, interactor=render_window.GetInteractor())
        # pyvista's mouse-move observer renders on every move; the style renders what it moves
        self.iren.interactor.RemoveObservers("MouseMoveEvent")
        # Enable, not Initialize: VTK's Initialize renders at once, making the GL context and
        # compiling shaders before the window is even shown (0.3 s of every start, two views);
        # the first frame is drawn when the window first paints
        self.iren.interactor.Enable()
        self.enable_trackball_style()
        self.setAcceptDrops(False)
        self._first_time = False  # BasePlotter: this plotter renders when asked
        self._closed = False
        self._window_id = int(self.winId())
        self._watch_surface()

    def render(self) -> None:
        """Render now: VTK draws into the native window and swaps its buffers."""
        if self._closed or self.render_window is None:
            return
        self._rendered = True
        BasePlotter.render(self)

    def _check_has_ren_win(self) -> None:
        # pyvista reads pictures back from the current GL context; two views, two contexts
        if self.render_window is not None:
            self.render_window.MakeCurrent()
        BasePlotter._check_has_ren_win(self)

    # ------------------------------------------------------------------ the native window
    # Qt makes the native window again when its top-level window is made again: a floating
    # dock closed and reopened, or docked again. VTK's render window then has to let go of
    # the old one (its GL context, while that window still exists) and draw into the new one.

    def _watch_surface(self) -> None:
        handle = self.windowHandle()
        if handle is not None and handle is not self._watched:
            handle.installEventFilter(self)
            self._watched = handle

    def eventFilter(self, watched, event):  # noqa: N802 - Qt's name
        if watched is self._watched and event.type() == QEvent.PlatformSurface and \
                event.surfaceEventType() == QPlatformSurfaceEvent.SurfaceAboutToBeDestroyed:
            self._release_window()
        return False

    def _release_window(self) -> None:
        """The native window is about to go: VTK gives up its context and GPU copies (made
        again on the next render, in the next window)."""
        if not self._closed and self._window_id is not None:
            self._RenderWindow.Finalize()
            self._window_id = None

    def event(self, event):  # noqa: D102 - Qt's
        if event.type() == QEvent.WinIdChange and not self._closed:
            self._follow_window()
        return super().event(event)

    def _follow_window(self) -> None:
        # internalWinId, not winId: asking for the id makes a window, here in the middle of
        # Qt taking the old one down (0 then; the new one comes with its own event)
        window_id = int(self.internalWinId() or 0)
        if window_id == (self._window_id or 0):
            return
        if self._window_id is not None:  # gone without a word before: let go of it now
            self._release_window()
        if window_id:
            self._RenderWindow.SetWindowInfo(str(window_id))
            self._window_id = window_id
            self._watch_surface()
            self.update()  # drawn in the new window when Qt paints it

    def paintEvent(self, event):  # noqa: N802 - Qt's name
        """The window system asks for the picture again (shown, uncovered, resized)."""
        self.render()

    def closeEvent(self, event):  # noqa: N802 - Qt's name
        self.close()
        event.accept()

    def close(self) -> None:
        """Release VTK's window and GL resources (once)."""
        if self._closed:
            return
        self._closed = True
        with contextlib.suppress(AttributeError, RuntimeError):
            BasePlotter.close(self)
        with contextlib.suppress(AttributeError, RuntimeError):
            self._RenderWindow.Finalize()
        QWidget.close(self)  # hides it; its closeEvent finds it closed
