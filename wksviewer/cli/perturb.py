"""``wksviewer perturb``: make a SHREC 2010-style perturbed copy of a mesh with its ground truth.

::

    wksviewer perturb IN --kind holes --strength 3 --seed 0 -o OUT.ply
    wksviewer perturb --kind list

writes ``OUT.ply`` (vertex order = the map's order) and ``OUT.gt.txt``: one line per vertex of
OUT, the index of the vertex of IN it came from, or −1.
"""

from __future__ import annotations

import argparse
import sys
import textwrap
from pathlib import Path

from ._common import CommandError, TextProgress, check_range, output_path, write_outputs

__all__ = ["register", "run", "kinds_text"]


def kinds_text() -> str:
    """The kinds, what they do and what their five strengths mean, for ``--kind list``."""
    from ..core.perturb import PERTURBATIONS

    rows = []
    indent = " " * 14
    for kind in PERTURBATIONS.values():
        rows.append(textwrap.fill(kind.meaning, 88, initial_indent=f"  {kind.name:<11s} ",
                                  subsequent_indent=indent))
        if kind.function is not None:
            rows.append(textwrap.fill(f"strengths 1–5: {kind.levels}", 88,
                                      initial_indent=indent, subsequent_indent=indent))
    return "\n".join(rows)


def register(sub) -> None:
    """Add the ``perturb`` sub-command to ``sub`` (argparse sub-parsers)."""
    from ..core.perturb import PERTURBATIONS

    p = sub.add_parser(
        "perturb", help="make a perturbed copy of a mesh (SHREC 2010 kinds) with its ground truth",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Apply one of SHREC 2010's transformation classes at strength 1 (mild) to 5 "
        "(strong). Writes OUT (its vertex order is the map's order) and its map beside it (OUT "
        "with the suffix .gt.txt: p.ply, p.gt.txt): "
        "one line per vertex of OUT, the index of the vertex of IN it came from (-1: none).",
        epilog="kinds:\n" + kinds_text() + "\n\n" + textwrap.fill(
            "isometry is not a transformation this command makes: open another pose of the same "
            "shape (same vertex order), whose correspondence is the identity.", 88))
    p.add_argument("mesh", nargs="?", metavar="IN", help="the source mesh")
    p.add_argument("--kind", required=True, metavar="KIND",
                   help=f"one of {', '.join(k for k in PERTURBATIONS if PERTURBATIONS[k].function)}; "
                   "'list' prints them with their meaning")
    p.add_argument("--strength", type=int, default=3, metavar="1-5",
                   help="1 (mildest) to 5 (strongest), default 3")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("-o", "--output", metavar="OUT",
                   help="output mesh (.ply, .obj or .off); the map goes beside it, its suffix "
                        "made .gt.txt (p.ply: p.gt.txt)")
    p.set_defaults(run=run)


def run(args) -> int:
    from ..core.correspondence import ground_truth_path, write_ground_truth
    from ..core.meshio import MESH_FORMATS, load_mesh, write_mesh
    from ..core.perturb import PERTURBATIONS, PerturbError, perturb

    if args.kind == "list":
        print(kinds_text())
        return 0
    if args.kind not in PERTURBATIONS:
        raise CommandError(f"--kind {args.kind}: unknown; choose from "
                           f"{', '.join(PERTURBATIONS)} (or 'list')")
    kind = PERTURBATIONS[args.kind]
    if kind.function is None:
        raise CommandError(f"--kind {args.kind}: {kind.meaning}")
    if args.mesh is None:
        raise CommandError("give the source mesh IN")
    if args.output is None:
        raise CommandError("give the output mesh with -o OUT.ply")
    if args.strength not in (1, 2, 3, 4, 5):
        raise CommandError(f"--strength must be 1, 2, 3, 4 or 5, got {args.strength}")
    check_range("--seed", args.seed, 0, 2 ** 32 - 1, what="an integer")
    output = Path(args.output)
    if output.is_dir():  # the output checks' message, before the suffix's
        output_path(output, "-o", inputs=[args.mesh])
    if output.suffix.lower() not in MESH_FORMATS:
        what = output.suffix or "a file without an extension"
        raise CommandError(f"{output}: cannot write {what}; use {', '.join(MESH_FORMATS)}")
    output = output_path(output, "-o", inputs=[args.mesh])
    truth_path = output_path(ground_truth_path(output), "-o, its map", inputs=[args.mesh])

    mesh = load_mesh(args.mesh)
    for note in mesh.notes:
        print(f"wksviewer: {args.mesh}: {note}", file=sys.stderr)
    bar = TextProgress(f"{args.kind} {args.strength}")
    try:
        result = perturb(mesh, args.kind, args.strength, args.seed, progress=bar)
    except PerturbError as exc:  # the core names the mesh; the command names the file as typed
        message = str(exc)
        if message.startswith(f"{mesh.name}: "):
            message = f"{args.mesh}: " + message[len(mesh.name) + 2:]
        raise CommandError(message if message.startswith(str(args.mesh)) else
                           f"{args.mesh}: {message}") from None
    bar.done(result.summary)
    # the mesh and its map together: never a new mesh beside an old map
    write_outputs([(output, lambda path: write_mesh(path, result.mesh)),
                   (truth_path, lambda path: write_ground_truth(path, result.ground_truth))],
                  report=False)
    mapped = int((result.ground_truth >= 0).sum())
    print(f"wrote {output}: {result.mesh.n_vertices} vertices, {result.mesh.n_faces} faces; "
          f"{truth_path}: {mapped} of {result.mesh.n_vertices} vertices mapped to {args.mesh}",
          file=sys.stderr)
    return 0
