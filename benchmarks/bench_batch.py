"""A whole data set: sequential ``wksviewer descriptors`` calls against ``wksviewer batch`` on a
local Dask cluster of 1 worker × 2 threads and of 2 workers × 1 thread, in one run.

    python benchmarks/bench_batch.py [--data ../shared/data] [--k 300] [--layouts 1x2,2x1]

Every measurement starts from an empty spectrum cache (its own folder), so each pays for every
eigensolve, as a first run over a new data set does. The sequential baseline is one
``python -m wksviewer descriptors MESH -o OUT.npz`` process per mesh, as a shell loop would
run it. Each batch is one ``python -m wksviewer batch DATA -o OUT`` process: cluster start,
the spectra, the set's grid, the descriptors, and the cluster's shutdown. Afterwards, on the
last layout with its cache now warm: ``--force`` (every output rewritten, spectra read from
the cache: what the cluster, the scheduling and the files cost without eigensolves) and a
rerun with nothing to do (the resume check alone). Last, in this process, the start of a
local cluster and the round trip of 1000 empty tasks on it (the per-task overhead).

Every batch's eigenvalues are checked against the sequential run's.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
# beside the checkout (a worktree one level further down, …/wt/NAME, finds the same folder)
DATA = next((folder / "shared" / "data" for folder in (ROOT.parent, ROOT.parent.parent)
             if (folder / "shared" / "data").is_dir()), ROOT.parent / "shared" / "data")
sys.path.insert(0, str(ROOT))

from wksviewer.core.batch import read_manifest
from wksviewer.core.dataset import find_meshes  # noqa: E402


def _run(command, cache: Path) -> float:
    env = dict(os.environ, WKSVIEWER_CACHE_DIR=str(cache), PYTHONPATH=str(ROOT))
    start = time.perf_counter()
    result = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True)
    took = time.perf_counter() - start
    if result.returncode != 0:
        sys.exit(f"bench_batch: {' '.join(map(str, command))} failed:\n{result.stderr[-2000:]}")
    return took


def _noop(x):
    return x


def overheads(workers: int, threads: int) -> tuple[float, float]:
    """Seconds to start a local cluster, and per task for 1000 empty tasks."""
    import logging

    from distributed import Client, LocalCluster

    start = time.perf_counter()
    cluster = LocalCluster(n_workers=workers, threads_per_worker=threads, processes=True,
                           dashboard_address=":0", silence_logs=logging.ERROR)
    client = Client(cluster)
    client.wait_for_workers(workers)
    started = time.perf_counter() - start
    client.gather(client.map(_noop, range(10), pure=False))  # warm the connections
    start = time.perf_counter()
    client.gather(client.map(_noop, range(1000), pure=False))
    per_task = (time.perf_counter() - start) / 1000
    client.close()
    cluster.close()
    return started, per_task


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", default=str(DATA))
    parser.add_argument("--k", type=int, default=300)
    parser.add_argument("--layouts", default="1x2,2x1", help="workers×threads, comma-separated")
    args = parser.parse_args(argv)
    data = Path(args.data)
    if not data.is_dir():
        print(f"bench_batch: {data} is absent: the research meshes are not beside this "
              "checkout", file=sys.stderr)
        return 1
    entries = find_meshes([data])
    n = len(entries)
    layouts = [tuple(int(x) for x in layout.split("x")) for layout in args.layouts.split(",")]
    load = os.getloadavg()
    print(f"# bench_batch: {n} meshes of {data}, k = {args.k}, WKS, {os.cpu_count()} cores; "
          f"load average at start {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}", flush=True)
    python = [sys.executable, "-m", "wksviewer"]
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench-batch-") as scratch:
        scratch = Path(scratch)
        sequential_evals = {}
        cache = scratch / "cache-sequential"
        start = time.perf_counter()
        for number, entry in enumerate(entries):
            out = scratch / f"single-{number}.npz"
            _run(python + ["descriptors", str(entry.path), "-o", str(out), "--k", str(args.k)],
                 cache)
            with np.load(out) as arrays:
                sequential_evals[entry.relative] = arrays["evals_A"]
        took = time.perf_counter() - start
        rows.append(("sequential `descriptors` (1 process per mesh)", took, None))
        print(f"#   sequential: {took:.1f} s", flush=True)

        for workers, threads in layouts:
            cache = scratch / f"cache-{workers}x{threads}"
            out = scratch / f"out-{workers}x{threads}"
            command = python + ["batch", str(data), "-o", str(out), "--k", str(args.k),
                                "--workers", str(workers), "--threads-per-worker", str(threads),
                                "--cache", str(cache)]
            took = _run(command, cache)
            manifest = read_manifest(out / "manifest.csv")
            worst = 0.0
            for relative, row in manifest.items():
                assert row.ok, f"{relative}: {row.error}"
                with np.load(out / f"{relative}.npz") as arrays:
                    expected = sequential_evals[relative]
                    worst = max(worst, float(np.max(np.abs(arrays["evals_A"] - expected)
                                                    / expected)))
            job_seconds = sum(r.seconds for r in manifest.values())
            sizes = [r.vertices for r in manifest.values()]
            rows.append((f"`batch` {workers} worker{'s' * (workers > 1)} × {threads} "
                         f"thread{'s' * (threads > 1)}", took, (job_seconds, worst)))
            print(f"#   batch {workers}x{threads}: {took:.1f} s (spectrum jobs {job_seconds:.1f} s "
                  f"summed; eigenvalues within {worst:.1e} of the sequential run's)", flush=True)
        last = command
        forced = _run(last + ["--force"], cache)
        resumed = _run(last, cache)
        started, per_task = overheads(*layouts[-1])

    sequential = rows[0][1]
    print()
    print(f"{n} meshes of {min(sizes)}–{max(sizes)} vertices ({sum(sizes)} in all).")
    print(f"| run ({n} meshes, k = {args.k}, cold cache) | wall s | meshes/min | speed-up | "
          "Σ spectrum-job s |")
    print("|---|---|---|---|---|")
    for name, took, extra in rows:
        summed = f"{extra[0]:.1f}" if extra else "—"
        print(f"| {name} | {took:.1f} | {60 * n / took:.1f} | {sequential / took:.2f}× | "
              f"{summed} |")
    best = min(rows[1:], key=lambda r: r[1])
    print()
    print(f"Of the batch layouts, {best[0]} wins here ({60 * n / best[1]:.1f} meshes/min, "
          f"{sequential / best[1]:.2f}× the sequential calls).")
    print(f"Overheads ({layouts[-1][0]}×{layouts[-1][1]}): batch --force with a warm cache "
          f"{forced:.1f} s ({forced / n:.2f} s a mesh: cluster, scheduling, reading spectra, "
          f"writing descriptors); a rerun with nothing to do {resumed:.1f} s; starting a local "
          f"cluster {started:.1f} s; an empty task's round trip {1000 * per_task:.1f} ms.")
    load = os.getloadavg()
    print(f"# load average at end {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
