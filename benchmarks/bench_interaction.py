"""What a user waits for: each action timed from the input event to the presented frame, on
the real window (under Xvfb, Mesa llvmpipe), with the stages in between (issue 13).

Per action and mesh pair it prints: the session update (ms), the renders it caused — counted
per viewport of the main view (A, B) and of the Fields dock's view — and their time, the
matplotlib redraws (count, time), and event → last frame presented: the end of the last turn of
the event loop that painted a widget of the window (Qt hands the window's changed parts to the
display in that turn) or rendered a view (a view with a native window of its own is on screen
when VTK has swapped its buffers). Actions:

* ``pick``: a left click (VTK press + release at a vertex of A) → both meshes recolored,
  lines, docks;
* ``sigma`` / ``band``: a drag of the σ/δ slider (of the band's upper handle) for
  ``--drag-seconds`` with a value every 16 ms: updates drawn per second, and whether the last
  value is the one on screen; the σ drag is repeated with the session's cache of descriptors
  computed before holding only the newest set ("sigma uncached": every step computes);
* ``kind``: descriptor WKS → HKS → WKS;
* ``rotate``: a rotation drag on B's viewport, frame times idle and while a spectrum computes.

``wksviewer`` alone (the demo) from process start to its first click answered is
``bench_first_click.py``.

Run it on the machine's display (Xvfb at 1600×1000), once for the tree it lives in or for
several trees (``--trees /work/base,.``: each in its own process, the same run)::

    xvfb-run -s "-screen 0 1600x1000x24" python benchmarks/bench_interaction.py \
        --trees /work/base,. --sizes 10k,50k,160k+40k

Spectra are computed once per tree into ``--cache`` (``--prepare`` only computes them, run it
under ``/work/plan/heavy``) and read from there when timing. The meshes come from
:mod:`wksviewer.core.shapes`: a wavy torus in two poses (10k, 50k; vertex i of A is vertex i of
B) and a 164k icosphere beside a 40k bent wavy torus. For a before/after table, check the
commit before the change out in a detached worktree and name both trees.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
WINDOW_SIZE = (1600, 1000)
STEP_MS = 16


# ====================================================================== the measuring process

def _meshes(size: str):
    """The pair of a size, made in code by the measured tree's core.shapes: a wavy torus in two
    poses (vertex i of A is vertex i of B), or a 164k icosphere beside a 40k bent wavy torus."""
    from wksviewer.core.shapes import icosphere, wavy_torus

    if size == "160k+40k":
        return [icosphere(7, name="icosphere-164k"), wavy_torus(40000, bend=0.4)]
    n = int(size.rstrip("k")) * 1000
    return [wavy_torus(n), wavy_torus(n, bend=0.4)]


class Probe:
    """Counts and times every render of every render window and every matplotlib draw in the
    window, without touching the app's code."""

    def __init__(self, window):
        from matplotlib.backends.backend_qtagg import FigureCanvasQTAgg

        from wksviewer.app.scene.viewer import Viewports

        self.events = []  # (kind, name, start, end)
        self._open = {}
        self.views = []
        for view in window.findChildren(Viewports):
            name = "main" if view is window.viewports else "fields"
            self.views.append((name, view))
            render_window = view.ren_win
            render_window.AddObserver("StartEvent", lambda *_, n=name: self._start(("win", n)))
            render_window.AddObserver("EndEvent", lambda *_, n=name: self._end(("win", n)))
            # a view in a window of its own (a native child window) is on screen when its
            # render has swapped buffers; one drawn into a framebuffer object (a
            # QOpenGLWidget) is on screen when Qt composes the window, a paint below
            render_window.AddObserver("EndEvent", lambda *_: setattr(self, "painting", True))
            for index, renderer in enumerate(view.renderers[:2]):
                key = ("vp", f"{name}-{'AB'[index]}")
                renderer.AddObserver("StartEvent", lambda *_, k=key: self._start(k))
                renderer.AddObserver("EndEvent", lambda *_, k=key: self._end(k))
        for canvas in window.findChildren(FigureCanvasQTAgg):
            owner = canvas.parent()
            while owner is not None and not owner.objectName():
                owner = owner.parent()
            name = owner.objectName() if owner is not None else "plot"
            # a full draw, or (where the figure keeps a background) a blit of its curves
            for method in ("draw", "blit"):
                original = getattr(canvas, method)

                def timed(*a, original=original, key=("plot", name), **k):
                    self._start(key)
                    try:
                        return original(*a, **k)
                    finally:
                        self._end(key)

                setattr(canvas, method, timed)
        self.values = []  # (time, value) of what each main render showed
        # a resized view renders again (a dock that changed its size moved the layout)
        from qtpy.QtCore import QEvent, QObject

        probe = self

        class Resizes(QObject):
            def eventFilter(self, watched, event):  # noqa: N802 - Qt's name
                if event.type() == QEvent.Resize:
                    now = time.perf_counter()
                    probe.events.append(("resize", "main", now, now))
                return False

        self._resizes = Resizes()
        window.viewports.installEventFilter(self._resizes)
        # a paint of any widget of the window (a view, a plot, a dock's text): the turn of
        # the event loop that painted it ends with the window composed and handed to the
        # display (a frame presented). Not a line edit's: its cursor blinks on its own.
        from qtpy.QtWidgets import QLineEdit

        self.painting = False

        class Paints(QObject):
            def eventFilter(self, watched, event):  # noqa: N802 - Qt's name
                if event.type() == QEvent.Paint and not isinstance(watched, QLineEdit) \
                        and getattr(watched, "window", lambda: None)() is window:
                    probe.painting = True
                return False

        self._paints = Paints()
        from qtpy.QtWidgets import QApplication

        QApplication.instance().installEventFilter(self._paints)
        # when the session's new descriptors and distances are there (maybe from a thread)
        for signal in ("descriptors_changed", "distances_changed"):
            getattr(window.session, signal).connect(
                lambda *_, n=signal: self._mark(n.split("_")[0]))

    def _mark(self, name):
        now = time.perf_counter()
        self.events.append(("session", name, now, now))

    def _start(self, key):
        self._open[key] = time.perf_counter()

    def _end(self, key):
        start = self._open.pop(key, None)
        if start is not None:
            self.events.append((key[0], key[1], start, time.perf_counter()))

    def process_events(self, app) -> None:
        """One turn of the event loop; if it painted a view or a plot, a "present" event
        that ends when the turn does."""
        self.painting = False
        start = time.perf_counter()
        app.processEvents()
        if self.painting:
            self.events.append(("present", "window", start, time.perf_counter()))
            self.painting = False

    def since(self, t0):
        return [e for e in self.events if e[2] >= t0]


