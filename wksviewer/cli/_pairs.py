"""``wksviewer eval --pairs PAIRS.csv``: every pair of a pairs file evaluated as tasks on Dask
(the same cluster options as ``batch``), one summary table over the pairs, a per-pair CSV
(``--csv``) and the mean curves (``--plot``).

Phase 1 computes the spectrum of every distinct mesh once (one task each, into the spectrum
cache, as ``batch`` does); phase 2 evaluates every pair (one task each) with the options of a
single ``eval``, each pair on its own grid as the single command does.
"""

from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

from ._cluster import DaskCluster, add_cluster_arguments, check_cluster_arguments, run_jobs
from ._common import CommandError, TextProgress, margin_of, output_path, write_outputs

__all__ = ["add_pairs_arguments", "run_pairs"]


def add_pairs_arguments(p) -> None:
    """``--pairs``, ``--cache`` and the cluster options, added to ``eval``."""
    p.add_argument("--pairs", metavar="PAIRS.csv",
                   help="evaluate every pair of this CSV file (columns A, B and optionally a "
                   "ground-truth file; paths relative to the file's folder) as tasks on Dask, "
                   "and print the mean over pairs; --csv then writes one row per pair and "
                   "descriptor, --plot the mean curves")
    p.add_argument("--cache", metavar="DIR",
                   help="with --pairs: the spectrum cache folder, which every worker must see "
                   "(default the normal spectrum cache)")
    add_cluster_arguments(p)


def run_pairs(args, kinds, references) -> int:
    """``eval --pairs``, after ``eval`` checked its own options (``kinds``, ``references``)."""
    from ..core.cache import cache_dir, prune_after_run
    from ..core.batch import BatchSettings, spectrum_job
    from ..core.evaluation import plot_path
    from ..core.evaluation.pairs import (PairResult, PairsError, pair_job, pairs_table,
                                         plot_mean_curves, read_pairs, write_pairs_csv)

    if not args.pairs:
        raise CommandError("give two meshes A B, or --pairs PAIRS.csv")
    if args.mesh_a is not None:
        raise CommandError("give either two meshes A B or --pairs PAIRS.csv, not both")
    if args.gt != "identity":
        raise CommandError("--gt: with --pairs, each pair's ground truth is the third column "
                           "of PAIRS.csv")
    check_cluster_arguments(args)
    if args.no_cache and args.scheduler:
        raise CommandError("--no-cache: the workers of --scheduler pass spectra through a "
                           "folder they all see; give --cache DIR instead")
    try:
        pairs = read_pairs(args.pairs)
    except PairsError as exc:
        raise CommandError(str(exc)) from None
    inputs = [Path(args.pairs)] + [p for pair in pairs for p in (pair.a, pair.b)] + \
        [Path(pair.truth) for pair in pairs if pair.truth != "identity"]
    plot = None
    if args.plot is not None:
        try:
            plot = plot_path(args.plot)
        except ValueError as exc:
            raise CommandError(f"{exc} (--plot)") from None
    plot = output_path(plot, "--plot", inputs)
    table = output_path(args.csv, "--csv", inputs, others=[plot])

    scratch = Path(tempfile.mkdtemp(prefix="wksviewer-spectra-")) if args.no_cache else None
    cache = scratch or (Path(args.cache).absolute() if args.cache else cache_dir().absolute())
    settings = BatchSettings(k=args.k, laplacian=args.laplacian, solver=args.solver)
    meshes = list(dict.fromkeys(p for pair in pairs for p in (pair.a, pair.b)))
    options = dict(kinds=kinds, references=references,
                   geodesic=None if args.geodesic == "none" else args.geodesic, seed=args.seed,
                   max_percent=args.max_percent, fps_space=args.fps_space, margin=margin_of(args),
                   n_energies=args.energies, sigma_steps=args.variance)
    bar = TextProgress("eval")
    failed_meshes: dict[Path, str] = {}
    results: list = [None] * len(pairs)
    try:
        with DaskCluster(args) as cluster:
            calls = [(str(m), str(m), settings, str(cache)) for m in meshes]
            for number, row in run_jobs(cluster, spectrum_job, calls, bar, "spectra", 0.0, 0.5):
                if isinstance(row, BaseException):
                    failed_meshes[meshes[number]] = f"{meshes[number]}: {type(row).__name__}: {row}"
                elif row.status == "failed":
                    failed_meshes[meshes[number]] = row.error
            todo = []
            for number, pair in enumerate(pairs):
                broken = [failed_meshes[m] for m in (pair.a, pair.b) if m in failed_meshes]
                if broken:
                    results[number] = PairResult(pair, error=f"{pair.label}: {broken[0]}")
                else:
                    todo.append(number)
            calls = [(pairs[n], args.k, args.laplacian, args.solver, str(cache), options)
                     for n in todo]
            for number, result in run_jobs(cluster, pair_job, calls, bar, "pairs", 0.5, 1.0):
                pair = pairs[todo[number]]
                if isinstance(result, BaseException):
                    result = PairResult(pair, error=f"{pair.label}: {type(result).__name__}: "
                                                    f"{result}")
                results[todo[number]] = result
    finally:
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)
        elif not args.cache:  # the user's cache: capped once the phases are done with it
            prune_after_run(cache)
    bar.done(f"{len(pairs)} pairs")
    failed = [r for r in results if r.evaluation is None]
    for result in failed:
        print(f"wksviewer: error: {result.error}", file=sys.stderr)
    evaluations = [r.evaluation for r in results if r.evaluation is not None]
    if not evaluations:
        print(f"wksviewer: all {len(pairs)} pairs failed", file=sys.stderr)
        return 1
    described = args.refs if not args.refs.startswith("fps") else \
        f"{args.refs}, feature points in {args.fps_space} space"
    print(pairs_table(evaluations, described))
    if failed:
        print(f"({len(failed)} of {len(pairs)} pairs failed and are not in the table)")
    write_outputs([(path, write) for path, write in (
        (table, lambda path: write_pairs_csv(results, path)),
        (plot, lambda path: plot_mean_curves(evaluations, path))) if path is not None])
    return 1 if failed else 0
