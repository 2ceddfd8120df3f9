"""The fast certified eigensolver against two baselines, measured in the same run.

For each mesh (a closed bumpy torus, the same torus cut open so that it has boundary, three
disjoint tori) of about 5k, 20k, 50k and 150k vertices and each k, three solvers run, each in
its own subprocess (so that peak memory, which includes BLAS and SuperLU buffers, is per run),
on the unit-area cotangent Laplacian:

- ``fast``: the project's certified solver, as the app's solver process calls it;
- ``eigsh``: the project's reference, SciPy's shift-invert ``eigsh`` at σ = −2π/area with a fixed
  starting vector (:func:`wksviewer.core.eigen.eigsh_lowest`);
- ``plain``: the call most users write, ``eigsh(L, k, M, sigma=-1e-5, which="LM")``, in a
  process that never imports wksviewer (so without the thread and memory settings
  ``import wksviewer`` makes), on L and M saved by the parent.

The table gives wall times (with ``--before DIR`` also the fast solver of another checkout, run
just before this one's on the same mesh), the two ratios (baseline / fast), peak memory, the largest relative
eigenvalue difference from the ``eigsh`` reference, the largest relative residual
‖Lφ − λMφ‖/(λ‖Mφ‖) and ‖φᵀMφ − I‖∞. Zero modes (one per component) enter the relative measures
on the scale of 1e-3·λ_max, as in the solver's own certificate. The last columns are the Krylov
basis of the certified result and ``R`` where the fast solver gave up its first basis (σ inside
the spectrum) and started again below it; a line under the row says why.

    python benchmarks/bench_spectrum.py --sizes 5k,20k --k 300 --shapes closed
    python benchmarks/bench_spectrum.py            # everything (the baselines at 150k are slow)
    python benchmarks/bench_spectrum.py --baselines none   # fast solver only
    python benchmarks/bench_spectrum.py --root /path/to/other/checkout   # time its fast solver
    python benchmarks/bench_spectrum.py --before /path/to/other/checkout # both, in one run
    python benchmarks/bench_spectrum.py --pair --sizes 50k --k 300   # two spectra: in turn, at once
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

if __name__ == "__main__" and sys.argv[1:2] == ["--plain-worker"]:
    # the user's call: numpy and scipy only, imported before anything of the project
    import numpy as np
    import scipy.sparse as sp
    from scipy.sparse.linalg import eigsh

    def _plain(operators_file, k, out):
        data = np.load(operators_file)
        stiffness = sp.csc_matrix((data["data"], data["indices"], data["indptr"]),
                                  shape=tuple(data["shape"]))
        mass = sp.diags(data["mass"])
        before = _vm_hwm()
        start = time.perf_counter()
        evals, evecs = eigsh(stiffness, k, mass, sigma=-1e-5, which="LM")
        seconds = time.perf_counter() - start
        order = np.argsort(evals)
        np.save(out + ".evals.npy", evals[order])
        np.save(out + ".evecs.npy", evecs[:, order])
        print(json.dumps({"seconds": seconds, "peak_mib": _vm_hwm(), "before_mib": before,
                          "n": int(stiffness.shape[0])}))

    def _vm_hwm():
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return float(line.split()[1]) / 1024.0
        return float("nan")

    _plain(sys.argv[2], int(sys.argv[3]), sys.argv[4])
    sys.exit(0)

if "--root" in sys.argv[:-1]:  # time another checkout's solver (e.g. main before a change)
    ROOT = Path(sys.argv[sys.argv.index("--root") + 1]).resolve()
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


def _fast_solver():
    """``solve(L, M, k) -> (evals, evecs, certificate)`` of the checkout at ROOT (its layout
    before issue 12 included, for before/after runs)."""
    import inspect

    try:
        from wksviewer.core.eigen import fast as module
    except ImportError:  # before issue 12's layout (a before/after run with --root)
        from wksviewer.core import fast_eigensolver as module
    parameters = inspect.signature(module.fast_lowest).parameters
    if "kernels" in parameters:  # (since KERNELS_MIN: the warm-up's small mesh loads them too)
        return lambda L, M, k, **options: module.fast_lowest(L, M, k, return_certificate=True,
                                                             **options)
    if "return_certificate" in parameters:
        return lambda L, M, k, **options: module.fast_lowest(L, M, k, return_certificate=True)

    def solve(L, M, k, **options):  # before the certificate was returned
        evals, evecs = module.fast_lowest(L, M, k)
        return evals, evecs, module.last_certificate

    return solve


def _reference_solver():
    try:
        from wksviewer.core.eigen import eigsh_lowest
    except ImportError:  # before issue 12's layout
        from wksviewer.core.eigensolvers import eigsh_lowest
    return eigsh_lowest


def worker(shape, n_vertices, k, solver, out):
    """One timed solve in this process; writes evals/evecs to ``out`` and prints JSON."""
    stiffness, mass = operators(shape, n_vertices)
    if solver == "fast":
        solve = _fast_solver()
        small_l, small_m = operators("closed", 600)
        # load the cached numba kernels outside the timed region (below KERNELS_MIN the
        # solver leaves them out: they are asked for)
        solve(small_l, small_m, 5, kernels=True)
    else:
        solve = _reference_solver()
    rss_before = _peak_mib()
    start = time.perf_counter()
    if solver == "fast":
        # without a cancel callback, as the app's solver process and the command line call
        # it (the app cancels by ending that process)
        evals, evecs, certificate = solve(stiffness, mass, k)
        extra = {"basis": certificate.basis_size, "solves": certificate.solves,
                 "count": f"{certificate.count_below}/{certificate.returned_below}",
                 # (a checkout from before the restart has no such field: it never restarts)
                 "restart": getattr(certificate, "restart", None)}
    else:
        evals, evecs = solve(stiffness, mass, k)
        extra = {}
    seconds = time.perf_counter() - start
    np.save(out + ".evals.npy", evals)
    np.save(out + ".evecs.npy", evecs)
    print(json.dumps({"seconds": seconds, "peak_mib": _peak_mib(), "before_mib": rss_before,
                      "n": int(stiffness.shape[0]), **extra}))


def run_worker(shape, n_vertices, k, solver, folder, env, operators_file=None, root=None):
    """Run one solve in a fresh process, with the solvers of the checkout ``root`` (default
    ROOT); ``solver="plain"`` needs ``operators_file``."""
    out = os.path.join(folder, f"{shape}-{n_vertices}-{k}-{solver}")
    if solver == "plain":
        command = [sys.executable, __file__, "--plain-worker", operators_file, str(k), out]
    else:
        command = [sys.executable, __file__, "--worker", shape, str(n_vertices), str(k), solver,
                   out, "--root", str(root or ROOT)]
    done = subprocess.run(command, capture_output=True, text=True, env=env)
    if done.returncode != 0:
        raise RuntimeError(f"{solver} on {shape} {n_vertices} k={k} failed:\n{done.stderr}")
    result = json.loads(done.stdout.strip().splitlines()[-1])
    result["evals"] = np.load(out + ".evals.npy")
    result["evecs"] = np.load(out + ".evecs.npy")
    os.unlink(out + ".evals.npy")
    os.unlink(out + ".evecs.npy")
    return result


def save_operators(stiffness, mass, path):
    """L (CSC) and the mass diagonal in one file for the plain worker."""
    np.savez(path, data=stiffness.data, indices=stiffness.indices, indptr=stiffness.indptr,
             shape=np.array(stiffness.shape), mass=mass)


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


def _child(channel, mesh, k, folder, threads):
    """The app's solver process, optionally limited to ``threads`` BLAS threads (and then the
    solver's own two-thread steps run in one)."""
    from threadpoolctl import threadpool_limits

    from wksviewer.app._spectrum_process import spectrum_child

    if threads is None:
        spectrum_child(channel, mesh, k, False, folder)
    else:
        with threadpool_limits(threads):
            spectrum_child(channel, mesh, k, False, folder)


