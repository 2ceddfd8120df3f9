"""The window's layout (issue 16, 3): at 1400 × 900 and 1920 × 1080 every dock, shown or as a
tab, fits with nothing cut; the View menu shows, hides and restores the docks; the layout is
kept between runs."""

from __future__ import annotations

import pytest
from qtpy.QtCore import QPoint, QRect, QSettings
from qtpy.QtWidgets import (QAbstractScrollArea, QApplication, QLabel, QSizePolicy, QTabBar,
                            QWidget)

from wksviewer.app.session import Parameters, Session

from .conftest import K, settle

pytestmark = pytest.mark.gui


def _inside_scroll_area(widget: QWidget, stop: QWidget) -> bool:
    """Whether ``widget`` lies inside a scroll area below ``stop`` (its content scrolls)."""
    parent = widget.parentWidget()
    while parent is not None and parent is not stop:
        if isinstance(parent, QAbstractScrollArea) and widget is not parent:
            viewport = parent.viewport()
            if viewport is not None and (widget is viewport or viewport.isAncestorOf(widget)):
                return True
        parent = parent.parentWidget()
    return False


def cut_widgets(window) -> list[str]:
    """Every widget on screen that gets less room than it needs, or lies outside the window:
    a label whose text does not fit (wrapped: its height; one line: its width), any widget
    smaller than its minimum size hint. Content of scroll areas scrolls and is not cut."""
    problems = []
    frame = window.rect()
    for widget in window.findChildren(QWidget):
        if not widget.isVisible() or widget.visibleRegion().isEmpty() or widget.isWindow():
            continue
        if _inside_scroll_area(widget, window) or isinstance(widget, QTabBar):
            continue
        if widget.objectName().startswith("qt_"):
            continue  # a Qt widget's own parts (a spin box's line edit): it sizes them
        name = f"{type(widget).__name__} {widget.objectName() or ''} in " \
               f"{_dock_of(widget)}".strip()
        place = QRect(widget.mapTo(window, QPoint(0, 0)), widget.size())
        if not frame.contains(place):
            problems.append(f"{name}: {place} outside the window {frame}")
            continue
        policy = widget.sizePolicy()
        need = widget.minimumSizeHint()
        if type(widget).__name__ == "SliderLabel":
            # superqt sizes a slider's number box to its text, without room for a frame
            text = widget.fontMetrics().horizontalAdvance(widget.text())
            if text > widget.width():
                problems.append(f"{name}: its number {widget.text()!r} needs {text} px, has "
                                f"{widget.width()}")
            continue
        if isinstance(widget, QLabel) and widget.text():
            if widget.wordWrap():
                height = widget.heightForWidth(widget.width())
                if height > widget.height() + 1:
                    problems.append(f"{name}: wrapped text needs {height} px, has "
                                    f"{widget.height()}: {widget.text()[:60]!r}")
                continue
            need = widget.sizeHint()
        if policy.horizontalPolicy() != QSizePolicy.Ignored and need.width() > widget.width() + 1:
            problems.append(f"{name}: needs {need.width()} px wide, has {widget.width()}")
        if policy.verticalPolicy() != QSizePolicy.Ignored and need.height() > widget.height() + 1:
            problems.append(f"{name}: needs {need.height()} px high, has {widget.height()}")
    return problems


def _dock_of(widget) -> str:
    while widget is not None and not hasattr(widget, "host"):
        widget = widget.parentWidget()
    return widget.objectName() if widget is not None else "the window"


@pytest.fixture
def full_window(make_window, shapes, qtbot):
    """Every dock of the app (DOCKS), with a sphere and an ellipsoid and their spectra."""
    def make(size, settings=None):
        window = make_window(session=Session(Parameters(n_eigenpairs=K)))
        window.resize(*size)
        meshes, spectra = shapes
        for slot, mesh in enumerate(meshes):
            window.session.set_mesh(slot, mesh, None)
            window.session.set_spectrum(slot, spectra[slot])
        qtbot.waitUntil(lambda: getattr(window, "docks_arranged", False), timeout=5000)
        window.session.set_pick(0, 7)
        settle(qtbot, window, 100)
        return window

    return make