def _steer(window, name):
    widget = getattr(window, name, None)
    if widget is None:
        widget = getattr(window.dock("steer"), name)
    return widget


def _busy(window) -> bool:
    """Work the window still owes the screen: descriptors computing in a thread."""
    return bool(getattr(window.session, "descriptors_pending", False))


def _settle(app, probe, quiet_ms=400, limit_s=30.0, window=None):
    """Run the event loop until nothing has rendered or drawn for ``quiet_ms`` since the window
    last owed something (descriptors computing in a thread); returns the time the last render
    or draw ended."""
    start = time.perf_counter()
    owed = start
    while True:
        probe.process_events(app)
        time.sleep(0.002)
        now = time.perf_counter()
        if window is not None and _busy(window):
            owed = now  # what it computes will be drawn after this
        last = max([e[3] for e in probe.since(start)] + [start])
        if now - max(last, owed) > quiet_ms / 1000 or now - start > limit_s:
            return last


def _stage_row(probe, t0, t_session, t_last):
    events = probe.since(t0)
    renders = {}
    for kind, name, start, end in events:
        if kind == "vp":
            renders[name] = renders.get(name, 0) + 1
    windows = [e for e in events if e[0] == "win"]
    plots = [e for e in events if e[0] == "plot"]
    marks = {name: 1e3 * (end - t0) for kind, name, _, end in events if kind == "session"}
    return {
        "session_ms": None if t_session is None else 1e3 * (t_session - t0),
        "descriptors_at_ms": marks.get("descriptors"),
        "distances_at_ms": marks.get("distances"),
        "renders": renders,
        "render_ms": 1e3 * sum(e[3] - e[2] for e in windows),
        "window_renders": {n: sum(1 for e in windows if e[1] == n) for n in ("main", "fields")},
        "plot_draws": len(plots),
        "plot_ms": 1e3 * sum(e[3] - e[2] for e in plots),
        "view_resizes": sum(1 for e in events if e[0] == "resize"),
        "total_ms": 1e3 * (t_last - t0),
    }


