"""Speed of the viewer's compute paths, and how long the GUI event loop stalls during a spectrum.

Three figures (issue 4), each beside a baseline measured in the same run:

1. pick → new distances on both meshes and the k best matches (``Session.set_pick``), two
   50k-vertex meshes, N = 300 eigenpairs, M = 100 energies, k = 200 matches. Baseline: the
   core's float64 path (``Descriptors.distances`` on the float64 descriptors).
2. σ change → new descriptors and distances (``Session.set_parameters(variance=…)``).
   Baseline: ``compute_descriptors`` (float64, φ² recomputed), plus the same distances.
3. the longest gap between ticks of a 10 ms QTimer heartbeat while the spectra of two 50k
   meshes are computed the way the app computes them (a spawned process each). Baseline:
   one spectrum computed in a thread of the GUI process (what the subprocess replaces), on a
   smaller mesh by default (10k) to keep the run short; it stalls the loop all the same.

Rendering is excluded (this machine renders in software). Run::

    python benchmarks/bench_app.py [--vertices 50000] [--thread-baseline-vertices 10000]

The meshes are tori of a wavy cross-section, made here (no data files needed). The spectra
are computed without the cache. Prints the load average: the numbers are ratios measured in
the same run, noisy on a busy machine.
"""

from __future__ import annotations

import argparse
import itertools
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from wksviewer.core import compute_descriptors  # noqa: E402
from wksviewer.core.shapes import wavy_torus  # noqa: E402


def heartbeat_during(app, start_jobs, poll_done) -> tuple[float, float, int]:
    """Run the event loop with a 10 ms heartbeat until ``poll_done()``; returns
    (max gap ms, 99th percentile gap ms, ticks)."""
    from qtpy.QtCore import QTimer

    gaps = []
    last = [time.perf_counter()]

    def tick():
        now = time.perf_counter()
        gaps.append(now - last[0])
        last[0] = now
        if poll_done():
            app.quit()

    timer = QTimer()
    timer.setInterval(10)
    timer.timeout.connect(tick)
    start_jobs()
    last[0] = time.perf_counter()
    timer.start()
    app.exec()
    timer.stop()
    gaps = np.array(gaps) * 1e3
    return float(gaps.max()), float(np.percentile(gaps, 99)), int(gaps.size)


