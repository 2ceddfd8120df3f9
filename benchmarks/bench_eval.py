"""Hit rates of the WKS, HKS and scaled HKS on the research shapes (paper Sec. 3.3, Fig. 8).

Pairs: every pair of samba frames, and pose 1 against every other pose of the cat, lion and
horse (ground truth: the identity). For each pair and descriptor: the hit rate at 0.5 %, 1 % and
2 % of N with farthest-point references (``fps:100``, in each descriptor's own feature space,
as in the paper) and with random references (``random:1000``, seed 0, the same for all
descriptors), and the Princeton value (share of best matches within 0.05·√area of the truth,
heat-method geodesics) for both.

Usage::

    python benchmarks/bench_eval.py [--data ../shared/data] [--only samba] [--k 300]
                                    [--variance 7] [--energies 100] [--csv out.csv]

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

from wksviewer.core import compute_spectrum, load_mesh  # noqa: E402
from wksviewer.core.evaluate import Correspondence, evaluate_pair  # noqa: E402

PAPER_WKS_AT_1 = 0.87
KINDS = ("wks", "hks", "shks")
PERCENTS = (0.5, 1.0, 2.0)


def pairs(data: Path, only: set[str] | None):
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
    return


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", default=str(ROOT.parent / "shared" / "data"))
    parser.add_argument("--only", default="", help="comma-separated shape names (samba,cat,...)")
    parser.add_argument("--k", type=int, default=300, help="eigenpairs used (≤ 300)")
    parser.add_argument("--variance", type=float, default=7.0)
    parser.add_argument("--energies", type=int, default=100)
    parser.add_argument("--laplacian", default="auto", choices=("auto", "cotan", "robust"))
    parser.add_argument("--refs", default="fps:100,random:1000")
    parser.add_argument("--geodesic", default="heat", choices=("heat", "graph", "none"))
    parser.add_argument("--fps-space", choices=KINDS, default=None,
                        help="sample fps references in this descriptor's space for all kinds "
                        "(default: each kind in its own, as in the paper)")
    parser.add_argument("--csv", help="also write every number to this file")
    args = parser.parse_args(argv)

    data = Path(args.data)
    if not data.is_dir():
        print(f"bench_eval: {data} is absent: the research meshes are not beside this checkout",
              file=sys.stderr)
        return 1
    only = {s.strip() for s in args.only.split(",") if s.strip()} or None
    refs_list = [r.strip() for r in args.refs.split(",") if r.strip()]
    geodesic = None if args.geodesic == "none" else args.geodesic
    try:
        load = os.getloadavg()[0]
    except OSError:
        load = float("nan")
    print(f"# bench_eval: k={args.k}, M={args.energies}, σ={args.variance:g}·δ, laplacian "
          f"{args.laplacian}, fps space {args.fps_space or 'own'}, "
          f"geodesics {args.geodesic}; load average at start {load:.2f}",
          flush=True)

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

    rows = []
    header = ["pair", "refs", "descriptor"] + [f"hit@{p:g}%" for p in PERCENTS] + ["geo≤0.05",
                                                                                  "seconds"]
    print("  ".join(header), flush=True)
    for shape, path_a, path_b in pairs(data, only):
        if only and shape not in only:
            continue
        mesh_a, spectrum_a = spectrum_of(path_a)
        mesh_b, spectrum_b = spectrum_of(path_b)
        truth = Correspondence.identity(mesh_a.n_vertices, mesh_b.n_vertices)
        label = f"{shape} {path_a.stem}→{path_b.stem}"
        for refs in refs_list:
            start = time.perf_counter()
            evaluation = evaluate_pair(mesh_a, mesh_b, spectrum_a, spectrum_b, truth, KINDS, refs,
                                       geodesic=geodesic, n_energies=args.energies,
                                       variance=args.variance, fps_space=args.fps_space)
            took = time.perf_counter() - start
            for result in evaluation.results:
                row = {"shape": shape, "pair": label, "refs": refs, "descriptor": result.kind}
                for p in PERCENTS:
                    row[f"hit@{p:g}"] = result.hit_rate(p)
                row["princeton"] = result.princeton(0.05)
                row["seconds"] = took
                rows.append(row)
                print(f"{label:22s} {refs:12s} {result.name:10s} " +
                      " ".join(f"{100 * row[f'hit@{p:g}']:6.1f}" for p in PERCENTS) +
                      f" {100 * row['princeton']:6.1f} {took:6.1f}", flush=True)

    if not rows:
        print("bench_eval: no pairs found", file=sys.stderr)
        return 1
    print()
    print("## summary: mean over pairs (min–max), per cent")
    print(f"{'shape':8s} {'refs':12s} {'descriptor':10s} " +
          " ".join(f"{'hit@' + format(p, 'g') + '%':>18s}" for p in PERCENTS) +
          f" {'geo≤0.05':>18s}")
    shapes = list(dict.fromkeys(r["shape"] for r in rows)) + ["all"]
    for shape in shapes:
        for refs in refs_list:
            for kind in KINDS:
                chosen = [r for r in rows if r["refs"] == refs and r["descriptor"] == kind and
                          (shape == "all" or r["shape"] == shape)]
                cells = []
                for key in [f"hit@{p:g}" for p in PERCENTS] + ["princeton"]:
                    v = 100 * np.array([r[key] for r in chosen])
                    cells.append(f"{v.mean():6.1f} ({v.min():4.1f}–{v.max():5.1f})")
                name = {"wks": "WKS", "hks": "HKS", "shks": "scaled HKS"}[kind]
                print(f"{shape:8s} {refs:12s} {name:10s} " + " ".join(f"{c:>18s}" for c in cells))
    print()
    for refs in refs_list:
        wks = {r["pair"]: r["hit@1"] for r in rows if r["refs"] == refs and r["descriptor"] == "wks"}
        for other in ("hks", "shks"):
            rival = {r["pair"]: r["hit@1"] for r in rows
                     if r["refs"] == refs and r["descriptor"] == other}
            losing = [p for p in wks if not wks[p] > rival[p]]
            name = {"hks": "HKS", "shks": "scaled HKS"}[other]
            verdict = "yes" if not losing else f"NO on {len(losing)}: " + ", ".join(losing)
            print(f"WKS above {name} at 1 % on every pair ({refs}, {len(wks)} pairs): {verdict}")
        samba = [r["hit@1"] for r in rows
                 if r["refs"] == refs and r["descriptor"] == "wks" and r["shape"] == "samba"]
        if samba:
            print(f"WKS at 1 % on samba ({refs}): mean {100 * np.mean(samba):.1f} % "
                  f"(min {100 * np.min(samba):.1f} %) against the paper's {100 * PAPER_WKS_AT_1:.0f} %"
                  " (a pair of Vlasic shapes)")
    if args.csv:
        with open(args.csv, "w", newline="") as out:
            writer = csv.DictWriter(out, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