def _timed_session(session, name, box):
    method = getattr(session, name)

    def wrapped(*args, **kwargs):
        try:
            return method(*args, **kwargs)
        finally:
            box.append(time.perf_counter())

    setattr(session, name, wrapped)


def _click(window, slot, vertex):
    renderer = window.scene.renderers[slot]
    xyz = window.session.slots[slot].mesh.vertices[vertex]
    renderer.SetWorldPoint(float(xyz[0]), float(xyz[1]), float(xyz[2]), 1.0)
    renderer.WorldToDisplay()
    x, y, _ = renderer.GetDisplayPoint()
    interactor = window.viewports.iren.interactor
    interactor.SetEventInformation(int(round(x)), int(round(y)), 0, 0, "\0", 0)
    interactor.InvokeEvent("LeftButtonPressEvent")
    interactor.SetEventInformation(int(round(x)), int(round(y)), 0, 0, "\0", 0)
    interactor.InvokeEvent("LeftButtonReleaseEvent")


def _kernels_loaded(window) -> None:
    """Wait for the distance kernels (numba), which the window loads in a thread a second
    after the first distances (numpy computes them until then): the timed picks are those of
    a window that has them, not one that is importing numba (the GIL held for half a second,
    once per run of the app; the first click is ``bench_first_click.py``'s)."""
    load = getattr(window, "_load_kernels", None)
    if load is not None:
        load()
        loader = getattr(window, "kernels_loader", None)
        if loader is not None:
            loader.join()


def _facing_vertices(window, slot, count):
    import numpy as np

    mesh = window.session.slots[slot].mesh
    renderer = window.scene.renderers[slot]
    camera = np.array(renderer.GetActiveCamera().GetPosition())
    direction = camera - mesh.vertices.mean(axis=0)
    direction /= np.linalg.norm(direction)
    # vertices nearest the camera near the middle of the mesh's silhouette: visible ones
    depth = mesh.vertices @ direction
    front = np.argsort(-depth)[: max(count * 20, 200)]
    rng = np.random.default_rng(0)
    return [int(v) for v in rng.choice(front, size=count, replace=False)]


def _drag(app, probe, window, slider, values, attribute):
    """Drag ``slider`` through ``values`` (one every STEP_MS), then release; returns
    (updates drawn per second, last value drawn == last value, stage row of the release)."""
    inner = getattr(slider, "_slider", slider)
    drawn = []
    session = window.session

    def record(*_):
        drawn.append((time.perf_counter(), _value(session, attribute)))

    window.viewports.ren_win.AddObserver("EndEvent", record)
    inner.setSliderDown(True)
    t0 = time.perf_counter()
    for i, value in enumerate(values):
        target = t0 + i * STEP_MS / 1000
        while time.perf_counter() < target:
            app.processEvents()
            time.sleep(0.001)
        slider.setValue(value)
    t_release = time.perf_counter()
    inner.setSliderDown(False)
    t_last = _settle(app, probe, window=window)
    during = [v for t, v in drawn if t0 <= t <= t_release]
    changes = sum(1 for a, b in zip([None] + during, during) if a != b)
    final = _value(session, attribute)
    expected = values[-1] if attribute != "band" else values[-1][1]
    shown_last = drawn[-1][1] if drawn else None
    return {"updates_per_s": changes / max(t_release - t0, 1e-9),
            "last_drawn_is_last": _same(shown_last, expected) and _same(final, expected),
            "release_to_frame_ms": 1e3 * (t_last - t_release),
            "drag_s": t_release - t0}