def time_it(fn, repeat: int) -> tuple[float, float]:
    """Median wall time and median CPU time (all threads of this process) of ``fn()``, in ms,
    after one warm-up call. On a busy machine the wall time waits for a core; the CPU time
    is the work itself (for a parallel kernel, summed over its threads)."""
    fn()
    walls, cpus = [], []
    for _ in range(repeat):
        c = time.process_time()
        t = time.perf_counter()
        fn()
        walls.append(time.perf_counter() - t)
        cpus.append(time.process_time() - c)
    return 1e3 * statistics.median(walls), 1e3 * statistics.median(cpus)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--vertices", type=int, default=50000)
    parser.add_argument("--eigenpairs", type=int, default=300)
    parser.add_argument("--matches", type=int, default=200)
    parser.add_argument("--repeat", type=int, default=25)
    parser.add_argument("--thread-baseline-vertices", type=int, default=10000,
                        help="mesh size for the baseline spectrum computed in a thread "
                        "(0 skips it; smaller than --vertices to keep the run short)")
    args = parser.parse_args(argv)

    from qtpy.QtWidgets import QApplication

    from wksviewer.app.session import Session
    from wksviewer.app.workers import ThreadJob, spectrum_job
    from wksviewer.core import compute_spectrum

    load_before = os.getloadavg()
    print(f"load average before: {load_before[0]:.1f} {load_before[1]:.1f} {load_before[2]:.1f}"
          f" on {os.cpu_count()} cores", flush=True)
    meshes = [wavy_torus(args.vertices), wavy_torus(args.vertices, bend=0.4)]
    print(f"meshes: {meshes[0].n_vertices} and {meshes[1].n_vertices} vertices", flush=True)
    app = QApplication.instance() or QApplication([])
    cache = tempfile.mkdtemp(prefix="bench-app-cache-")
    os.environ["WKSVIEWER_CACHE_DIR"] = cache

    # 3. the app's way: both spectra at once, each in a spawned process
    jobs = [spectrum_job(m, args.eigenpairs, m.name, cache=False) for m in meshes]
    results = {}
    for job in jobs:
        job.succeeded.connect(lambda spectrum, name=job.label: results.__setitem__(name, spectrum))
        job.failed.connect(lambda text: print("failed:", text))
    t = time.perf_counter()
    stall_process = heartbeat_during(app, lambda: [j.start() for j in jobs],
                                     lambda: all(not j.running for j in jobs))
    process_seconds = time.perf_counter() - t
    if len(results) != 2:
        print("the spectra did not come back; stopping")
        return 1
    spectra = [results[m.name] for m in meshes]
    print(f"two spectra in subprocesses: {process_seconds:.1f} s, max gap "
          f"{stall_process[0]:.0f} ms", flush=True)

    # 1 and 2: the session's compute paths
    session = Session()
    for slot, (mesh, spectrum) in enumerate(zip(meshes, spectra)):
        session.set_mesh(slot, mesh)
        session.set_spectrum(slot, spectrum)
    session.set_parameters(n_matches=args.matches)
    rng = np.random.default_rng(0)
    vertices = itertools.cycle(rng.integers(0, meshes[0].n_vertices, 64).tolist())
    pick_ms = time_it(lambda: session.set_pick(0, int(next(vertices))), args.repeat)
    assert session.matches.indices.shape == (args.matches,)

    core = compute_descriptors(spectra, "wks", 100, 7.0)

    def core_pick():
        vertex = int(next(vertices))
        d = core.distances(0, vertex)
        np.argpartition(d[1], args.matches)[: args.matches]

    core_pick_ms = time_it(core_pick, args.repeat)

    sigmas = itertools.cycle([6.0, 7.0])
    sigma_ms = time_it(lambda: session.set_parameters(variance=next(sigmas)),
                       max(5, args.repeat // 3))

    def core_sigma():
        d = compute_descriptors(spectra, "wks", 100, next(sigmas))
        d.distances(0, session.pick.vertex)

    core_sigma_ms = time_it(core_sigma, max(5, args.repeat // 3))
    # the thread baseline comes last: after it, this process's numba and BLAS ran on one
    # thread (seen here, cause not found), which would spoil the figures above
    stall_thread = None
    if args.thread_baseline_vertices:
        mesh = wavy_torus(args.thread_baseline_vertices)
        job = ThreadJob("thread", lambda p, c: compute_spectrum(mesh, args.eigenpairs,
                                                                cache=False, progress=p,
                                                                cancel=c))
        t = time.perf_counter()
        stall_thread = heartbeat_during(app, job.start, lambda: not job.running)
        thread_seconds = time.perf_counter() - t
        print(f"one spectrum of {mesh.n_vertices} vertices in a thread: {thread_seconds:.1f} s, "
              f"max gap {stall_thread[0]:.0f} ms", flush=True)

    load_after = os.getloadavg()

    n = meshes[0].n_vertices
    print()
    print(f"| step ({n // 1000}k + {meshes[1].n_vertices // 1000}k vertices, N = "
          f"{spectra[0].k}, M = 100, k = {args.matches}) | app | baseline | budget |")
    print("|---|---|---|---|")
    print(f"| pick → distances on both meshes + best k (ms wall / CPU) | {pick_ms[0]:.1f} / "
          f"{pick_ms[1]:.1f} | {core_pick_ms[0]:.1f} / {core_pick_ms[1]:.1f} (core float64) "
          "| ≤ 10 |")
    print(f"| σ change → descriptors + distances (ms wall / CPU) | {sigma_ms[0]:.0f} / "
          f"{sigma_ms[1]:.0f} | {core_sigma_ms[0]:.0f} / {core_sigma_ms[1]:.0f} "
          "(compute_descriptors float64) | ≤ 200 |")
    thread_cell = "not measured" if stall_thread is None else \
        f"{stall_thread[0]:.0f} (one {args.thread_baseline_vertices // 1000}k spectrum in a thread)"
    print(f"| max event-loop gap during spectra (ms, 10 ms heartbeat) | {stall_process[0]:.0f} "
          f"(two spectra in processes; p99 {stall_process[1]:.0f}) | {thread_cell} | ≤ 100 |")
    print()
    print(f"load average after: {load_after[0]:.1f} {load_after[1]:.1f} {load_after[2]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
