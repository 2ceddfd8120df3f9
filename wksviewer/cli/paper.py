"""``wksviewer paper``: every figure of the paper, reproduced, and a report page.

::

    wksviewer paper -o OUTDIR [--data DIR] [--figures 1,2,…] [--seed 0] [--k 300] …

renders the paper's eight figures on the bundled demo and, with ``--data``, on a folder of
shapes in poses (the layout of ``../shared/data``), into ``OUTDIR`` (made if missing), and
writes ``OUTDIR/index.html`` and ``OUTDIR/numbers.json``.
"""

from __future__ import annotations

import sys
from pathlib import Path

from ._common import (CommandError, TextProgress, add_margin_argument, add_spectrum_arguments,
                      check_range, check_spectrum_options, margin_of)

__all__ = ["register", "run"]


def register(sub) -> None:
    """Add the ``paper`` sub-command to ``sub`` (argparse sub-parsers)."""
    p = sub.add_parser(
        "paper", help="reproduce every figure of the paper and write a report page",
        description="Render the paper's eight figures (Aubry, Schlickewei, Cremers 2011) off "
        "screen with the viewer's own code, on the bundled demo and, with --data, on a folder "
        "of shapes in poses, and write OUTDIR/index.html: each figure with the paper's caption, "
        "the data and parameters used, our numbers beside the paper's and whether the picture "
        "shows what the caption claims; every number also in OUTDIR/numbers.json. The same "
        "data and seed give the same pictures and numbers.")
    p.add_argument("-o", "--output", required=True, metavar="OUTDIR",
                   help="folder for the images and the page (made if missing; its files of the "
                   "same names are replaced)")
    p.add_argument("--data", metavar="DIR",
                   help="a folder of shape folders, each holding two or more poses in one "
                   "vertex order (the layout of ../shared/data)")
    p.add_argument("--figures", default="1,2,3,4,5,6,7,8", metavar="LIST",
                   help="comma-separated figure numbers (default all eight)")
    p.add_argument("--seed", type=int, default=0,
                   help="seed of the perturbations (default 0)")
    add_margin_argument(p)
    add_spectrum_arguments(p)
    p.set_defaults(run=run)


def _figures(text: str) -> list[int]:
    from ..paper.figures import FIGURES

    numbers = []
    for item in (t.strip() for t in text.split(",")):
        if not item:
            continue
        if not item.isdigit() or int(item) not in FIGURES:
            raise CommandError(f"--figures: {item!r} is not a figure of the paper; choose from "
                               f"{', '.join(map(str, FIGURES))}")
        numbers.append(int(item))
    if not numbers:
        raise CommandError("--figures: name at least one figure, e.g. --figures 5,8")
    return sorted(set(numbers))


def run(args) -> int:
    from ..core.files import OutputError, check_output
    from ..paper.data import DataError, demo_dataset, folder_dataset
    from ..paper.run import reproduce
    from ..paper.workbench import Settings

    figures = _figures(args.figures)
    check_spectrum_options(args)
    check_range("--seed", args.seed, 0, 2 ** 32 - 1, what="an integer")
    margin = margin_of(args)
    if args.laplacian != "auto" or args.solver != "auto":
        raise CommandError("--laplacian and --solver: the figures use the defaults (auto)")
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise CommandError(f"{out}: is not a folder (-o names the folder the report goes to)")
    datasets = [demo_dataset()]
    if args.data is not None:
        try:
            datasets.append(folder_dataset(args.data))
        except DataError as exc:
            raise CommandError(str(exc)) from None
        if out.resolve().is_relative_to(Path(args.data).resolve()):
            raise CommandError(f"{out}: is inside the data folder {args.data}; write the report "
                               "elsewhere")
    try:
        out.mkdir(exist_ok=True)
        check_output(out / "index.html", [], "-o")
    except (OSError, OutputError) as exc:
        raise CommandError(str(exc) if isinstance(exc, OutputError) else
                           f"{out}: cannot make the folder ({exc.strerror or exc})") from None
    settings = Settings(args.k, args.energies, args.variance, margin, args.seed)
    bar = TextProgress("paper")
    made = reproduce(out, datasets, figures, settings, cache=not args.no_cache, progress=bar)
    bar.done(made.timing())
    for number, key, message in made.failures:
        print(f"wksviewer: Fig. {number} on {key}: {message}", file=sys.stderr)
    print(f"wrote {made.index}: {len(made.results)} figures, {len(made.failures)} not made; "
          f"{made.timing()}", file=sys.stderr)
    return 1 if made.failures else 0