def _sweep(low: int, high: int, steps: int, last: int) -> list:
    """An integer slider dragged back and forth between ``low`` and ``high``, one step per
    event: a new value every event, more than any machine draws, so the updates drawn per
    second measure the app, not the drag (a slow sine over the range gave ten new values a
    second, the figure's ceiling). The last value is ``last``."""
    period = 2 * (high - low)
    values = [low + min(i % period, period - i % period) for i in range(steps)]
    values[-1] = last
    return values


def _value(session, attribute):
    """The value on screen: the band the distances were summed over, the σ/δ of the
    descriptors they came from (which may lag the slider while they are recomputed)."""
    if attribute == "band":
        p = session.parameters
        return None if p.band is None else round(float(p.band[1]), 6)
    grid = getattr(session.descriptors, "grid", None)
    return getattr(grid, "sigma_steps", getattr(grid, "variance", None))


def _same(a, b):
    if a is None or b is None:
        return False
    return abs(float(a) - float(b)) < 1e-6 * max(1.0, abs(float(b)))


def _rotation_frames(app, probe, window, steps=30, radius=60):
    """Drag-rotate on B's viewport; returns the median event → frame time (ms)."""
    import math

    interactor = window.viewports.iren.interactor
    width, height = window.viewports.ren_win.GetSize()
    cx, cy = int(width * 0.75), height // 2
    interactor.SetEventInformation(cx, cy, 0, 0, "\0", 0)
    interactor.InvokeEvent("LeftButtonPressEvent")
    times = []
    for i in range(1, steps + 1):
        x = int(cx + radius * math.cos(i / steps * math.pi))
        y = int(cy + radius * math.sin(i / steps * math.pi))
        t0 = time.perf_counter()
        interactor.SetEventInformation(x, y, 0, 0, "\0", 0)
        interactor.InvokeEvent("MouseMoveEvent")
        app.processEvents()
        ends = [e[3] for e in probe.since(t0) if e[0] == "win" and e[1] == "main"]
        times.append(1e3 * ((ends[-1] if ends else time.perf_counter()) - t0))
    interactor.SetEventInformation(x, y, 0, 0, "\0", 0)
    interactor.InvokeEvent("LeftButtonReleaseEvent")
    _settle(app, probe, quiet_ms=200)
    return statistics.median(times), max(times)


def _clipped_fraction(window):
    """Share of A's vertices in front of the camera that fall outside its clipping range."""
    import numpy as np

    renderer = window.scene.renderers[0]
    camera = renderer.GetActiveCamera()
    near, far = camera.GetClippingRange()
    position = np.array(camera.GetPosition())
    direction = np.array(camera.GetDirectionOfProjection())
    depth = (window.session.slots[0].mesh.vertices - position) @ direction
    front = depth > 0
    return float(np.mean((depth[front] < near) | (depth[front] > far)))


