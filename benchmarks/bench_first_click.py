"""The first impression (issue 13): ``wksviewer`` alone, from process start to the demo's first
click answered, on a fresh install (every cache empty) and again (the caches it filled).

Each run is a new process of the measured tree (``python -m wksviewer`` as a user starts it,
behind a small driver that watches and clicks) with its own empty spectrum cache
(``WKSVIEWER_CACHE_DIR``), numba cache (``NUMBA_CACHE_DIR``), settings (``XDG_CONFIG_HOME``)
and matplotlib's font cache (``MPLCONFIGDIR``): "fresh" is the first run on those, "warm" the
second. The project's byte code is removed before a fresh run and written by it, as on a
fresh editable install (the README's; the measured process runs without
``PYTHONDONTWRITEBYTECODE``, which this workplace sets and a stock Python does not: the
wksviewer modules, compiled at every start, cost 0.2-0.3 s of each). Other packages keep
theirs (pip compiled them). It prints, per tree and run, seconds since the process
started at which

* imports: the window's code is imported (``wksviewer.app.window.MainWindow`` exists);
* window shown: the main window is first painted;
* first frame: the main view has rendered with both demo meshes in it;
* spectra ready: both slots hold their spectrum;
* descriptors ready: the pair's descriptors are in the session;
* pick answered: a click on A (a VTK press + release at the vertex nearest A's camera, made as
  soon as the descriptors are in — a user who clicks at once) has its distances on both meshes
  and the main view has rendered them.

Run under Xvfb, before and after in the same run, on a quiet machine::

    /work/plan/quiet xvfb-run -a -s "-screen 0 1600x1000x24" \\
        python benchmarks/bench_first_click.py --trees /tmp/before,. --repeat 2
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
STAGES = ("imports", "window shown", "first frame", "spectra ready", "descriptors ready",
          "pick answered")

# The driver runs as the measured process's __main__ (the solver child is spawned, so the app
# starts only under the guard). It records with time.monotonic() against the process's start
# (from /proc/self/stat), writes one JSON line to BENCH_OUT and leaves with os._exit, so a
# thread or child the app leaves behind cannot hold the measurement.
DRIVER = r'''
import json, os, sys, threading, time

def _process_start():
    ticks = os.sysconf("SC_CLK_TCK")
    stat = open("/proc/self/stat").read().rsplit(")", 1)[1].split()
    uptime = float(open("/proc/uptime").read().split()[0])
    return time.monotonic() - (uptime - int(stat[19]) / ticks)

T0 = _process_start()
STAMPS = {}

def stamp(name):
    STAMPS.setdefault(name, time.monotonic() - T0)

def finish(error=None):
    out = {"stamps": STAMPS}
    if error:
        out["error"] = error
    with open(os.environ["BENCH_OUT"], "w") as f:
        f.write(json.dumps(out))
    os._exit(0)

def watch_imports():
    # the window's module is imported once its class exists (polled: no hook in the tree)
    while "imports" not in STAMPS:
        module = sys.modules.get("wksviewer.app.window")
        if module is not None and hasattr(module, "MainWindow"):
            stamp("imports")
        time.sleep(0.002)
        if time.monotonic() - T0 > 600:
            return

if __name__ == "__main__":
    sys.path.insert(0, os.getcwd())
    threading.Thread(target=watch_imports, daemon=True).start()
    from qtpy.QtCore import QEvent, QObject, QTimer
    from qtpy.QtWidgets import QApplication

    app = QApplication(sys.argv[:1])  # the tree's make_app() takes this one

    class Painted(QObject):
        def eventFilter(self, watched, event):  # noqa: N802 - Qt's name
            if event.type() == QEvent.Paint and "window shown" not in STAMPS:
                window = watched.window() if hasattr(watched, "window") else None
                if window is not None and hasattr(window, "session"):
                    stamp("window shown")
            return False

    painted = Painted()
    app.installEventFilter(painted)
    state = {"renders": [], "tries": 0}

    def window():
        for w in app.topLevelWidgets():
            if hasattr(w, "session") and w.isVisible():
                return w
        return None

    def on_render(*_):
        w = state["window"]
        if all(s.mesh is not None for s in w.session.slots):
            stamp("first frame")
        state["renders"].append(time.monotonic() - T0)

    def click(w):
        import numpy as np
        renderer = w.scene.renderers[0]
        mesh = w.session.slots[0].mesh
        camera = np.array(renderer.GetActiveCamera().GetPosition())
        order = np.argsort(np.linalg.norm(mesh.vertices - camera, axis=1))
        xyz = mesh.vertices[order[state["tries"] * 37]]
        renderer.SetWorldPoint(*map(float, xyz), 1.0)
        renderer.WorldToDisplay()
        x, y, _ = renderer.GetDisplayPoint()
        interactor = w.viewports.iren.interactor
        state["clicked"] = time.monotonic() - T0
        for event in ("LeftButtonPressEvent", "LeftButtonReleaseEvent"):
            interactor.SetEventInformation(int(round(x)), int(round(y)), 0, 0, "\0", 0)
            interactor.InvokeEvent(event)

    def poll():
        now = time.monotonic() - T0
        if now > float(os.environ.get("BENCH_LIMIT", "300")):
            finish(f"gave up after {now:.0f} s: {sorted(STAMPS)}")
        w = state.get("window") or window()
        if w is not None and "window" not in state:
            state["window"] = w
            w.session.distances_changed.connect(
                lambda: state.__setitem__("distances_at", time.monotonic() - T0))
        if w is not None and "observed" not in state:
            viewports = getattr(w, "viewports", None)
            render_window = getattr(viewports, "ren_win", None)
            if render_window is not None:  # the viewports exist (the after tree makes them late)
                render_window.AddObserver("EndEvent", on_render)
                state["observed"] = True
        if w is not None:
            s = w.session
            if all(slot.spectrum is not None for slot in s.slots):
                stamp("spectra ready")
            if (s.descriptors is not None and "spectra ready" in STAMPS
                    and not getattr(s, "descriptors_pending", False)):
                stamp("descriptors ready")
            if "descriptors ready" in STAMPS and "observed" in state:
                if "clicked" not in state:
                    click(w)
                elif s.pick is None and now - state["clicked"] > 5:
                    state["tries"] += 1  # the click missed the surface: another vertex
                    if state["tries"] > 5:
                        finish("no click reached the surface")
                    click(w)
                elif (s.pick is not None and all(d is not None for d in s.distances)
                      and "distances_at" in state):
                    after = [t for t in state["renders"] if t >= state["distances_at"]]
                    if after:
                        STAMPS["pick answered"] = after[0]
                        STAMPS["click at"] = state["clicked"]
                        finish()
        QTimer.singleShot(5, poll)

    QTimer.singleShot(0, poll)
    from wksviewer.cli import main
    main([])
    finish("the app ended before the pick was answered")
'''


def run_once(tree: Path, caches: Path, limit: float) -> dict:
    """One process of ``tree`` with the caches in ``caches``; the stamps (s since its start)."""
    env = dict(os.environ,
               WKSVIEWER_CACHE_DIR=str(caches / "spectra"),
               NUMBA_CACHE_DIR=str(caches / "numba"),
               XDG_CONFIG_HOME=str(caches / "config"),
               XDG_CACHE_HOME=str(caches / "xdg-cache"),
               MPLCONFIGDIR=str(caches / "matplotlib"),
               BENCH_LIMIT=str(limit))
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    out = caches / "result.json"
    out.unlink(missing_ok=True)
    env["BENCH_OUT"] = str(out)
    driver = caches / "driver.py"
    driver.write_text(DRIVER)
    log = caches / "log.txt"
    with open(log, "w") as stream:
        process = subprocess.Popen([sys.executable, str(driver)], cwd=str(tree), env=env,
                                   stdout=stream, stderr=subprocess.STDOUT,
                                   start_new_session=True)
        try:
            process.wait(timeout=limit + 30)
        except subprocess.TimeoutExpired:
            pass
        finally:  # the process group: the app and any solver child it left
            try:
                os.killpg(process.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            process.wait()
    if not out.is_file():
        return {"error": "no result; log: " + log.read_text()[-600:]}
    result = json.loads(out.read_text())
    if "error" in result:
        result["error"] += "; log: " + log.read_text()[-400:]
    return result


def _forget_byte_code(tree: Path) -> None:
    """Remove the byte code of ``tree``'s package (ignored by git, written again on start)."""
    for path in (tree / "wksviewer").rglob("__pycache__/*.pyc"):
        path.unlink(missing_ok=True)