@pytest.mark.parametrize("size", [(1400, 900), (1920, 1080)])
def test_nothing_is_cut_at_the_usual_window_sizes(full_window, qtbot, size):
    window = full_window(size)
    assert (window.width(), window.height()) == size  # no dock pushed the window bigger
    # the viewports keep most of the room
    assert window.viewports.width() > 0.6 * size[0] and window.viewports.height() > 0.45 * size[1]
    shown = [d for d in window.docks if not d.visibleRegion().isEmpty()]
    assert {d.objectName() for d in shown} >= {"steer", "pick", "teaching-signature"}
    problems = cut_widgets(window)
    # every tab, brought to the front in turn
    for dock in window.docks:
        dock.raise_()
        qtbot.waitUntil(lambda: not dock.visibleRegion().isEmpty(), timeout=3000)
        settle(qtbot, window, 30)
        problems += [f"(tab {dock.objectName()}) {p}" for p in cut_widgets(window)]
    assert not problems, "\n".join(sorted(set(problems)))


SMALL_SCREEN_CHILD = """
import os, sys, tempfile
from qtpy.QtCore import QSettings, QTimer
from wksviewer.app.main import make_app
app = make_app()
from wksviewer.app.window import MainWindow
settings = QSettings(os.path.join(tempfile.mkdtemp(), "s.ini"), QSettings.IniFormat)
window = MainWindow(settings=settings)
window.show()
def report():
    print(window.width(), window.height(), flush=True)
    app.quit()
def done():
    if window.docks_arranged:
        timer.stop()
        QTimer.singleShot(1500, report)  # the layout's requests after the arrangement too
timer = QTimer(); timer.timeout.connect(done); timer.start(100)
QTimer.singleShot(60000, app.quit)
app.exec()
"""


def test_on_a_1024_by_768_screen_the_window_fits_it(tmp_path):
    # the window is made at the screen's size, and the right column's width then pushed it to
    # 1066 px: 42 px of Steer, Copy and the docks' buttons were off screen (stranger G11). A
    # screen of that size is a display of its own: a child process on its own Xvfb
    import os
    import shutil
    import subprocess
    import sys

    if shutil.which("xvfb-run") is None:
        pytest.skip("xvfb-run is not installed")
    from pathlib import Path

    root = str(Path(__file__).resolve().parents[2])  # this checkout's wksviewer
    environment = dict(os.environ, XDG_CONFIG_HOME=str(tmp_path),
                       PYTHONPATH=os.pathsep.join([root, os.environ.get("PYTHONPATH", "")]))
    environment.pop("DISPLAY", None)
    run = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 1024x768x24", sys.executable, "-c",
                          SMALL_SCREEN_CHILD], capture_output=True, text=True, timeout=120,
                         env=environment, cwd=tmp_path)
    width, height = map(int, run.stdout.split()[-2:])
    assert width <= 1024 and height <= 768, run.stderr[-2000:]


def test_the_layout_is_kept_between_runs_and_restored_from_the_view_menu(make_window, qtbot,
                                                                         tmp_path):
    settings_path = str(tmp_path / "kept.ini")
    first = make_window(settings=QSettings(settings_path, QSettings.IniFormat))
    qtbot.waitUntil(lambda: getattr(first, "docks_arranged", False), timeout=5000)
    match, fields = first.dock("match"), first.dock("teaching-fields")
    match.setFloating(True)
    fields.close()  # hidden (View lists it to show again)
    qtbot.wait(50)
    first.close()
    assert not match.isVisible()  # a floating dock goes with its window (stranger N3)

    second = make_window(settings=QSettings(settings_path, QSettings.IniFormat))
    qtbot.waitUntil(lambda: getattr(second, "docks_arranged", False), timeout=5000)
    qtbot.wait(50)
    assert second.dock("match").isFloating()
    assert second.dock("teaching-fields").isHidden()
    toggles = {a.text(): a for a in second.view_menu.actions()}
    assert not toggles["Fields"].isChecked() and toggles["Match"].isChecked()
    assert "Restore default layout" in [a.text().replace("&", "") for a in
                                        second.view_menu.actions()]
    second.restore_layout_action.trigger()
    qtbot.wait(50)
    assert not second.dock("match").isFloating()
    assert not second.dock("teaching-fields").isHidden()
    assert toggles["Fields"].isChecked()
    # as a tab again: Pick in front of its group, the Signature in front of the bottom row
    assert second.dock("match") in second.tabifiedDockWidgets(second.dock("pick"))
    assert not second.dock("pick").visibleRegion().isEmpty()
    assert not second.dock("teaching-signature").visibleRegion().isEmpty()
    QApplication.processEvents()


def test_at_the_windows_smallest_the_main_view_keeps_room(make_window, qtbot):
    """The docks give way first: at its minimum size the main view was a 28 px strip under
    docks that kept their height (stranger N6)."""
    window = make_window()
    qtbot.waitUntil(lambda: getattr(window, "docks_arranged", False), timeout=5000)
    window.resize(window.minimumSizeHint())
    qtbot.wait(100)
    assert window.viewports.height() >= 200 and window.viewports.width() >= 320
