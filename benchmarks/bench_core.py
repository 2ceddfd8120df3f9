"""Time the core's steps on meshes of about 5k, 20k and 50k vertices.

    python benchmarks/bench_core.py [--sizes 5000,20000,50000] [--k 300]

Each row is one mesh; each step is timed with its baseline in the same run:
L and M (vectorized cotan) against the robust Laplacian; the spectrum with the default solver
against SciPy's plain shift-invert eigsh; WKS and HKS (k × M filter product); one pick
(eq. 11 from one vertex to all vertices of two meshes, float32, numba) against numpy float64.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

# this checkout's package, not whichever one is installed
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from wksviewer.core import compute_descriptors, compute_spectrum, wks_distance  # noqa: E402
from wksviewer.core.laplacian import build_operators  # noqa: E402
from wksviewer.core.shapes import bumpy_torus  # noqa: E402


def numpy_wks_distance(query, descriptors, delta):
    """Eq. (11) in plain numpy float64 (0/0 read as 0): the baseline of the numba kernel."""
    a, b = query[None, :], descriptors
    s = a + b
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(s > 0, np.abs(a - b) / np.where(s > 0, s, 1), 0)
    return ratio.sum(axis=1) * delta


def timed(function, repeat=1):
    best = np.inf
    result = None
    for _ in range(repeat):
        start = time.perf_counter()
        result = function()
        best = min(best, time.perf_counter() - start)
    return best, result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="5000,20000,50000")
    parser.add_argument("--k", type=int, default=300)
    parser.add_argument("--no-eigsh", action="store_true", help="skip the eigsh baseline")
    args = parser.parse_args()
    from threadpoolctl import threadpool_info

    blas = ", ".join(f"{i['internal_api']} {i['num_threads']} threads" for i in threadpool_info())
    print(f"k = {args.k}, 100 energies, σ = 7δ; BLAS: {blas}")
    wks_distance(np.ones(4), np.ones((4, 4)))  # compile the numba kernel outside the timings
    header = ("vertices", "L+M cotan", "L+M robust", "spectrum", "eigsh", "ratio", "solver",
              "WKS", "HKS", "pick f32", "pick np64")
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for size in [int(s) for s in args.sizes.split(",")]:
        mesh = bumpy_torus(size)
        other = bumpy_torus(size, seed=1)
        t_cotan, _ = timed(lambda: build_operators(mesh, "cotan"), 3)
        t_robust, _ = timed(lambda: build_operators(mesh, "robust"), 1)
        t_spec, spectrum = timed(lambda: compute_spectrum(mesh, args.k, cache=False))
        other_spectrum = compute_spectrum(other, args.k, cache=False)
        if args.no_eigsh:
            t_eigsh = float("nan")
        else:
            t_eigsh, _ = timed(lambda: compute_spectrum(mesh, args.k, cache=False, solver="eigsh"))
        spectra = [spectrum, other_spectrum]
        t_wks, wks_pair = timed(lambda: compute_descriptors(spectra, "wks"), 3)
        t_hks, _ = timed(lambda: compute_descriptors(spectra, "hks"), 3)
        f32 = compute_descriptors(spectra, "wks", dtype=np.float32)
        vertex = 17
        t_pick, _ = timed(lambda: f32.distances(0, vertex), 20)
        query = wks_pair.values[0][vertex]
        t_numpy, _ = timed(lambda: [numpy_wks_distance(query, v, wks_pair.delta)
                                    for v in wks_pair.values], 5)
        row = (f"{mesh.n_vertices}", f"{1e3 * t_cotan:.0f} ms", f"{1e3 * t_robust:.0f} ms",
               f"{t_spec:.1f} s", f"{t_eigsh:.1f} s", f"{t_eigsh / t_spec:.1f}×", spectrum.solver,
               f"{1e3 * t_wks / 2:.0f} ms", f"{1e3 * t_hks / 2:.0f} ms", f"{1e3 * t_pick:.1f} ms",
               f"{1e3 * t_numpy:.0f} ms")
        print("| " + " | ".join(row) + " |", flush=True)
    print("WKS/HKS: per mesh; pick: distances from one vertex to every vertex of both meshes.")


if __name__ == "__main__":
    main()