def measure(trees, repeat: int, limit: float) -> dict:
    """{tree: {"fresh": [stamps…], "warm": [stamps…]}}, the trees interleaved per repeat."""
    results = {str(t): {"fresh": [], "warm": []} for t in trees}
    for _ in range(repeat):
        for tree in trees:
            caches = Path(tempfile.mkdtemp(prefix="bench-first-"))
            try:
                _forget_byte_code(tree)
                for run in ("fresh", "warm"):
                    result = run_once(tree, caches, limit)
                    results[str(tree)][run].append(result)
                    print(f"{tree} {run}: {result}", file=sys.stderr, flush=True)
            finally:
                shutil.rmtree(caches, ignore_errors=True)
    return results


def _median(runs, stage):
    values = [r["stamps"][stage] for r in runs if "error" not in r and stage in r["stamps"]]
    return statistics.median(values) if values else None


def report(results, targets=(("fresh", 8.0), ("warm", 3.0))) -> None:
    trees = list(results)
    names = [Path(t).name or t for t in trees]
    print("\nseconds since process start (median of the runs; fresh = every cache empty, "
          "warm = the second run on them)\n")
    header = "| stage | " + " | ".join(f"{run}: {name}" for run, _ in targets for name in names)
    print(header + " |")
    print("|---|" + "---|" * (len(targets) * len(trees)))
    for stage in STAGES:
        cells = []
        for run, _ in targets:
            for tree in trees:
                value = _median(results[tree][run], stage)
                cells.append("—" if value is None else f"{value:.2f}")
        print(f"| {stage} | " + " | ".join(cells) + " |")
    for run, target in targets:
        for tree, name in zip(trees, names):
            runs = results[tree][run]
            answered = [r["stamps"]["pick answered"] for r in runs
                        if "error" not in r and "pick answered" in r["stamps"]]
            errors = [r["error"] for r in runs if "error" in r]
            verdict = "—" if not answered else ("✔" if max(answered) <= target else "✘")
            print(f"\n{name} {run}: pick answered at " + ", ".join(f"{a:.2f}" for a in answered)
                  + f" s (target ≤ {target:g} s) {verdict}"
                  + (f"; {len(errors)} failed: {errors[0][:300]}" if errors else ""))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trees", default=str(HERE.parent),
                        help="comma-separated checkouts to measure (each run its own process)")
    parser.add_argument("--repeat", type=int, default=1, help="fresh + warm pairs per tree")
    parser.add_argument("--limit", type=float, default=180.0,
                        help="seconds a run may take before it counts as failed")
    parser.add_argument("--json", help="also write the raw stamps here")
    args = parser.parse_args(argv)
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        print("bench_first_click: no display; run under xvfb-run", file=sys.stderr)
        return 2
    trees = [Path(t).resolve() for t in args.trees.split(",")]
    results = measure(trees, args.repeat, args.limit)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1))
    report(results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
