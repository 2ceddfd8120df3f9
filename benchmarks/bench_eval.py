"""Hit rates of the WKS, HKS and scaled HKS on the research shapes (paper Sec. 3.3, Fig. 8).

Pairs: every pair of samba frames, and pose 1 against every other pose of the cat, lion and
horse (ground truth: the identity). For each pair and descriptor, the hit rate at 0.5 %, 1 %
and 2 % of N and the Princeton value (share of best matches within 0.05·√area of the truth,
heat-method geodesics), with three sets of reference points:

* ``own``: 100 farthest-point feature points in each descriptor's own feature space, each
  descriptor scored on its own (the paper's protocol: "both for HKS and WKS"). The descriptors
  are then scored on different points, so their difference on one pair can only be judged
  against the two binomial standard errors.
* ``union``: every descriptor scored on the union of those feature points (the same run), so
  the WKS and each HKS can be compared point by point: McNemar's exact test on the points one
  hits and the other misses.
* ``random``: 1000 random vertices (seed 0), the same for every descriptor; paired test too.

A difference whose paired p-value is above 0.05 (or, for ``own``, which is under two standard
errors) is reported as within noise, not as a win or a loss.

Usage::

    python benchmarks/bench_eval.py [--data ../shared/data] [--only samba] [--k 300]
                                    [--variance 7] [--energies 100] [--margin 0]
                                    [--fps fps:100] [--random random:1000] [--csv out.csv]

Spectra come from :func:`~wksviewer.core.spectrum.compute_spectrum` with its default on-disk
cache (k = 300 takes several seconds a mesh the first time). ``--k`` below 300 truncates the
cached k = 300 spectra, so the eigenpair count can be varied without new eigensolves.
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from wksviewer.core import DESCRIPTOR_KINDS, compute_spectrum, load_mesh  # noqa: E402
from wksviewer.core.correspondence import Correspondence  # noqa: E402
from wksviewer.core.evaluation import (NOISE_LEVEL, compare_paired, evaluate_pair,  # noqa: E402
                                       parse_references)
from wksviewer.core.signatures import MARGIN, PAPER_TEXT_MARGIN  # noqa: E402

PAPER_WKS_AT_1 = 0.87
NAMES = {"wks": "WKS", "hks": "HKS", "shks": "sHKS"}
PERCENTS = (0.5, 1.0, 2.0)
RIVALS = ("hks", "shks")


def pairs(data: Path):
    samba = sorted((data / "samba").glob("*.obj"))
    for i in range(len(samba)):
        for j in range(i + 1, len(samba)):
            yield "samba", samba[i], samba[j]
    for folder, first in (("cat-poses", "0001.obj"), ("lion-poses", "1.obj"),
                          ("horse-poses", "1.obj")):
        files = sorted((data / folder).glob("*.obj"), key=lambda p: int(p.stem))
        base = data / folder / first
        for other in files:
            if other != base:
                yield folder.split("-")[0], base, other


def unpaired_noise(a, b) -> bool:
    """Two hit rates on different reference points: within two standard errors of their
    difference."""
    se = np.hypot(a.standard_error(1.0), b.standard_error(1.0))
    return abs(a.hit_rate(1.0) - b.hit_rate(1.0)) <= 2 * se


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", default=str(ROOT.parent / "shared" / "data"))
    parser.add_argument("--only", default="", help="comma-separated shape names (samba,cat,...)")
    parser.add_argument("--k", type=int, default=300, help="eigenpairs used (≤ 300)")
    parser.add_argument("--variance", type=float, default=7.0)
    parser.add_argument("--energies", type=int, default=100)
    parser.add_argument("--margin", type=float, default=MARGIN,
                        help=f"WKS grid ends from log E_1 and log E_N, in σ (default {MARGIN:g}: "
                        f"the whole range, the authors' public code's span; "
                        f"{PAPER_TEXT_MARGIN:g}: the paper's text)")
    parser.add_argument("--laplacian", default="auto", choices=("auto", "cotan", "robust"))
    parser.add_argument("--fps", default="fps:100", help="feature points (own and union)")
    parser.add_argument("--random", default="random:1000", help="random references ('' for none)")
    parser.add_argument("--geodesic", default="heat", choices=("heat", "graph", "none"))
    parser.add_argument("--csv", help="also write every number to this file")
    args = parser.parse_args(argv)

    data = Path(args.data)
    if not data.is_dir():
        print(f"bench_eval: {data} is absent: the research meshes are not beside this checkout",
              file=sys.stderr)
        return 1
    only = {s.strip() for s in args.only.split(",") if s.strip()} or None
    geodesic = None if args.geodesic == "none" else args.geodesic
    settings = [s for s in (args.fps, args.random) if s]
    for s in settings:
        parse_references(s)  # fail early on a typo
    try:
        load = os.getloadavg()
    except OSError:
        load = (float("nan"),) * 3
    print(f"# bench_eval: k={args.k}, M={args.energies}, σ={args.variance:g}·δ, energy grid "
          f"log E_1 + {args.margin:g}σ .. log E_N − {args.margin:g}σ, laplacian "
          f"{args.laplacian}, geodesics {args.geodesic}; load average at start "
          f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f}", flush=True)

    spectra = {}

    def spectrum_of(path: Path):
        if path not in spectra:
            mesh = load_mesh(path)
            start = time.perf_counter()
            spectrum = compute_spectrum(mesh, max(args.k, 300), laplacian=args.laplacian)
            took = time.perf_counter() - start
            if took > 1:
                print(f"#   spectrum {path.parent.name}/{path.name}: {took:.1f} s", file=sys.stderr)
            spectra[path] = (mesh, spectrum.truncated(args.k) if args.k < spectrum.k else spectrum)
        return spectra[path]

    # results[(pair, label)] = {kind: DescriptorEvaluation}; label: own, union or random
    results: dict = {}
    shapes: dict = {}
    print("# per pair: hit@0.5/1/2 % (±se at 1 %) and geo≤0.05; own = each descriptor on its "
          "own 100 feature points; union = all on every descriptor's feature points; "
          "Δ = WKS − rival at 1 % with McNemar p on shared points", flush=True)
    for shape, path_a, path_b in pairs(data):
        if only and shape not in only:
            continue
        mesh_a, spectrum_a = spectrum_of(path_a)
        mesh_b, spectrum_b = spectrum_of(path_b)
        truth = Correspondence.identity(mesh_a.n_vertices, mesh_b.n_vertices)
        pair = f"{shape} {path_a.stem}→{path_b.stem}"
        shapes[pair] = shape
        for refs in settings:
            start = time.perf_counter()
            evaluation = evaluate_pair(mesh_a, mesh_b, spectrum_a, spectrum_b, truth,
                                       DESCRIPTOR_KINDS, refs,
                                       geodesic=geodesic, n_energies=args.energies,
                                       sigma_steps=args.variance, fps_space="union",
                                       margin=args.margin)
            took = time.perf_counter() - start
            if refs.startswith("fps"):
                results[(pair, "own")] = {r.kind: r.on_own_feature_points()
                                          for r in evaluation.results}
                results[(pair, "union")] = {r.kind: r for r in evaluation.results}
            else:
                results[(pair, "random")] = {r.kind: r for r in evaluation.results}
            for label in (("own", "union") if refs.startswith("fps") else ("random",)):
                found = results[(pair, label)]
                cells = []
                for kind in DESCRIPTOR_KINDS:
                    r = found[kind]
                    cells.append(f"{NAMES[kind]} " + "/".join(f"{100 * r.hit_rate(p):.0f}"
                                                              for p in PERCENTS) +
                                 f" ±{100 * r.standard_error(1.0):.0f} geo {100 * r.princeton():.0f}")
                rivals = []
                for rival in RIVALS:
                    if label == "own":
                        diff = found["wks"].hit_rate(1.0) - found[rival].hit_rate(1.0)
                        tag = " ~" if unpaired_noise(found["wks"], found[rival]) else ""
                        rivals.append(f"Δ{NAMES[rival]} {100 * diff:+.0f}{tag}")
                    else:
                        c = compare_paired(found["wks"], found[rival], 1.0)
                        rivals.append(f"Δ{NAMES[rival]} {100 * c.difference:+.1f} p={c.p_value:.2g}")
                print(f"{pair:22s} {label:6s} n={found['wks'].references.shape[0]:4d}  " +
                      " | ".join(cells) + "  " + "  ".join(rivals) +
                      (f"  ({took:.0f} s)" if label != "union" else ""), flush=True)

    if not results:
        print("bench_eval: no pairs found", file=sys.stderr)
        return 1
    labels = [label for label in ("own", "union", "random")
              if any(key[1] == label for key in results)]
    pair_names = list(shapes)

    print()
    print("## mean over pairs (min–max), per cent")
    print(f"{'shape':7s} {'refs':6s} {'desc':5s} " +
          " ".join(f"{'hit@' + format(p, 'g') + '%':>17s}" for p in PERCENTS) +
          f" {'geo≤0.05':>17s}")
    for shape in list(dict.fromkeys(shapes.values())) + ["all"]:
        chosen = [p for p in pair_names if shape == "all" or shapes[p] == shape]
        for label in labels:
            for kind in DESCRIPTOR_KINDS:
                rs = [results[(p, label)][kind] for p in chosen]
                cells = []
                for value in [lambda r, p=p: r.hit_rate(p) for p in PERCENTS] + \
                        [lambda r: r.princeton()]:
                    v = 100 * np.array([value(r) for r in rs])
                    cells.append(f"{v.mean():5.1f} ({v.min():3.0f}–{v.max():3.0f})")
                print(f"{shape:7s} {label:6s} {NAMES[kind]:5s} " +
                      " ".join(f"{c:>17s}" for c in cells))

    print()
    print(f"## WKS against each HKS at 1 % on every pair ({len(pair_names)} pairs); "
          f"'within noise': paired p > {NOISE_LEVEL:g} (union, random) or under two standard "
          "errors (own, different points)")
    for label in labels:
        for rival in RIVALS:
            above, above_noise, below, below_noise = [], [], [], []
            only_wks = only_rival = shared = 0
            for p in pair_names:
                w, r = results[(p, label)]["wks"], results[(p, label)][rival]
                if label == "own":
                    diff = w.hit_rate(1.0) - r.hit_rate(1.0)
                    noise = unpaired_noise(w, r)
                    note = f"{p} ({100 * w.hit_rate(1.0):.0f} vs {100 * r.hit_rate(1.0):.0f})"
                else:
                    c = compare_paired(w, r, 1.0)
                    diff, noise = c.difference, c.within_noise
                    only_wks += c.only_first
                    only_rival += c.only_second
                    shared += c.references
                    note = (f"{p} ({100 * c.hits_first / c.references:.1f} vs "
                            f"{100 * c.hits_second / c.references:.1f}, p={c.p_value:.2g})")
                if diff > 0:
                    (above_noise if noise else above).append(note)
                else:  # a tie is not "above"
                    (below_noise if noise else below).append(note)
            verdict = (f"above on {len(above) + len(above_noise)} "
                       f"({len(above)} beyond noise), not above on "
                       f"{len(below) + len(below_noise)} ({len(below)} beyond noise)")
            print(f"{label:6s} WKS vs {NAMES[rival]:4s}: {verdict}")
            for name, group in (("not above, beyond noise", below),
                                ("not above, within noise", below_noise)):
                if group:
                    print(f"         {name}: " + "; ".join(group))
            if label != "own" and only_wks + only_rival:
                from scipy.stats import binomtest

                pooled = binomtest(min(only_wks, only_rival), only_wks + only_rival, 0.5).pvalue
                print(f"         pooled over all pairs ({shared} reference points): only WKS hits "
                      f"{only_wks}, only {NAMES[rival]} {only_rival}, McNemar p = {pooled:.2g}"
                      " (pairs share meshes, so this p is optimistic)")

    samba = [p for p in pair_names if shapes[p] == "samba"]
    if samba:
        print()
        for label in labels:
            w = [results[(p, label)]["wks"] for p in samba]
            hits = sum(int(np.count_nonzero(r.ranks < max(1, round(r.n_target / 100)))) for r in w)
            count = sum(r.references.shape[0] for r in w)
            rate = hits / count
            se = np.sqrt(rate * (1 - rate) / count)
            per = ", ".join(f"{100 * r.hit_rate(1.0):.0f}" for r in w)
            print(f"WKS at 1 % on samba ({label}, {len(samba)} pairs, {count} points): "
                  f"{100 * rate:.1f} % ± {100 * se:.1f} (pairs: {per}) against the paper's "
                  f"{100 * PAPER_WKS_AT_1:.0f} % on a Vlasic 'crane' pair: "
                  f"{(rate - PAPER_WKS_AT_1) / se:+.1f} standard errors")

    if args.csv:
        with open(args.csv, "w", newline="") as out:
            writer = csv.writer(out)
            writer.writerow(["pair", "shape", "refs", "descriptor", "points"] +
                            [f"hit@{p:g}" for p in PERCENTS] + ["se@1", "princeton"])
            for (p, label), found in results.items():
                for kind, r in found.items():
                    writer.writerow([p, shapes[p], label, kind, r.references.shape[0]] +
                                    [f"{r.hit_rate(q):.6g}" for q in PERCENTS] +
                                    [f"{r.standard_error(1.0):.6g}", f"{r.princeton():.6g}"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
