"""WKS and HKS hit rate within the best 1 % against each perturbation kind and strength.

For a pose pair (A, B) with the identity correspondence, B is perturbed by each kind of
:mod:`wksviewer.core.perturb` at strengths 1, 3 and 5, giving B'. The true correspondent on B'
of a vertex a of A is every vertex b' whose ground-truth entry is a (the pose map is the
identity, composed with the perturbation's map). Reference points: ``--refs`` random vertices
of A (seeded) among those that have a correspondent on B'. A hit: a true correspondent is among
the best ⌈1 % · n_B'⌉ matches of a on B' (:meth:`Descriptors.matches`, eq. (11) for the WKS,
L2 for the HKS), both meshes on one shared grid.

The first row, "none", is the unperturbed pair measured in the same run: the baseline.

Usage::

    python benchmarks/bench_perturb.py                  # samba mesh_0000 vs mesh_0050
    python benchmarks/bench_perturb.py --pair cat       # cat-poses 0001 vs 0002
    python benchmarks/bench_perturb.py --pair demo      # the bundled demo pair
    python benchmarks/bench_perturb.py A.obj B.obj --k 100 --strengths 1 5
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from wksviewer.core import compute_descriptors, compute_spectrum, load_mesh  # noqa: E402
from wksviewer.core.perturb import PERTURBATIONS, PerturbError, perturb  # noqa: E402
from wksviewer.core.signatures import MARGIN, PAPER_TEXT_MARGIN  # noqa: E402

DATA = ROOT.parent / "shared" / "data"
PAIRS = {
    "samba": ("samba/mesh_0000.obj", "samba/mesh_0050.obj"),
    "cat": ("cat-poses/0001.obj", "cat-poses/0002.obj"),
    "lion": ("lion-poses/1.obj", "lion-poses/2.obj"),
}


def pair_paths(args) -> tuple[Path, Path]:
    if args.meshes:
        if len(args.meshes) != 2:
            sys.exit("give two meshes A B (same vertex order), or --pair NAME")
        return Path(args.meshes[0]), Path(args.meshes[1])
    if args.pair == "demo":
        from wksviewer.core.demo import demo_files

        return demo_files()
    a, b = PAIRS[args.pair]
    if not DATA.is_dir():
        sys.exit(f"{DATA} is absent: the research meshes are not beside this checkout")
    return DATA / a, DATA / b


def hit_rates(spectrum_a, spectrum_b, truth, n_a, refs, seed, margin):
    """WKS and HKS hit rates within the best 1 % of matches, and the number of references."""
    inverse_start = np.zeros(n_a + 1, dtype=np.int64)
    valid = truth >= 0
    counts = np.bincount(truth[valid], minlength=n_a)
    has = (counts > 0) & (spectrum_a.mass > 0)
    pool = np.flatnonzero(has)
    rng = np.random.default_rng(seed)
    references = np.sort(rng.choice(pool, size=min(refs, pool.size), replace=False))
    n_b = truth.shape[0]
    top = max(1, math.ceil(0.01 * n_b))
    # targets of every source vertex, grouped: order by source index
    order = np.argsort(np.where(valid, truth, n_a), kind="stable")
    inverse_start[1:] = np.cumsum(counts)
    rates = {}
    for kind in ("wks", "hks"):
        descriptors = compute_descriptors([spectrum_a, spectrum_b], kind, margin=margin)
        hits = 0
        for a in references:
            targets = order[inverse_start[a]:inverse_start[a + 1]]
            best, _ = descriptors.matches(0, int(a), top)
            hits += bool(np.isin(targets, best).any())
        rates[kind] = hits / references.size
    return rates, references.size


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("meshes", nargs="*", help="A B: a pose pair with the same vertex order")
    parser.add_argument("--pair", choices=sorted(PAIRS) + ["demo"], default="samba")
    parser.add_argument("--k", type=int, default=300, help="eigenpairs (default 300, the paper's)")
    parser.add_argument("--refs", type=int, default=300, help="reference points (default 300)")
    parser.add_argument("--strengths", type=int, nargs="+", default=[1, 3, 5])
    parser.add_argument("--kinds", nargs="+", default=[k for k, v in PERTURBATIONS.items() if v.function])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--margin", type=float, default=MARGIN,
                        help=f"WKS energy grid ends from log E_1 and log E_N, in σ (default "
                        f"{MARGIN:g}; {PAPER_TEXT_MARGIN:g} is the paper's text)")
    args = parser.parse_args(argv)

    path_a, path_b = pair_paths(args)
    mesh_a, mesh_b = load_mesh(path_a), load_mesh(path_b)
    if mesh_a.n_vertices != mesh_b.n_vertices:
        sys.exit(f"{path_a} and {path_b} have different vertex counts: not a pose pair")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"# A = {path_a.name}, B = {path_b.name} ({mesh_a.n_vertices} vertices), k = {args.k}, "
          f"{args.refs} random references (seed {args.seed}), hit = true correspondent among "
          f"the best 1 % of B', WKS grid margin {args.margin:g}σ; load average at start "
          f"{load:.1f}")
    started = time.perf_counter()
    spectrum_a = compute_spectrum(mesh_a, args.k)
    identity = np.arange(mesh_b.n_vertices, dtype=np.int64)
    rows = []
    header = f"| {'kind':<10} | {'strength':>8} | {'n(B′)':>6} | {'refs':>4} | {'WKS':>6} | {'HKS':>6} | what was done"
    print(header)
    print("|" + "|".join("-" * (len(c) + 0) for c in header.split("|")[1:-1]) + "|---|")

    def report(kind, strength, mesh, truth, summary):
        spectrum_b = compute_spectrum(mesh, args.k)
        rates, used = hit_rates(spectrum_a, spectrum_b, truth, mesh_a.n_vertices, args.refs,
                                args.seed, args.margin)
        line = (f"| {kind:<10} | {strength:>8} | {mesh.n_vertices:>6} | {used:>4} | "
                f"{100 * rates['wks']:5.1f}% | {100 * rates['hks']:5.1f}% | {summary}")
        print(line, flush=True)
        rows.append((kind, strength, rates))

    report("none", "—", mesh_b, identity, "the pose pair itself (baseline)")
    for kind in args.kinds:
        for strength in args.strengths:
            try:
                result = perturb(mesh_b, kind, strength, seed=args.seed)
            except PerturbError as exc:
                print(f"| {kind:<10} | {strength:>8} | {'—':>6} | {'—':>4} | {'—':>6} | {'—':>6} | "
                      f"not possible: {exc}")
                continue
            # the pose map is the identity, so B′ → B is also B′ → A
            report(kind, strength, result.mesh, result.ground_truth, result.summary)
    print(f"# {time.perf_counter() - started:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
