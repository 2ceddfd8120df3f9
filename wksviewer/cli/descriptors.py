"""``wksviewer descriptors``: WKS or HKS descriptors of one or two meshes on one grid, as .npz.

::

    wksviewer descriptors A.obj [B.obj] -o out.npz [--kind wks|hks|shks] [--k 300]
                                        [--energies 100] [--variance 7]
                                        [--margin σ|whole-range|paper-text]
                                        [--grid OUTDIR/grid.npz]
"""

from __future__ import annotations

import sys
from pathlib import Path

from ._common import (CommandError, add_margin_argument, add_spectrum_arguments,
                      check_spectrum_options, load_spectra, margin_of, output_path, write_output)

__all__ = ["register", "run"]


def register(sub) -> None:
    """Add the ``descriptors`` sub-command to ``sub`` (argparse sub-parsers)."""
    p = sub.add_parser("descriptors", help="compute WKS or HKS descriptors and write an .npz",
                       description="Compute descriptors of one or two meshes on one shared grid. "
                       "Writes A (and B): vertices × energies, energies (or times), sigma, "
                       "evals_A (and evals_B).")
    p.add_argument("meshes", nargs="+", metavar="MESH", help="one or two mesh files")
    p.add_argument("-o", "--output", required=True,
                   help="output .npz file (.npz is added to a name without it)")
    p.add_argument("--kind", choices=("wks", "hks", "shks"), default="wks",
                   help="descriptor: wks (default), hks, or shks (scaled HKS)")
    p.add_argument("--grid", metavar="GRID.npz",
                   help="use the energy (or time) grid of a batch output (OUTDIR/grid.npz) "
                   "instead of the one these meshes share: reproduces that batch's files; "
                   "--energies, --variance and --margin are then the grid's")
    add_spectrum_arguments(p)
    add_margin_argument(p)
    p.set_defaults(run=run)


def run(args) -> int:
    from ..core import compute_descriptors
    from ..core.descriptors import descriptor_arrays

    if len(args.meshes) > 2:
        raise CommandError(f"give one or two meshes, not {len(args.meshes)}")
    check_spectrum_options(args)
    margin = margin_of(args)
    # .npz is added to a name without it: numpy's rule, which this command always followed
    output = output_path(args.output, "-o", inputs=args.meshes + ([args.grid] if args.grid else []),
                         suffix=".npz")
    grid = _batch_grid(args) if args.grid else None
    _, spectra = load_spectra(args.meshes, args.k, args.laplacian, args.solver,
                              cache=not args.no_cache)
    try:
        descriptors = compute_descriptors(spectra, args.kind, args.energies, args.variance,
                                          margin, grid=grid)
    except ValueError as exc:  # e.g. spectra that share no eigenvalue range
        raise CommandError(f"{', '.join(args.meshes)}: {exc}") from None
    arrays = descriptor_arrays(descriptors, spectra)
    shapes = ", ".join(f"{n} {arrays[n].shape}" for n in "AB" if n in arrays)
    write_output(output, lambda path: _save(path, arrays), shapes)
    return 0


def _save(path: Path, arrays: dict) -> None:
    import numpy as np

    from ..core.files import atomic_write

    with atomic_write(path, "wb") as handle:
        np.savez(handle, **arrays)


def _batch_grid(args):
    """The grid of ``--grid`` for ``--kind``; a warning where the spectra's settings differ
    from the batch's (the descriptors then are not that batch's)."""
    from ..core.batch import read_grid
    from ..core.dataset import DatasetError

    try:
        batch = read_grid(args.grid)
    except DatasetError as exc:
        raise CommandError(f"{exc} (--grid)") from None
    made = batch.settings
    if (made.k, made.laplacian, made.solver) != (args.k, args.laplacian, args.solver):
        print(f"wksviewer: warning: {args.grid} was made with --k {made.k} --laplacian "
              f"{made.laplacian} --solver {made.solver}; these spectra use --k {args.k} "
              f"--laplacian {args.laplacian} --solver {args.solver}", file=sys.stderr)
    return batch.for_kind(args.kind)