def measure(args) -> dict:
    import numpy as np
    from qtpy.QtCore import QSettings
    from qtpy.QtWidgets import QApplication

    from wksviewer.core import compute_spectrum

    app = QApplication.instance() or QApplication(sys.argv[:1])
    from wksviewer.app.window import MainWindow

    results = {"tree": str(Path(args.root).resolve()), "sizes": {}}
    for size in args.sizes.split(","):
        meshes = _meshes(size)
        spectra = [compute_spectrum(m, args.eigenpairs, cache=args.cache) for m in meshes]
        if args.prepare:
            continue
        settings = QSettings(str(Path(tempfile.mkdtemp()) / "s.ini"), QSettings.IniFormat)
        window = MainWindow(settings=settings)
        window.resize(*WINDOW_SIZE)
        window.move(0, 0)
        window.show()
        for _ in range(30):
            app.processEvents()
            time.sleep(0.01)
        session = window.session
        for slot, mesh in enumerate(meshes):
            session.set_mesh(slot, mesh, None)
        for slot, spectrum in enumerate(spectra):
            session.set_spectrum(slot, spectrum)
        window.scene.reset_view()
        probe = Probe(window)
        _settle(app, probe, window=window)
        row = {}
        # ---- pick
        if "pick" in args.actions:
            box = []
            _timed_session(session, "set_pick", box)
            picks = []
            for i, vertex in enumerate(_facing_vertices(window, 0, args.repeat)):
                box.clear()
                t0 = time.perf_counter()
                _click(window, 0, vertex)
                t_last = _settle(app, probe, window=window)
                picks.append(_stage_row(probe, t0, box[0] if box else None, t_last))
                if i == 0:
                    _kernels_loaded(window)
            row["pick"] = picks
        # ---- a σ drag and a band drag
        if "sigma" in args.actions:
            slider = _steer(window, "sigma_slider")
            steps = int(args.drag_seconds * 1000 / STEP_MS)
            values = _sweep(2, 16, steps, last=9)
            row["sigma"] = _drag(app, probe, window, slider, values, "sigma")
            # the same drag again with the session's cache of descriptors computed before
            # (where the tree has one) holding only the newest set: every step computes
            import wksviewer.app.session as session_module

            if hasattr(session_module, "DESCRIPTOR_CACHE_BYTES"):
                kept = session_module.DESCRIPTOR_CACHE_BYTES
                session_module.DESCRIPTOR_CACHE_BYTES = 0
                session._descriptor_cache.clear()
                slider.setValue(7)
                _settle(app, probe, window=window)
                row["sigma uncached"] = _drag(app, probe, window, slider, values, "sigma")
                session_module.DESCRIPTOR_CACHE_BYTES = kept
        if "band" in args.actions:
            slider = _steer(window, "band_slider")
            axis = session.descriptors.axis
            low, high = float(axis[0]), float(axis[-1])
            steps = int(args.drag_seconds * 1000 / STEP_MS)
            tops = high - (high - low) * 0.5 * (1 - np.cos(np.linspace(0, 3 * np.pi, steps))) / 2
            values = [(low, float(t)) for t in tops]
            values[-1] = (low, float(axis[int(0.7 * (len(axis) - 1))]))
            row["band"] = _drag(app, probe, window, slider, values, "band")
            slider.setValue((low, high))
            _settle(app, probe, window=window)
        # ---- descriptor switch
        if "kind" in args.actions:
            session.set_pick(0, _facing_vertices(window, 0, 1)[0])
            _settle(app, probe, window=window)
            box_widget = _steer(window, "kind_box")
            switches = []
            for index in (1, 0):
                box = []
                t0 = time.perf_counter()
                box_widget.setCurrentIndex(index)
                t_session = time.perf_counter()
                t_last = _settle(app, probe, window=window)
                switches.append(_stage_row(probe, t0, t_session, t_last))
                switches[-1]["problem"] = getattr(session, "descriptors_problem", None)
                switches[-1]["kind"] = session.parameters.kind
                switches[-1]["wall_ms"] = 1e3 * (time.perf_counter() - t0)
            row["kind"] = switches
        # ---- rotation: idle, then while a spectrum computes
        if "rotate" in args.actions:
            idle = _rotation_frames(app, probe, window)
            row["clipped_after_rotation"] = _clipped_fraction(window)
            # a spectrum the cache does not hold: one more eigenpair than we have
            session.set_parameters(n_eigenpairs=args.eigenpairs + 20)
            # until the solver process runs, and a little more (it has started computing),
            # but not so long that a small mesh's spectrum is done before the rotation
            for _ in range(300):
                app.processEvents()
                time.sleep(0.01)
                if any(j.running for j in window.jobs):
                    break
            for _ in range(50):
                app.processEvents()
                time.sleep(0.01)
            running = any(j.running for j in window.jobs)
            busy = _rotation_frames(app, probe, window)
            running = running and any(j.running for j in window.jobs)  # throughout
            window.cancel_jobs()
            row["rotate"] = {"idle_median_ms": idle[0], "idle_max_ms": idle[1],
                             "busy_median_ms": busy[0], "busy_max_ms": busy[1],
                             "spectrum_running": running}
            for _ in range(100):
                app.processEvents()
                time.sleep(0.01)
        row["vertices"] = [m.n_vertices for m in meshes]
        results["sizes"][size] = row
        window.close()
        for _ in range(20):
            app.processEvents()
        window.deleteLater()
        app.processEvents()
    results["load_average"] = os.getloadavg()
    return results


# ====================================================================== the driver

def _fmt(x, digits=0):
    return "—" if x is None else f"{x:.{digits}f}"


