"""``wksviewer eval``: hit-rate curves (paper Fig. 8) and geodesic errors.

::

    wksviewer eval A.obj B.obj [--gt identity|FILE] [--descriptors wks,hks,shks]
                   [--refs fps:100|random:1000|all] [--fps-space union|own|wks|hks|shks]
                   [--margin σ|whole-range|paper-text] [--geodesic heat|graph|none]
                   [--plot curve.png] [--csv curve.csv]
    wksviewer eval --pairs PAIRS.csv [the options above] [--cache DIR]
                   [--workers N] [--threads-per-worker T] [--scheduler ADDRESS]
"""

from __future__ import annotations

from ._common import (CommandError, TextProgress, add_margin_argument, add_spectrum_arguments,
                      check_range, check_spectrum_options, load_spectra, margin_of, output_path,
                      write_outputs)
from ._pairs import add_pairs_arguments, run_pairs

__all__ = ["register", "run"]


def register(sub) -> None:
    """Add the ``eval`` sub-command to ``sub`` (argparse sub-parsers)."""
    p = sub.add_parser(
        "eval", help="hit rate of WKS/HKS matches against a ground truth (paper Fig. 8)",
        description="For reference points on A, rank every vertex of B by feature distance and "
        "report the hit rate (share of reference points whose true correspondent is among the k "
        "best matches) against 100·k/N_B, as in the paper's Fig. 8, and the Princeton protocol "
        "(share of best matches whose geodesic error / √area is at most a threshold, Kim et al. "
        "2011). Prints a summary table; --plot and --csv write the curves.")
    p.add_argument("mesh_a", metavar="A", nargs="?", help="mesh with the reference points")
    p.add_argument("mesh_b", metavar="B", nargs="?", help="mesh searched for matches")
    p.add_argument("--gt", default="identity", metavar="identity|FILE",
                   help="ground truth: 'identity' (vertex i ↔ vertex i; needs equal vertex "
                   "counts, the default) or a text file with one integer per line: line j is "
                   "the vertex of A that vertex j of B corresponds to, -1 for none")
    p.add_argument("--descriptors", default="wks,hks,shks", metavar="LIST",
                   help="comma-separated kinds among wks, hks, shks (default all three)")
    p.add_argument("--refs", default="fps:100", metavar="fps:N|random:N|all",
                   help="reference points on A: farthest-point sampling in each descriptor's "
                   "feature space (default fps:100), N random vertices, or all vertices")
    p.add_argument("--fps-space", choices=("union", "own", "wks", "hks", "shks"),
                   default="union",
                   help="with --refs fps: 'union' (default) samples in each descriptor's own "
                   "space and scores every descriptor on the union of those points, reporting "
                   "both its own points (the paper's protocol) and all of them, with a paired "
                   "test of the first descriptor (the WKS by default) against each other one; "
                   "'own' scores each on its own points only; a descriptor name samples in that "
                   "one's space for all")
    p.add_argument("--seed", type=int, default=0, help="seed of --refs random (default 0)")
    add_margin_argument(p)
    p.add_argument("--geodesic", choices=("heat", "graph", "none"), default="heat",
                   help="geodesics for the Princeton errors: heat method (potpourri3d, default), "
                   "exact shortest paths on the edge graph, or none")
    p.add_argument("--max-percent", type=float, default=5.0,
                   help="the hit-rate curve runs up to this 100·k/N (default 5)")
    p.add_argument("--plot", metavar="PNG", help="write the curves as an image (.png is added "
                   "to a name without an extension; .pdf, .svg and the other formats of "
                   "matplotlib by their extension)")
    p.add_argument("--csv", metavar="CSV", help="write the curves as a table "
                   "(measure, descriptor, k, x, value)")
    add_spectrum_arguments(p)
    add_pairs_arguments(p)
    p.set_defaults(run=run)


def run(args) -> int:
    from ..core.correspondence import Correspondence, CorrespondenceError
    from ..core.descriptors import DESCRIPTOR_KINDS
    from ..core.evaluation import (evaluate_pair, parse_references, plot_evaluation, plot_path,
                                   write_csv)
    from ..core.meshio import load_mesh

    kinds = [k.strip().lower() for k in args.descriptors.split(",") if k.strip()]
    bad = [k for k in kinds if k not in DESCRIPTOR_KINDS]
    if bad or not kinds:
        raise CommandError(f"--descriptors: unknown kind {', '.join(bad) or '(none)'}; choose "
                           f"from {', '.join(DESCRIPTOR_KINDS)}")
    kinds = list(dict.fromkeys(kinds))
    try:
        refs = parse_references(args.refs)
    except ValueError as exc:
        raise CommandError(f"--refs: {exc}") from None
    check_spectrum_options(args)
    margin = margin_of(args)
    check_range("--max-percent", args.max_percent, 0.01, 100)
    check_range("--seed", args.seed, 0, 2 ** 32 - 1, what="an integer")
    if refs.count > 10 ** 7:
        raise CommandError(f"--refs: at most 10000000 reference points, got {refs.count}")
    if args.pairs or args.mesh_b is None:
        return run_pairs(args, kinds, refs)
    inputs = [args.mesh_a, args.mesh_b, None if args.gt == "identity" else args.gt]
    plot = None
    if args.plot is not None:
        output_path(args.plot, "--plot", inputs)  # the name as given: not a folder, not an input
        try:
            plot = plot_path(args.plot)
        except ValueError as exc:
            raise CommandError(f"{exc} (--plot)") from None
    plot = output_path(plot, "--plot", inputs)
    table = output_path(args.csv, "--csv", inputs, others=[plot])

    # read the ground truth before the (slow) spectra, so a bad file fails at once
    mesh_a, mesh_b = load_mesh(args.mesh_a), load_mesh(args.mesh_b)
    try:
        if args.gt == "identity":
            truth = Correspondence.identity(mesh_a.n_vertices, mesh_b.n_vertices)
        else:
            truth = Correspondence.read(args.gt, mesh_a.n_vertices, mesh_b.n_vertices)
    except CorrespondenceError as exc:
        where = "" if str(exc).startswith(str(args.gt)) else f"{args.mesh_a}, {args.mesh_b}: "
        raise CommandError(f"{where}{exc}") from None

    _, (spectrum_a, spectrum_b) = load_spectra([args.mesh_a, args.mesh_b], args.k,
                                               args.laplacian, args.solver,
                                               cache=not args.no_cache)
    bar = TextProgress("eval")
    try:
        evaluation = evaluate_pair(mesh_a, mesh_b, spectrum_a, spectrum_b, truth, kinds, refs,
                                   geodesic=None if args.geodesic == "none" else args.geodesic,
                                   seed=args.seed, max_percent=args.max_percent,
                                   fps_space=args.fps_space, margin=margin,
                                   n_energies=args.energies, sigma_steps=args.variance,
                                   progress=bar)
    except CorrespondenceError as exc:
        raise CommandError(f"{args.gt}: {exc}") from None
    except ValueError as exc:
        raise CommandError(f"{args.mesh_a}: {exc}") from None
    bar.done()
    print(evaluation.summary())
    write_outputs([(path, write) for path, write in (
        (table, lambda path: write_csv(evaluation, path)),
        (plot, lambda path: plot_evaluation(evaluation, path))) if path is not None])
    return 0