def _spectra_in_processes(meshes, k, together, threads=None):
    """Wall seconds until every mesh's spectrum is computed by the app's solver process
    (:func:`wksviewer.app._spectrum_process.spectrum_child`, spawned as the app does), either
    one after the other or all started at once; also each one's own seconds."""
    import multiprocessing
    import queue as queues

    context = multiprocessing.get_context("spawn")

    def start(mesh, folder):
        channel = context.Queue()
        process = context.Process(target=_child, args=(channel, mesh, k, folder, threads))
        process.start()
        return process, channel, time.perf_counter()

    def finish(process, channel, started):
        while True:
            try:
                message = channel.get(timeout=600)
            except queues.Empty:
                raise RuntimeError("the solver process did not answer") from None
            if message[0] == "done":
                break
            if message[0] == "error":
                raise RuntimeError(message[1])
        seconds = time.perf_counter() - started
        process.join()
        return seconds

    with tempfile.TemporaryDirectory(prefix="bench-pair-") as folder:
        folders = []
        for index in range(len(meshes)):
            folders.append(os.path.join(folder, str(index)))
            os.mkdir(folders[-1])
        begin = time.perf_counter()
        if together:
            running = [start(mesh, f) for mesh, f in zip(meshes, folders)]
            each = [finish(*job) for job in running]
        else:
            each = [finish(*start(mesh, f)) for mesh, f in zip(meshes, folders)]
        return time.perf_counter() - begin, each