def report(all_results) -> None:
    for result in all_results:
        print(f"\n### {result['tree']}  (load average after: "
              + " ".join(f"{v:.1f}" for v in result["load_average"]) + ")")
        print("| size | action | session call ms | descriptors / distances in at ms | renders "
              "(main A/B, fields A/B) | render ms | plot draws / ms | view resized | "
              "event → frame ms |")
        print("|---|---|---|---|---|---|---|---|---|")
        for size, row in result["sizes"].items():
            for action in ("pick", "kind"):
                for i, stage in enumerate(row.get(action, [])):
                    if action == "pick" and i == 0:
                        continue  # the first pick also builds caches: shown by the others
                    r = stage["renders"]
                    counts = "/".join(str(r.get(k, 0)) for k in ("main-A", "main-B", "fields-A",
                                                                  "fields-B"))
                    label = action if action == "pick" else ("WKS→HKS" if i == 0 else "HKS→WKS")
                    print(f"| {size} | {label} | {_fmt(stage['session_ms'], 1)} | "
                          f"{_fmt(stage.get('descriptors_at_ms'))} / "
                          f"{_fmt(stage.get('distances_at_ms'))} | {counts} | "
                          f"{_fmt(stage['render_ms'])} | {stage['plot_draws']} / "
                          f"{_fmt(stage['plot_ms'])} | {stage.get('view_resizes', 0)} | "
                          f"{_fmt(stage['total_ms'])} |")
            for action in ("sigma", "sigma uncached", "band"):
                if action in row:
                    d = row[action]
                    print(f"| {size} | {action} drag | | | | | | | {d['updates_per_s']:.1f} updates/s, "
                          f"release → frame {d['release_to_frame_ms']:.0f} ms, last value "
                          f"{'drawn' if d['last_drawn_is_last'] else 'NOT drawn'} |")
            if "rotate" in row:
                d = row["rotate"]
                print(f"| {size} | rotate | | | | | | | frame {d['idle_median_ms']:.0f} ms idle "
                      f"(max {d['idle_max_ms']:.0f}), {d['busy_median_ms']:.0f} ms while a "
                      f"spectrum computes (max {d['busy_max_ms']:.0f}; running: "
                      f"{d['spectrum_running']}); A clipped after rotating B: "
                      f"{100 * row['clipped_after_rotation']:.1f} % |")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trees", default=str(HERE.parent),
                        help="comma-separated checkouts to measure, each in its own process")
    parser.add_argument("--sizes", default="10k,50k,160k+40k")
    parser.add_argument("--actions", default="pick,sigma,band,kind,rotate")
    parser.add_argument("--repeat", type=int, default=6, help="picks per size")
    parser.add_argument("--drag-seconds", type=float, default=3.0)
    parser.add_argument("--eigenpairs", type=int, default=300)
    parser.add_argument("--cache", default=os.path.join(tempfile.gettempdir(),
                                                        "wksviewer-bench-interaction"))
    parser.add_argument("--prepare", action="store_true", help="only compute the spectra")
    parser.add_argument("--root", help=argparse.SUPPRESS)
    parser.add_argument("--json", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.root:  # the measuring process of one tree
        sys.path.insert(0, args.root)
        result = measure(args)
        Path(args.json).write_text(json.dumps(result))
        return 0
    results = []
    for tree in args.trees.split(","):
        out = tempfile.mktemp(suffix=".json")
        command = [sys.executable, __file__, "--root", str(Path(tree).resolve()), "--json", out]
        for name in ("sizes", "actions", "repeat", "drag_seconds", "eigenpairs", "cache"):
            command += [f"--{name.replace('_', '-')}", str(getattr(args, name))]
        command += ["--prepare"] if args.prepare else []
        print(f"measuring {tree} …", file=sys.stderr, flush=True)
        # the window's own spectrum jobs (the rotation while one computes) find an empty cache
        env = dict(os.environ, WKSVIEWER_CACHE_DIR=tempfile.mkdtemp(prefix="bench-app-cache-"))
        subprocess.run(command, check=True, cwd=str(Path(tree).resolve()), env=env)
        if not args.prepare:
            results.append(json.loads(Path(out).read_text()))
    report(results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
