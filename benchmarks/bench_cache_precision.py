"""Does storing the eigenvectors as float32 in the spectrum cache keep the numbers?

For each mesh the spectrum is computed once in float64 (no cache) and compared with the same
spectrum whose φ went through float32, as the cache stores it:

- the unit sphere: eigenvalues against the analytic l(l+1) (scaled to unit area: 4π l(l+1)),
  and the Rayleigh quotient φᵀLφ / φᵀMφ of the rounded φ against the float64 eigenvalue;
- M-orthonormality max |ΦᵀMΦ − I| and the identity Σ_x M_xx WKS(x, e) = 1 for every e;
- the WKS and HKS (float64 descriptors from each φ): largest relative difference;
- eq. (11) distances from ``--picks`` random vertices of A to every vertex of B, and the picks:
  the best match, the best 10 as a set, and the rank of the true correspondent (the demo pair
  shares its vertex order).

Usage::

    python benchmarks/bench_cache_precision.py             # sphere + the demo pair, k = 300
    python benchmarks/bench_cache_precision.py --k 100 --picks 200
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from wksviewer.core import compute_descriptors, compute_spectrum, load_mesh  # noqa: E402
from wksviewer.core.cache import EVECS_DTYPE  # noqa: E402
from wksviewer.core.demo import demo_files  # noqa: E402
from wksviewer.core.distance import rank_of  # noqa: E402
from wksviewer.core.laplacian import build_operators  # noqa: E402
from wksviewer.core.shapes import icosphere  # noqa: E402
from wksviewer.core.signatures import wks_filters  # noqa: E402


def stored(spectrum):
    """The spectrum as the cache gives it back: φ through float32."""
    return dataclasses.replace(spectrum,
                               evecs=spectrum.evecs.astype(EVECS_DTYPE).astype(np.float64))


def orthonormality_error(spectrum) -> float:
    gram = spectrum.evecs.T @ (spectrum.mass[:, None] * spectrum.evecs)
    return float(np.abs(gram - np.eye(spectrum.k)).max())


def wks_identity_error(spectrum, grid) -> float:
    values = (spectrum.evecs ** 2) @ wks_filters(spectrum.evals, grid)
    return float(np.abs(spectrum.mass @ values - 1.0).max())


def rayleigh_error(mesh, spectrum) -> float:
    ops = build_operators(mesh, spectrum.laplacian)
    phi = spectrum.evecs
    quotient = np.einsum("ij,ij->j", phi, ops.stiffness @ phi) / (spectrum.mass @ phi ** 2)
    return float(np.abs(quotient / spectrum.evals - 1).max())


def relative(a, b) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


def sphere_rows(k: int) -> list[tuple[str, str, str]]:
    mesh = icosphere(5)
    k = int(np.floor(np.sqrt(k + 1))) ** 2 - 1  # whole clusters only: l = 1 .. L, 2l+1 each
    exact = compute_spectrum(mesh, k, cache=False)
    rounded = stored(exact)
    l = np.floor(np.sqrt(np.arange(1, k + 1))).astype(int)  # l of the k-th eigenvalue (2l+1 each)
    analytic = 4 * np.pi * l * (l + 1)  # unit area: the sphere of radius 1/sqrt(4π)
    error = np.abs(exact.evals / analytic - 1)
    grid = compute_descriptors([exact]).grid
    return [
        (f"sphere {mesh.n_vertices} v: max |λ/(4π l(l+1)) − 1|, l ≤ 3 (stored φ leaves λ)",
         f"{error[:15].max():.2e}", "same"),
        (f"sphere: the same for all k = {k} (l ≤ {l[-1]}; the mesh's discretization)",
         f"{error.max():.2e}", "same"),
        ("sphere: Rayleigh quotient of φ vs λ, max rel.",
         f"{rayleigh_error(mesh, exact):.2e}", f"{rayleigh_error(mesh, rounded):.2e}"),
        ("sphere: max |ΦᵀMΦ − I|", f"{orthonormality_error(exact):.2e}",
         f"{orthonormality_error(rounded):.2e}"),
        ("sphere: max_e |Σ_x M_xx WKS(x,e) − 1|", f"{wks_identity_error(exact, grid):.2e}",
         f"{wks_identity_error(rounded, grid):.2e}"),
    ]


def pair_rows(k: int, picks: int, seed: int) -> list[tuple[str, str, str]]:
    a, b = (load_mesh(p) for p in demo_files())
    exact = [compute_spectrum(m, k, cache=False) for m in (a, b)]
    rounded = [stored(s) for s in exact]
    rows = []
    for kind in ("wks", "hks"):
        d64 = compute_descriptors(exact, kind)
        d32 = compute_descriptors(rounded, kind, grid=d64.grid)
        rows.append((f"demo: {kind.upper()} max rel. difference (of the largest value)", "0",
                     f"{max(relative(x, y) for x, y in zip(d32.values, d64.values)):.2e}"))
        if kind == "wks":
            rows.append(("demo: max_e |Σ_x M_xx WKS(x,e) − 1| (A)",
                         f"{wks_identity_error(exact[0], d64.grid):.2e}",
                         f"{wks_identity_error(rounded[0], d64.grid):.2e}"))
        vertices = np.random.default_rng(seed).choice(a.n_vertices, picks, replace=False)
        worst, same_best, same_ten, rank_changes = 0.0, 0, 0, 0
        for v in vertices:
            x = d64.distances(0, int(v))[1]
            y = d32.distances(0, int(v))[1]
            worst = max(worst, relative(y, x))
            same_best += int(np.argmin(x) == np.argmin(y))
            same_ten += int(set(np.argsort(x)[:10]) == set(np.argsort(y)[:10]))
            rank_changes += int(rank_of(x, int(v)) != rank_of(y, int(v)))
        rows += [
            (f"demo: {kind} distance A→B max rel. difference ({picks} picks)", "0",
             f"{worst:.2e}"),
            (f"demo: {kind} picks with the same best match", f"{picks}", f"{same_best}"),
            (f"demo: {kind} picks with the same best-10 set", f"{picks}", f"{same_ten}"),
            (f"demo: {kind} picks whose true vertex changes rank", "0", f"{rank_changes}"),
        ]
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--k", type=int, default=300)
    parser.add_argument("--picks", type=int, default=500)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    rows = sphere_rows(args.k) + pair_rows(args.k, args.picks, args.seed)
    width = max(len(r[0]) for r in rows)
    print(f"| {'quantity':<{width}} | float64 φ | float32 φ (stored) |")
    print(f"|{'-' * (width + 2)}|-----------|--------------------|")
    for name, x, y in rows:
        print(f"| {name:<{width}} | {x:>9} | {y:>18} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
