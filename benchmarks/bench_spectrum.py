"""Fast certified eigensolver against SciPy's plain shift-invert eigsh, measured in the same run.

For each mesh (a closed bumpy torus, the same torus cut open so that it has boundary, three
disjoint tori) of about 5k, 20k, 50k and 150k vertices and each k, both solvers run in their
own subprocess (so that peak RSS, which includes BLAS and SuperLU buffers, is per run) on the
unit-area cotangent Laplacian. The table gives wall times, their ratio, peak RSS, the largest
relative eigenvalue difference, the largest relative residual ‖Lφ − λMφ‖/(λ‖Mφ‖) and
‖φᵀMφ − I‖∞ of each. Zero modes (one per component) enter the relative measures on the scale
of 1e-3·λ_max, as in the solver's own certificate.

    python benchmarks/bench_spectrum.py --sizes 5k,20k --k 300 --shapes closed
    python benchmarks/bench_spectrum.py                 # everything (eigsh at 150k is slow)
    python benchmarks/bench_spectrum.py --no-eigsh      # fast solver only
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
import wksviewer  # noqa: E402,F401  before numpy: OpenBLAS's thread timeout, as in the app

import numpy as np  # noqa: E402

SIZES = {"5k": 5_000, "20k": 20_000, "50k": 50_000, "150k": 150_000}
SHAPES = ("closed", "boundary", "components")


def torus_grid(n_vertices, major=1.0, minor=0.4, closed=True, seed=0):
    """A bumpy elliptic torus as a grid of about ``n_vertices``; ``closed=False`` leaves a
    quarter of the ring out, which gives two boundary loops."""
    around = max(8, int(round(np.sqrt(n_vertices * major / minor))))
    across = max(4, int(round(n_vertices / around)))
    span = 2.0 * np.pi if closed else 1.5 * np.pi
    rows = around if closed else around + 1
    u = np.arange(rows) * (span / around)
    v = np.arange(across) * (2.0 * np.pi / across)
    u, v = np.meshgrid(u, v, indexing="ij")
    rng = np.random.default_rng(seed)
    phases = rng.uniform(0, 2 * np.pi, 3)
    bump = 1.0 + 0.08 * np.sin(3 * u + phases[0]) * np.cos(2 * v + phases[1]) \
        + 0.04 * np.sin(5 * u + 7 * v + phases[2])
    r = minor * bump
    vertices = np.stack([(major + r * np.cos(v)) * np.cos(u) * 1.2,
                         (major + r * np.cos(v)) * np.sin(u),
                         1.3 * r * np.sin(v)], axis=-1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(rows if not closed else around),
                       np.arange(across), indexing="ij")
    if not closed:
        i, j = i[:-1], j[:-1]
    nxt_i = (i + 1) % rows
    nxt_j = (j + 1) % across
    p, q = i * across + j, nxt_i * across + j
    s, t = i * across + nxt_j, nxt_i * across + nxt_j
    faces = np.concatenate([np.stack([p, q, t], -1).reshape(-1, 3),
                            np.stack([p, t, s], -1).reshape(-1, 3)])
    return vertices, faces


def make_mesh(shape, n_vertices):
    if shape == "closed":
        return torus_grid(n_vertices)
    if shape == "boundary":
        return torus_grid(n_vertices, closed=False, seed=1)
    if shape == "components":
        parts, faces, offset = [], [], 0
        for index, (scale, share) in enumerate(((1.0, 0.5), (0.6, 0.3), (0.8, 0.2))):
            v, f = torus_grid(int(n_vertices * share), seed=2 + index)
            parts.append(v * scale + [4.0 * index, 0.0, 0.0])
            faces.append(f + offset)
            offset += v.shape[0]
        return np.concatenate(parts), np.concatenate(faces)
    raise ValueError(f"unknown shape {shape!r}")


def operators(shape, n_vertices):
    from wksviewer.core.laplacian import cotan_laplacian, lumped_mass

    vertices, faces = make_mesh(shape, n_vertices)
    mass = lumped_mass(vertices, faces)
    return cotan_laplacian(vertices, faces).tocsc(), mass / mass.sum()


def _peak_mib():
    """This process's peak resident memory in MiB: VmHWM, which exec resets. (ru_maxrss does
    not on Linux: a worker started by a parent holding 800 MB of eigenvectors reported those
    800 MB.)"""
    try:
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return float(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def worker(shape, n_vertices, k, solver, out):
    """One timed solve in this process; writes evals/evecs to ``out`` and prints JSON."""
    from wksviewer.core.eigen import eigsh_lowest, fast_lowest

    stiffness, mass = operators(shape, n_vertices)
    if solver == "fast":  # load the cached numba kernel outside the timed region
        small_l, small_m = operators("closed", 600)
        fast_lowest(small_l, small_m, 5)
    rss_before = _peak_mib() * 1024.0
    start = time.perf_counter()
    if solver == "fast":
        # without a cancel callback, as the app's solver process and the command line call
        # it (the app cancels by ending that process)
        evals, evecs, certificate = fast_lowest(stiffness, mass, k, return_certificate=True)
        extra = {"basis": certificate.basis_size, "solves": certificate.solves,
                 "count": f"{certificate.count_below}/{certificate.returned_below}"}
    else:
        evals, evecs = eigsh_lowest(stiffness, mass, k)
        extra = {}
    seconds = time.perf_counter() - start
    peak = _peak_mib() * 1024.0
    np.save(out + ".evals.npy", evals)
    np.save(out + ".evecs.npy", evecs)
    print(json.dumps({"seconds": seconds, "peak_mib": peak / 1024.0,
                      "before_mib": rss_before / 1024.0, "n": int(stiffness.shape[0]), **extra}))


def run_worker(shape, n_vertices, k, solver, folder, env):
    out = os.path.join(folder, f"{shape}-{n_vertices}-{k}-{solver}")
    command = [sys.executable, __file__, "--worker", shape, str(n_vertices), str(k), solver, out]
    done = subprocess.run(command, capture_output=True, text=True, env=env)
    if done.returncode != 0:
        raise RuntimeError(f"{solver} on {shape} {n_vertices} k={k} failed:\n{done.stderr}")
    result = json.loads(done.stdout.strip().splitlines()[-1])
    result["evals"] = np.load(out + ".evals.npy")
    result["evecs"] = np.load(out + ".evecs.npy")
    os.unlink(out + ".evals.npy")
    os.unlink(out + ".evecs.npy")
    return result


def quality(stiffness, mass, evals, evecs):
    """Largest relative residual and ‖φᵀMφ − I‖∞."""
    floor = 1e-3 * np.abs(evals).max()
    worst = 0.0
    for start in range(0, evals.size, 64):
        block = evecs[:, start:start + 64]
        lam = evals[start:start + 64]
        MX = mass[:, None] * block
        residual = stiffness @ block - MX * lam
        relative = np.linalg.norm(residual, axis=0) / (np.maximum(np.abs(lam), floor)
                                                       * np.linalg.norm(MX, axis=0))
        worst = max(worst, float(relative.max()))
    scaled = np.sqrt(mass)[:, None] * evecs
    orthogonality = float(np.abs(scaled.T @ scaled - np.eye(evals.size)).max())
    return worst, orthogonality


def machine_state():
    from threadpoolctl import threadpool_info

    lines = [f"date {time.strftime('%Y-%m-%d %H:%M:%S')}, load average "
             f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}, {os.cpu_count()} CPUs"]
    try:
        import numba

        lines.append(f"numba {numba.__version__}: {numba.get_num_threads()} threads, "
                     f"layer {numba.config.THREADING_LAYER}")
    except ImportError:
        lines.append("numba: not installed")
    import scipy
    import scipy.linalg  # noqa: F401  (loads SciPy's own OpenBLAS, so that it is listed)
    import scipy.sparse.linalg  # noqa: F401

    lines.append(f"numpy {np.__version__}, scipy {scipy.__version__}")
    for pool in threadpool_info():
        lines.append(f"threadpoolctl: {pool.get('internal_api')} {pool.get('version')} "
                     f"({pool.get('prefix')}), {pool.get('num_threads')} threads, "
                     f"{pool.get('threading_layer')}, {pool.get('architecture')}")
    return lines


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="5k,20k,50k,150k",
                        help="comma list from 5k,20k,50k,150k or vertex counts")
    parser.add_argument("--k", default="100,300,500", help="comma list of k")
    parser.add_argument("--shapes", default=",".join(SHAPES), help="comma list of " +
                        ",".join(SHAPES))
    parser.add_argument("--no-eigsh", action="store_true", help="skip the reference")
    parser.add_argument("--worker", nargs=5, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        shape, n_vertices, k, solver, out = args.worker
        worker(shape, int(n_vertices), int(k), solver, out)
        return

    sizes = [SIZES.get(s, None) or int(s) for s in args.sizes.split(",")]
    ks = [int(k) for k in args.k.split(",")]
    shapes = args.shapes.split(",")
    for line in machine_state():
        print("#", line)
    header = (f"{'shape':<10} {'n':>7} {'k':>4} {'fast s':>7} {'eigsh s':>8} {'ratio':>6} "
              f"{'fast MiB':>8} {'eigsh MiB':>9} {'max rel dλ':>10} {'res fast':>9} "
              f"{'res eigsh':>9} {'orth fast':>9} {'orth eigsh':>10} {'basis':>5}")
    print(header)
    print("-" * len(header), flush=True)
    env = dict(os.environ)
    with tempfile.TemporaryDirectory(prefix="bench-spectrum-") as folder:
        for shape in shapes:
            for n_vertices in sizes:
                stiffness, mass = operators(shape, n_vertices)
                for k in ks:
                    fast = run_worker(shape, n_vertices, k, "fast", folder, env)
                    res_f, orth_f = quality(stiffness, mass, fast["evals"], fast["evecs"])
                    row = (f"{shape:<10} {fast['n']:>7} {k:>4} {fast['seconds']:>7.1f} ")
                    if args.no_eigsh:
                        row += (f"{'-':>8} {'-':>6} {fast['peak_mib']:>8.0f} {'-':>9} {'-':>10} "
                                f"{res_f:>9.1e} {'-':>9} {orth_f:>9.1e} {'-':>10}")
                    else:
                        ref = run_worker(shape, n_vertices, k, "eigsh", folder, env)
                        res_e, orth_e = quality(stiffness, mass, ref["evals"], ref["evecs"])
                        scale = np.maximum(np.abs(ref["evals"]), 1e-3 * ref["evals"][-1])
                        diff = float((np.abs(fast["evals"] - ref["evals"]) / scale).max())
                        row += (f"{ref['seconds']:>8.1f} {ref['seconds'] / fast['seconds']:>6.1f} "
                                f"{fast['peak_mib']:>8.0f} {ref['peak_mib']:>9.0f} {diff:>10.1e} "
                                f"{res_f:>9.1e} {res_e:>9.1e} {orth_f:>9.1e} {orth_e:>10.1e}")
                    row += f" {fast.get('basis', '-'):>5}"
                    print(row, flush=True)
    print("# load average at the end:", " ".join(f"{x:.2f}" for x in os.getloadavg()))


if __name__ == "__main__":
    main()