#: the ways two spectra can share the two cores: (name, both at once, BLAS threads each)
PAIR_MODES = (("in turn", False, None), ("at once", True, None),
              ("at once, 1 thread each", True, 1))


def pair_table(sizes, ks, repeat):
    """Two meshes' spectra (a closed and a cut-open torus of the same size) in each of
    PAIR_MODES, the order of the modes turned round in every other trial."""
    from wksviewer.core.mesh import mesh_from_arrays

    print(f"{'n':>7} {'k':>4} {'mode':<24} {'total s':>8}  each s (from its own start)")
    for n_vertices in sizes:
        meshes = [mesh_from_arrays(*make_mesh(shape, n_vertices), name=shape)
                  for shape in ("closed", "boundary")]
        for k in ks:
            for trial in range(repeat):
                modes = PAIR_MODES if trial % 2 == 0 else PAIR_MODES[::-1]
                for name, together, threads in modes:
                    total, each = _spectra_in_processes(meshes, k, together, threads)
                    print(f"{n_vertices:>7} {k:>4} {name:<24} {total:>8.1f}  "
                          + " ".join(f"{x:.1f}" for x in each), flush=True)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="5k,20k,50k,150k",
                        help="comma list from 5k,20k,50k,150k or vertex counts")
    parser.add_argument("--k", default="100,300,500", help="comma list of k")
    parser.add_argument("--shapes", default=",".join(SHAPES), help="comma list of " +
                        ",".join(SHAPES))
    parser.add_argument("--baselines", default="eigsh,plain",
                        help="comma list from eigsh,plain, or none")
    parser.add_argument("--root", default=str(ROOT),
                        help="the checkout whose solver is timed (default: this one)")
    parser.add_argument("--before", metavar="DIR",
                        help="also time the fast solver of this checkout (e.g. main before a "
                             "change), on each mesh just before --root's")
    parser.add_argument("--pair", action="store_true",
                        help="time two meshes' spectra in the app's solver processes, one after "
                             "the other and both at once")
    parser.add_argument("--repeat", type=int, default=2, help="trials per --pair row")
    parser.add_argument("--worker", nargs=5, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        shape, n_vertices, k, solver, out = args.worker
        worker(shape, int(n_vertices), int(k), solver, out)
        return

    sizes = [SIZES.get(s, None) or int(s) for s in args.sizes.split(",")]
    ks = [int(k) for k in args.k.split(",")]
    shapes = args.shapes.split(",")
    baselines = [] if args.baselines == "none" else args.baselines.split(",")
    for line in machine_state():
        print("#", line)
    print(f"# solver from {ROOT}")
    if args.before:
        print(f"# before: the fast solver from {Path(args.before).resolve()}")
    if args.pair:
        pair_table(sizes, ks, args.repeat)
        print("# load average at the end:", " ".join(f"{x:.2f}" for x in os.getloadavg()))
        return
    header = (f"{'shape':<10} {'n':>7} {'k':>4} {'fast s':>6} {'before':>6} {'eigsh s':>7} "
              f"{'x':>5} {'plain s':>7} {'x':>5} {'fast MiB':>8} {'before':>6} {'eigsh MiB':>9} "
              f"{'plain MiB':>9} {'dλ fast':>8} {'dλ plain':>8} {'res fast':>8} {'res eigsh':>9} "
              f"{'res plain':>9} {'orth fast':>9} {'basis':>5} {'before':>6}  R")
    print(header)
    print("-" * len(header), flush=True)
    env = dict(os.environ)

    def cell(value, width, spec):
        return f"{'-':>{width}}" if value is None else f"{value:>{width}{spec}}"

    with tempfile.TemporaryDirectory(prefix="bench-spectrum-") as folder:
        for shape in shapes:
            for n_vertices in sizes:
                stiffness, mass = operators(shape, n_vertices)
                operators_file = os.path.join(folder, "operators.npz")
                save_operators(stiffness, mass, operators_file)
                for k in ks:
                    runs = {}
                    if args.before:
                        runs["before"] = run_worker(shape, n_vertices, k, "fast", folder, env,
                                                    root=Path(args.before).resolve())
                    runs["fast"] = run_worker(shape, n_vertices, k, "fast", folder, env)
                    for name in baselines:
                        runs[name] = run_worker(shape, n_vertices, k, name, folder, env,
                                                operators_file)
                    quality_of = {name: quality(stiffness, mass, run["evals"], run["evecs"])
                                  for name, run in runs.items()}
                    reference = runs.get("eigsh")

                    def difference(name):
                        if reference is None or name not in runs:
                            return None
                        ref = reference["evals"]
                        scale = np.maximum(np.abs(ref), 1e-3 * ref[-1])
                        return float((np.abs(runs[name]["evals"] - ref) / scale).max())

                    def get(name, what):
                        return runs[name][what] if name in runs else None

                    def ratio(name):
                        if name not in runs:
                            return None
                        return runs[name]["seconds"] / runs["fast"]["seconds"]

                    def residual(name):
                        return quality_of[name][0] if name in quality_of else None

                    fast = runs["fast"]
                    row = " ".join([
                        f"{shape:<10} {fast['n']:>7} {k:>4} {fast['seconds']:>6.1f}",
                        cell(get("before", "seconds"), 6, ".1f"),
                        cell(get("eigsh", "seconds"), 7, ".1f"), cell(ratio("eigsh"), 5, ".1f"),
                        cell(get("plain", "seconds"), 7, ".1f"), cell(ratio("plain"), 5, ".1f"),
                        f"{fast['peak_mib']:>8.0f}", cell(get("before", "peak_mib"), 6, ".0f"),
                        cell(get("eigsh", "peak_mib"), 9, ".0f"),
                        cell(get("plain", "peak_mib"), 9, ".0f"),
                        cell(difference("fast"), 8, ".1e"), cell(difference("plain"), 8, ".1e"),
                        f"{residual('fast'):>8.1e}", cell(residual("eigsh"), 9, ".1e"),
                        cell(residual("plain"), 9, ".1e"), f"{quality_of['fast'][1]:>9.1e}",
                        f"{fast.get('basis', '-'):>5}", f"{get('before', 'basis') or '-':>6}",
                        " R" if fast.get("restart") else " -"])
                    print(row, flush=True)
                    for name in ("fast", "before"):
                        if name in runs and runs[name].get("restart"):
                            print(f"#   {name} restarted: {runs[name]['restart']}", flush=True)
    print("# load average at the end:", " ".join(f"{x:.2f}" for x in os.getloadavg()))


if __name__ == "__main__":
    main()
